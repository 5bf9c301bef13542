#include "rheo/campaign.hpp"
#include "rheo/placement.hpp"

namespace rheo {

PlanSummary summarize_plan(const Campaign& campaign) {
  PlanSummary summary;
  summary.states.resize(campaign.states.size());
  for (const auto& job : campaign.jobs) {
    PlanSummary::State& state = summary.states.at(job.state_index);
    ++state.jobs;
    state.cost += job.cost;
    summary.total_cost += job.cost;
  }
  for (std::size_t i = 0; i < campaign.states.size(); ++i) {
    const CampaignState& state = campaign.states[i];
    const int placed = expected_placement_runs(state, campaign.realizations);
    summary.states[i].expected_placement_runs = placed;
    summary.expected_placement_runs += placed;
    summary.placement_cost +=
        placed * static_cast<double>(state.N) * static_cast<double>(state.run.max_steps);
  }
  summary.core_hours_upper_bound =
      (summary.total_cost + summary.placement_cost) / kParticleStepsPerCoreSecond / 3600.0;
  return summary;
}

nlohmann::json plan_summary_to_json(const Campaign& campaign, const PlanSummary& summary) {
  nlohmann::json states = nlohmann::json::array();
  for (std::size_t i = 0; i < campaign.states.size(); ++i) {
    const CampaignState& state = campaign.states[i];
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
                      {"expected_placement_runs", summary.states.at(i).expected_placement_runs},
                      {"where", state.where},
                      {"P", state.P},
                      {"N", state.N},
                      {"mu_ext", state.mu_ext},
                      {"isotropic", state.isotropic},
                      {"mpi_ranks", state.mpi_ranks},
                      {"min_steps", state.run.min_steps},
                      {"max_steps", state.run.max_steps},
                      {"sample_interval", state.run.sample_interval},
                      {"jobs", summary.states.at(i).jobs},
                      {"cost", summary.states.at(i).cost}});
  }
  return {{"campaign", campaign.name},
          {"file", campaign.file.string()},
          {"seed", campaign.seed},
          {"realizations", campaign.realizations},
          {"total_states", campaign.states.size()},
          {"total_jobs", campaign.jobs.size()},
          {"total_cost", summary.total_cost},
          {"expected_placement_runs", summary.expected_placement_runs},
          {"placement_cost", summary.placement_cost},
          {"cost_unit", "particle-steps (N x max_steps per job, an upper bound)"},
          {"core_hours_upper_bound", summary.core_hours_upper_bound},
          {"states", states}};
}

nlohmann::json plan_summary(const Campaign& campaign) {
  return plan_summary_to_json(campaign, summarize_plan(campaign));
}

}  // namespace rheo
