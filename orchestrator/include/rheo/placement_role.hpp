#pragma once
// Why a job of a state exists (placement_jobs.role) and how a target stands (placements.status;
// docs/placement.md): the one codec between these enums and the words the database stores.
#include <string>

namespace rheo {

enum class PlacementRole {
  grid,         ///< from the state's mu_ext list
  probe,        ///< a probe of one I target (realization 0)
  realization,  ///< a further realization at the mu_ext found for a target
  arrest,       ///< an arrest-boundary probe (every realization of one mu_ext)
};
std::string to_string(PlacementRole role);
PlacementRole placement_role_from_string(const std::string& text);  ///< throws invalid_argument

/// How a target (or the arrest boundary) of a state stands (placements.status).
enum class PlacementStatus { searching, reached, unreachable };
std::string to_string(PlacementStatus status);
PlacementStatus placement_status_from_string(const std::string& text);  ///< throws invalid_argument

/// placements.kind of an I target and of an arrest boundary.
inline constexpr const char* kITargetKind = "I_target";
inline constexpr const char* kArrestBoundaryKind = "arrest_boundary";

}  // namespace rheo
