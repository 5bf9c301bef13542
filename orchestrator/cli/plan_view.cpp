#include "plan_view.hpp"

#include <cstdio>
#include <string>
#include <vector>

#include "table.hpp"

namespace rheo::cli {
namespace {

std::string number_list(const std::vector<double>& values) {
  std::string out;
  for (double v : values) out += (out.empty() ? "" : ",") + format_g(v);
  return out;
}

// The placement column: "I_paper 0.01,0.02 +-15%", "arrest +-0.005", both, or "-".
std::string placement_cell(const CampaignState& state) {
  std::string placement;
  if (!state.I_target.empty()) {
    placement = std::string(state.I_target_paper ? "I_paper" : "I") + " " +
                number_list(state.I_target) + " +-" + format_g(100 * state.I_tolerance) + "%";
  }
  if (state.arrest_boundary) {
    placement += std::string(placement.empty() ? "" : "; ") + "arrest +-" +
                 format_g(state.arrest_boundary->tolerance);
  }
  return placement.empty() ? "-" : placement;
}

}  // namespace

nlohmann::json plan_to_json(const Campaign& campaign, const PlanSummary& summary,
                            const RemainingCost& remaining,
                            const std::optional<PlanAgainstDatabase>& against) {
  nlohmann::json doc = plan_summary_to_json(campaign, summary);
  doc["remaining"] = to_json(remaining);
  if (against) {
    doc["db"] = {{"file", against->file},         {"new", against->new_jobs},
                 {"finished", against->finished}, {"rerun", against->rerun},
                 {"resume", against->resume},     {"to_run", against->to_run()}};
  }
  return doc;
}

void print_plan(const Campaign& campaign, const PlanSummary& summary,
                const RemainingCost& remaining, const std::optional<PlanAgainstDatabase>& against,
                std::ostream& out) {
  const bool any_placement = summary.expected_placement_runs > 0;
  std::vector<std::string> header{"state", "P",         "N",    "mu_ext",
                                  "ranks", "max_steps", "jobs", "cost"};
  if (any_placement) {
    header.insert(header.begin() + 4, "placement");
    header.emplace_back("placed_runs");
  }
  Table table(header);
  for (std::size_t i = 0; i < campaign.states.size(); ++i) {
    const CampaignState& state = campaign.states[i];
    const PlanSummary::State& planned = summary.states.at(i);
    std::vector<std::string> row{std::to_string(i),
                                 format_g(state.P),
                                 std::to_string(state.N),
                                 state.mu_ext.empty() ? "-" : number_list(state.mu_ext),
                                 std::to_string(state.mpi_ranks),
                                 std::to_string(state.run.max_steps),
                                 std::to_string(planned.jobs),
                                 format_g(planned.cost)};
    if (any_placement) {
      row.insert(row.begin() + 4, placement_cell(state));
      row.push_back("~" + std::to_string(planned.expected_placement_runs));
    }
    table.add(row);
  }
  out << "campaign \"" << campaign.name << "\" (" << campaign.file.string() << ")\n";
  table.print(out);
  const double core_hours = summary.core_hours_upper_bound;
  char hours[48];
  if (core_hours >= 1.0) {
    std::snprintf(hours, sizeof hours, "%.1f core-hours", core_hours);
  } else {
    std::snprintf(hours, sizeof hours, "%.1f core-minutes", core_hours * 60.0);
  }
  out << campaign.states.size() << " states, " << campaign.realizations << " realization"
      << (campaign.realizations == 1 ? "" : "s") << ": " << campaign.jobs.size() << " simulations";
  if (any_placement) {
    out << " + about " << summary.expected_placement_runs
        << " placed by I_target / arrest_boundary (3 probes per target)";
  }
  out << "; estimated cost " << format_g(summary.total_cost + summary.placement_cost)
      << " particle-steps (at most " << hours << ")\n";
  print_remaining_cost(remaining, out);
  if (against) {
    out << "against " << against->file << ": " << against->new_jobs << " new, " << against->finished
        << " finished, " << against->rerun << " to re-run (failed), " << against->resume
        << " to resume; `run` would start " << against->to_run() << '\n';
  }
}

}  // namespace rheo::cli
