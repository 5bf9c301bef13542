#include "rheo/campaign.hpp"
#include "rheo/placement.hpp"

namespace rheo {

nlohmann::json plan_summary(const Campaign& campaign) {
  std::vector<std::size_t> jobs_per_state(campaign.states.size(), 0);
  std::vector<double> cost_per_state(campaign.states.size(), 0.0);
  double total_cost = 0;
  for (const auto& job : campaign.jobs) {
    ++jobs_per_state.at(job.state_index);
    cost_per_state.at(job.state_index) += job.cost;
    total_cost += job.cost;
  }
  nlohmann::json states = nlohmann::json::array();
  int total_placed = 0;
  double placed_cost = 0;
  for (std::size_t i = 0; i < campaign.states.size(); ++i) {
    const CampaignState& state = campaign.states[i];
    const int placed = expected_placement_runs(state, campaign.realizations);
    total_placed += placed;
    placed_cost += placed * static_cast<double>(state.N) * static_cast<double>(state.run.max_steps);
    nlohmann::json boundary = nullptr;
    if (state.arrest_boundary) {
      boundary = {{"tolerance", state.arrest_boundary->tolerance},
                  {"realizations", state.arrest_boundary->realizations},
                  {"max_probes", state.arrest_boundary->max_probes}};
    }
    states.push_back({{"index", i},
                      {"I_target", state.I_target},
                      {"I_tolerance", state.I_tolerance},
                      {"I_convention", state.I_target_paper ? "paper" : "standard"},
                      {"max_probes", state.max_probes},
                      {"arrest_boundary", boundary},
                      {"expected_placement_runs", placed},
                      {"where", state.where},
                      {"P", state.P},
                      {"N", state.N},
                      {"mu_ext", state.mu_ext},
                      {"isotropic", state.isotropic},
                      {"mpi_ranks", state.mpi_ranks},
                      {"min_steps", state.run.min_steps},
                      {"max_steps", state.run.max_steps},
                      {"sample_interval", state.run.sample_interval},
                      {"jobs", jobs_per_state[i]},
                      {"cost", cost_per_state[i]}});
  }
  return {
      {"campaign", campaign.name},
      {"file", campaign.file.string()},
      {"seed", campaign.seed},
      {"realizations", campaign.realizations},
      {"total_states", campaign.states.size()},
      {"total_jobs", campaign.jobs.size()},
      {"total_cost", total_cost},
      {"expected_placement_runs", total_placed},
      {"placement_cost", placed_cost},
      {"cost_unit", "particle-steps (N x max_steps per job, an upper bound)"},
      {"core_hours_upper_bound", (total_cost + placed_cost) / kParticleStepsPerCoreSecond / 3600.0},
      {"states", states}};
}

}  // namespace rheo
