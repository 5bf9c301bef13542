#pragma once
// Internal to the analysis sources: grouping of points by (P, N) state.
#include <cstddef>
#include <filesystem>
#include <vector>

#include "rheo/analysis.hpp"

namespace rheo::analysis_detail {

/// True when two applied pressures are the same target (relative difference <= 1e-9).
bool same_pressure(double a, double b);

struct StateGroup {
  double P = 0;
  long long N = 0;
  std::vector<std::size_t> indices;  ///< into the points, in input order
};

/// Runs gnuplot on SCRIPT (argument vector, stdin /dev/null; stderr appended to STDERR_LOG
/// when given). False if gnuplot is not on PATH; throws std::runtime_error if it fails.
bool run_gnuplot_script(const std::filesystem::path& script,
                        const std::filesystem::path& stderr_log = {});

/// Groups POINTS by (P, N); groups sorted by P, then N.
std::vector<StateGroup> group_by_state(const std::vector<RheologyPoint>& points);

}  // namespace rheo::analysis_detail
