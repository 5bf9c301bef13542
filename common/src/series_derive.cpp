#include "rheo/series_derive.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace rheo {
namespace {

// Column indexes, computed at compile time (series_index compares strings).
constexpr std::size_t kTime = series_index("time"), kStrain = series_index("strain"),
                      kLx = series_index("lx"), kLy = series_index("ly"), kLz = series_index("lz"),
                      kXy = series_index("xy"), kXz = series_index("xz"), kYz = series_index("yz"),
                      kSxx = series_index("sigma_xx"), kSyy = series_index("sigma_yy"),
                      kSzz = series_index("sigma_zz"), kSxy = series_index("sigma_xy"),
                      kSxz = series_index("sigma_xz"), kSyz = series_index("sigma_yz"),
                      kFxx = series_index("fabric_xx"), kFyy = series_index("fabric_yy"),
                      kFzz = series_index("fabric_zz"), kFxy = series_index("fabric_xy"),
                      kFxz = series_index("fabric_xz"), kFyz = series_index("fabric_yz"),
                      kAc = series_index("a_c"), kShearRate = series_index("shear_rate"),
                      kGdot = series_index("gdot_paper"), kI = series_index("I"),
                      kIPaper = series_index("I_paper"), kMu = series_index("mu"),
                      kN1P = series_index("N1_P"), kN0P = series_index("N0_P"),
                      kPressure = series_index("pressure"), kTau = series_index("tau"),
                      kN1 = series_index("N1"), kN0 = series_index("N0"),
                      kBeta = series_index("beta"), kDTrace = series_index("D_trace");

Cell cell_of(const SeriesValues& row) {
  return Cell{row[kLx], row[kLy], row[kLz], row[kXy], row[kXz], row[kYz]};
}

Mat3 stress_of(const SeriesValues& row) {
  const double xx = row[kSxx], yy = row[kSyy], zz = row[kSzz];
  const double xy = row[kSxy], xz = row[kSxz], yz = row[kSyz];
  return Mat3{{{xx, xy, xz}, {xy, yy, yz}, {xz, yz, zz}}};
}

Mat3 fabric_of(const SeriesValues& row) {
  const double xx = row[kFxx], yy = row[kFyy], zz = row[kFzz];
  const double xy = row[kFxy], xz = row[kFxz], yz = row[kFyz];
  return Mat3{{{xx, xy, xz}, {xy, yy, yz}, {xz, yz, zz}}};
}

bool positive_finite(double v) {
  return std::isfinite(v) && v > 0;
}

}  // namespace

SampleHistory history_after_first_sample(const SeriesValues& row) {
  return SampleHistory{cell_of(row), row[kTime], row[kStrain]};
}

void derive_series_columns(SeriesValues& row, double mean_diameter, double rho_p,
                           SampleHistory& history, bool with_beta) {
  row[kAc] = fabric_anisotropy(fabric_of(row));
  const Cell cell = cell_of(row);
  const double interval = row[kTime] - history.time;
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
    for (std::size_t i = 0; i < kSeriesColumns.size(); ++i) {
      if (is_derived_series_column(kSeriesColumns[i]) && i != kAc) row[i] = nan;
    }
    return;
  }
  const FlowObservables flow =
      flow_observables(stress_of(row), rates, mean_diameter, rho_p, with_beta);
  history.strain += rates.g * interval;
  history.unwrapped = unwrapped;
  history.time = row[kTime];
  row[kStrain] = history.strain;
  // As visit_flow_values names them (observables.hpp), by index.
  row[kShearRate] = rates.g;
  row[kGdot] = rates.gdot;
  row[kI] = flow.I;
  row[kIPaper] = flow.I_paper;
  row[kMu] = flow.mu;
  row[kN1P] = flow.N1_P;
  row[kN0P] = flow.N0_P;
  row[kPressure] = flow.pressure;
  row[kTau] = flow.mu * flow.pressure;
  row[kN1] = flow.N1_P * flow.pressure;
  row[kN0] = flow.N0_P * flow.pressure;
  row[kBeta] = flow.beta;
  row[kDTrace] = trace(rates.D);
}

}  // namespace rheo
