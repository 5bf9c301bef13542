#pragma once
// The cost model's estimate of what is left of a campaign, as `plan` and `status` show it
// (docs/placement.md, "Cost model").
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <vector>

#include "rheo/campaign.hpp"
#include "rheo/cost_model.hpp"
#include "rheo/store.hpp"

namespace rheo::cli {

struct RemainingCost {
  CostEstimate estimate;
  double particle_steps_per_core_second = 0;  ///< the model's speed
  std::size_t calibration_runs = 0;           ///< runs the speed comes from (0: the default)
  int cores = 1;                              ///< of this machine, for the ETA

  /// Wall-clock hours of estimate.core_seconds on all the cores (at least one).
  double eta_hours() const;
};

/// The runnable jobs of campaign CAMPAIGN_ID in STORE, counted per point.
std::vector<RemainingJob> runnable_in_store(const Store& store, std::int64_t campaign_id);

/// What RUNNABLE and the placement still to come of CAMPAIGN cost, at the speed and steps of
/// the campaign's finished runs in STORE; with STORE null or no CAMPAIGN_ID, at the built-in
/// speed and max_steps for every run (no placement recorded). Cores: hardware_cores().
RemainingCost remaining_cost(const Campaign& campaign, const Store* store,
                             std::optional<std::int64_t> campaign_id,
                             const std::vector<RemainingJob>& runnable);

/// The "remaining" object of `plan --json` and `status --json` (docs/placement.md).
nlohmann::json to_json(const RemainingCost& cost);

/// The "remaining: N jobs ..., about T (at most U), ETA ..." line.
void print_remaining_cost(const RemainingCost& cost, std::ostream& out);

}  // namespace rheo::cli
