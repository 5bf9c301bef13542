#pragma once
// One sample of the running simulation: the raw state read from LAMMPS between run chunks and
// the series.csv row derived from it (columns: rheo::kSeriesColumns). Pure functions.
#include <array>
#include <cstdint>

#include "rheo/observables.hpp"
#include "rheo/series_derive.hpp"
#include "rheo/series_format.hpp"

namespace rheo::worker {

using SeriesRow = SeriesValues;

/// Column index of NAME in kSeriesColumns; throws std::out_of_range for an unknown name.
std::size_t series_column(std::string_view name);

/// What the worker reads from LAMMPS at the end of a chunk.
struct RawState {
  std::int64_t step = 0;
  double time = 0;
  Cell cell;                         ///< box as LAMMPS has it now (after any flip)
  std::array<double, 6> pressure{};  ///< LAMMPS pressure tensor pxx pyy pzz pxy pxz pyz
  double contact_sum = 0;            ///< sum over atoms of compute contact/atom = 2 x contacts
  std::array<double, 6> fabric{};    ///< compute fabric ... contact: xx yy zz xy xz yz
  double kinetic_energy = 0;         ///< total translational kinetic energy
  double atoms = 0;                  ///< current global atom count
};

/// Constant properties of the packing needed by the observables.
struct PackingProperties {
  std::int64_t atoms = 0;
  double sum_d3 = 0;  ///< sum of d_i^3
  double mean_diameter = 0;
  double rho_p = 0;
};

/// Derives the series row from RAW; HISTORY is advanced to this sample. The velocity gradient is
/// the finite difference of the unwrapped cell since HISTORY.time.
SeriesRow make_sample(const RawState& raw, const PackingProperties& packing,
                      SampleHistory& history);

/// Cauchy stress (tension positive) from a LAMMPS pressure tensor.
Mat3 cauchy_stress(const std::array<double, 6>& pressure);

/// True when every raw quantity is finite (box, stress, energy).
bool raw_state_finite(const RawState& raw);

}  // namespace rheo::worker
