#include "rheo/worker/sample.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace rheo::worker {

std::size_t series_column(std::string_view name) {
  for (std::size_t i = 0; i < kSeriesColumns.size(); ++i) {
    if (kSeriesColumns[i] == name) return i;
  }
  throw std::out_of_range("series.csv has no column \"" + std::string(name) + "\"");
}

Mat3 cauchy_stress(const std::array<double, 6>& p) {
  return stress_from_lammps_pressure(p[0], p[1], p[2], p[3], p[4], p[5]);
}

bool raw_state_finite(const RawState& raw) {
  const Cell& c = raw.cell;
  for (double v : {c.lx, c.ly, c.lz, c.xy, c.xz, c.yz, raw.kinetic_energy, raw.contact_sum}) {
    if (!std::isfinite(v)) return false;
  }
  for (double v : raw.pressure) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

SeriesRow make_sample(const RawState& raw, const PackingProperties& packing,
                      SampleHistory& history) {
  const double interval = raw.time - history.time;
  if (!(interval > 0)) {
    throw std::invalid_argument("make_sample: sample time " + std::to_string(raw.time) +
                                " not after previous " + std::to_string(history.time));
  }
  (void)unwrap_cell(history.unwrapped, raw.cell);  // throws for a box length that is not > 0
  const Mat3 sigma = cauchy_stress(raw.pressure);
  const double atoms = static_cast<double>(packing.atoms);

  SeriesRow row{};
  auto set = [&row](std::string_view name, double value) { row[series_column(name)] = value; };
  set("step", static_cast<double>(raw.step));
  set("time", raw.time);
  set("phi", volume_fraction(packing.sum_d3, cell_volume(raw.cell)));
  set("Z", raw.contact_sum / atoms);
  set("fabric_xx", raw.fabric[0]);
  set("fabric_yy", raw.fabric[1]);
  set("fabric_zz", raw.fabric[2]);
  set("fabric_xy", raw.fabric[3]);
  set("fabric_xz", raw.fabric[4]);
  set("fabric_yz", raw.fabric[5]);
  set("ke", raw.kinetic_energy / atoms);
  set("lx", raw.cell.lx);
  set("ly", raw.cell.ly);
  set("lz", raw.cell.lz);
  set("xy", raw.cell.xy);
  set("xz", raw.cell.xz);
  set("yz", raw.cell.yz);
  set("sigma_xx", sigma[0][0]);
  set("sigma_yy", sigma[1][1]);
  set("sigma_zz", sigma[2][2]);
  set("sigma_xy", sigma[0][1]);
  set("sigma_xz", sigma[0][2]);
  set("sigma_yz", sigma[1][2]);
  derive_series_columns(row, packing.mean_diameter, packing.rho_p, history);
  return row;
}

}  // namespace rheo::worker
