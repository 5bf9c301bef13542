#pragma once
// The columns of a series row that follow from the others (docs/database.md, "Time series"):
// the rate columns (strain, shear_rate, gdot_paper, I, I_paper, mu, N1_P, N0_P, pressure, tau,
// N1, N0, beta, D_trace) from the box, the stress and the time of this sample and of the one
// before, and a_c from the fabric. The worker computes its rows with this code and the Store
// recomputes them on read with the same code, so the database keeps only the stored columns
// (kStoredSeriesColumns) and what it returns is bit for bit what the worker wrote.
#include <array>
#include <string_view>

#include "rheo/observables.hpp"
#include "rheo/run_analysis.hpp"

namespace rheo {

/// The columns of kSeriesColumns that are measured, not derived: what the database keeps
/// (step first, then in this order).
inline constexpr std::array<std::string_view, 23> kStoredSeriesColumns{
    "step",      "time",      "phi",       "Z",         "fabric_xx", "fabric_yy",
    "fabric_zz", "fabric_xy", "fabric_xz", "fabric_yz", "ke",        "lx",
    "ly",        "lz",        "xy",        "xz",        "yz",        "sigma_xx",
    "sigma_yy",  "sigma_zz",  "sigma_xy",  "sigma_xz",  "sigma_yz"};

/// True for the columns of kSeriesColumns that derive_series_columns computes.
constexpr bool is_derived_series_column(std::string_view name) {
  for (std::string_view stored : kStoredSeriesColumns) {
    if (stored == name) return false;
  }
  return true;
}

/// Carried from one sample to the next.
struct SampleHistory {
  Cell unwrapped;     ///< previous cell with flips undone
  double time = 0;    ///< time of the previous sample
  double strain = 0;  ///< accumulated engineering strain: sum of g * interval
};

/// The history after ROW when ROW is the first sample of a run that started from a box without
/// tilt (every run: the worker's packing is cubic): its own cell is its unwrapped cell.
SampleHistory history_after_first_sample(const SeriesValues& row);

/// Fills the derived columns of ROW from its stored columns and HISTORY (the sample before), and
/// advances HISTORY to ROW. mean_diameter and rho_p are the packing's. A row whose interval is
/// not > 0 or whose box lengths are not > 0 gets NaN in every rate column and leaves HISTORY as
/// it was. Never throws. Without WITH_BETA, beta is left NaN (its eigen-decomposition is most
/// of the cost; a reader that does not return beta skips it).
void derive_series_columns(SeriesValues& row, double mean_diameter, double rho_p,
                           SampleHistory& history, bool with_beta = true);

}  // namespace rheo
