#pragma once
// `rheosweep status` per campaign: its I targets and arrest boundaries (the `targets` view,
// docs/placement.md) and the cost model's estimate of what is left.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <vector>

#include "remaining_cost.hpp"
#include "rheo/store.hpp"

namespace rheo::cli {

struct PlacementAndCost {
  std::vector<PlacementRecord> targets;  ///< Store::placements, in its order
  RemainingCost remaining;
};

/// The placement and remaining cost of campaign CAMPAIGN_ID of STORE; none for a campaign
/// whose stored document this build cannot read (written by another version).
std::optional<PlacementAndCost> placement_and_cost(const Store& store, std::int64_t campaign_id);

/// The "targets" array of `status --json`: one object per record, absent values as null.
nlohmann::json targets_to_json(const std::vector<PlacementRecord>& targets);

/// "targets:" and their table (when there are any), then the remaining-cost line.
void print_placement_and_cost(const PlacementAndCost& progress, std::ostream& out);

}  // namespace rheo::cli
