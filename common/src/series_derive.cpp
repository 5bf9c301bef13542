#include "rheo/series_derive.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace rheo {
namespace {

constexpr std::size_t at(std::string_view name) {
  return series_index(name);
}

Cell cell_of(const SeriesValues& row) {
  return Cell{row[at("lx")], row[at("ly")], row[at("lz")],
              row[at("xy")], row[at("xz")], row[at("yz")]};
}

Mat3 stress_of(const SeriesValues& row) {
  const double xx = row[at("sigma_xx")], yy = row[at("sigma_yy")], zz = row[at("sigma_zz")];
  const double xy = row[at("sigma_xy")], xz = row[at("sigma_xz")], yz = row[at("sigma_yz")];
  return Mat3{{{xx, xy, xz}, {xy, yy, yz}, {xz, yz, zz}}};
}

Mat3 fabric_of(const SeriesValues& row) {
  const double xx = row[at("fabric_xx")], yy = row[at("fabric_yy")], zz = row[at("fabric_zz")];
  const double xy = row[at("fabric_xy")], xz = row[at("fabric_xz")], yz = row[at("fabric_yz")];
  return Mat3{{{xx, xy, xz}, {xy, yy, yz}, {xz, yz, zz}}};
}

bool positive_finite(double v) {
  return std::isfinite(v) && v > 0;
}

}  // namespace

SampleHistory history_after_first_sample(const SeriesValues& row) {
  return SampleHistory{cell_of(row), row[at("time")], row[at("strain")]};
}

void derive_series_columns(SeriesValues& row, double mean_diameter, double rho_p,
                           SampleHistory& history) {
  auto set = [&row](std::string_view name, double value) { row[series_index(name)] = value; };
  set("a_c", fabric_anisotropy(fabric_of(row)));
  const Cell cell = cell_of(row);
  const double interval = row[at("time")] - history.time;
  RateDecomposition rates;
  Cell unwrapped;
  bool rates_ok = positive_finite(cell.lx) && positive_finite(cell.ly) && interval > 0;
  if (rates_ok) {
    try {
      unwrapped = unwrap_cell(history.unwrapped, cell);
      rates = decompose(velocity_gradient(history.unwrapped, unwrapped, interval));
    } catch (const std::exception&) {
      rates_ok = false;
    }
  }
  if (!rates_ok) {
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    for (std::string_view name : kSeriesColumns) {
      if (is_derived_series_column(name) && name != "a_c") set(name, nan);
    }
    return;
  }
  const FlowObservables flow = flow_observables(stress_of(row), rates, mean_diameter, rho_p);
  history.strain += rates.g * interval;
  history.unwrapped = unwrapped;
  history.time = row[at("time")];
  set("strain", history.strain);
  visit_flow_values(rates, flow, set);
  set("D_trace", trace(rates.D));
}

}  // namespace rheo
