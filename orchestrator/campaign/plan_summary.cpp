#include "rheo/campaign.hpp"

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
  for (std::size_t i = 0; i < campaign.states.size(); ++i) {
    const CampaignState& state = campaign.states[i];
    states.push_back({{"index", i},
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
  return {{"campaign", campaign.name},
          {"file", campaign.file.string()},
          {"seed", campaign.seed},
          {"realizations", campaign.realizations},
          {"total_states", campaign.states.size()},
          {"total_jobs", campaign.jobs.size()},
          {"total_cost", total_cost},
          {"cost_unit", "particle-steps (N x max_steps per job, an upper bound)"},
          {"core_hours_upper_bound", total_cost / kParticleStepsPerCoreSecond / 3600.0},
          {"states", states}};
}

}  // namespace rheo
