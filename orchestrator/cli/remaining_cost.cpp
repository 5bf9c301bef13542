#include "remaining_cost.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "rheo/local_executor.hpp"
#include "table.hpp"

namespace rheo::cli {

double RemainingCost::eta_hours() const {
  return estimate.core_seconds / 3600.0 / std::max(1, cores);
}

std::vector<RemainingJob> runnable_in_store(const Store& store, std::int64_t campaign_id) {
  std::vector<RemainingJob> jobs;
  for (const auto& point : store.runnable_points(campaign_id)) {
    jobs.push_back(remaining_job(point));
  }
  return jobs;
}

RemainingCost remaining_cost(const Campaign& campaign, const Store* store,
                             std::optional<std::int64_t> campaign_id,
                             const std::vector<RemainingJob>& runnable) {
  const bool known = store != nullptr && campaign_id.has_value();
  const CostModel model(known ? store->cost_samples(*campaign_id) : std::vector<CostSample>{});
  const auto placements = known ? store->placements(*campaign_id) : std::vector<PlacementRecord>{};
  RemainingCost cost;
  cost.estimate = estimate_remaining(campaign, model, runnable, placements);
  cost.particle_steps_per_core_second = model.particle_steps_per_core_second();
  cost.calibration_runs = model.calibration_runs();
  cost.cores = hardware_cores();
  return cost;
}

nlohmann::json to_json(const RemainingCost& cost) {
  const CostEstimate& estimate = cost.estimate;
  return {{"jobs", estimate.jobs},
          {"placement_runs", estimate.placement_runs},
          {"particle_steps", estimate.particle_steps},
          {"core_hours", estimate.core_seconds / 3600.0},
          {"core_hours_upper_bound", estimate.upper_bound_core_seconds / 3600.0},
          {"particle_steps_per_core_second", cost.particle_steps_per_core_second},
          {"calibration_runs", cost.calibration_runs},
          {"cores", cost.cores},
          {"eta_hours", cost.eta_hours()}};
}

void print_remaining_cost(const RemainingCost& cost, std::ostream& out) {
  const double eta_h = cost.eta_hours();
  char eta[48];
  if (eta_h >= 1.0) {
    std::snprintf(eta, sizeof eta, "%.1f h", eta_h);
  } else if (eta_h * 60.0 < 1.0) {
    std::snprintf(eta, sizeof eta, "under 1 min");
  } else {
    std::snprintf(eta, sizeof eta, "%.0f min", std::ceil(eta_h * 60.0));
  }
  const CostEstimate& estimate = cost.estimate;
  out << "remaining: " << estimate.jobs << " jobs";
  if (estimate.placement_runs > 0) {
    out << " + about " << format_g(estimate.placement_runs) << " placed runs";
  }
  out << ", about " << format_core_time(estimate.core_seconds) << " (at most "
      << format_core_time(estimate.upper_bound_core_seconds) << "), ETA " << eta << " on "
      << cost.cores << " cores; " << format_g(cost.particle_steps_per_core_second)
      << " particle-steps per core-second "
      << (cost.calibration_runs > 0
              ? "from " + std::to_string(cost.calibration_runs) + " finished runs"
              : std::string("(default: no finished run yet)"))
      << '\n';
}

}  // namespace rheo::cli
