#pragma once
// Internal to the analysis sources: grouping of points by (P, N) state.
#include <cstddef>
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

/// Groups POINTS by (P, N); groups sorted by P, then N.
std::vector<StateGroup> group_by_state(const std::vector<RheologyPoint>& points);

/// The fit of state (P, N) in FITS (not the pooled row), or nullptr.
const StateFit* find_state_fit(const std::vector<StateFit>& fits, double P, long long N);

}  // namespace rheo::analysis_detail
