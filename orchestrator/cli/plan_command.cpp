// `rheosweep plan`: the campaign's plan, and with --db what `run` would do against that
// database; printed by plan_view.
#include <iostream>
#include <vector>

#include "commands.hpp"
#include "exit_codes.hpp"
#include "plan_view.hpp"
#include "remaining_cost.hpp"
#include "rheo/campaign.hpp"
#include "rheo/cost_model.hpp"

namespace rheo::cli {

int cmd_plan(const std::filesystem::path& file, const std::optional<std::filesystem::path>& db,
             bool as_json) {
  const auto campaign = load_campaign(file);
  const PlanSummary summary = summarize_plan(campaign);

  std::optional<PlanAgainstDatabase> against;
  std::optional<RemainingCost> remaining;
  // Relative to a database: opened read-only, never created.
  if (db) {
    against.emplace();
    against->file = db->string();
    if (std::filesystem::exists(*db)) {
      auto store = Store::open(*db, Store::Mode::read_only);
      const auto id = store->campaign_id(campaign.name);
      // What run would run: the runnable jobs linked to the campaign (those of the file and
      // those placement made earlier), counted per point, and the jobs of the file that are not
      // among them (new, to re-run, or linked elsewhere).
      std::vector<RemainingJob> to_run;
      if (id) to_run = runnable_in_store(*store, *id);
      const auto entries = store->plan(campaign);
      for (std::size_t k = 0; k < entries.size(); ++k) {
        const PlanEntry& e = entries[k];
        if (e.kind == PlanEntry::Kind::finished) continue;
        const bool counted =
            e.linked && (e.status == JobStatus::pending || e.status == JobStatus::running);
        if (!counted) to_run.push_back(remaining_job(campaign.jobs[k]));
      }
      remaining = remaining_cost(campaign, store.get(), id, to_run);
      for (const auto& e : entries) {
        switch (e.kind) {
          case PlanEntry::Kind::new_job:
            ++against->new_jobs;
            break;
          case PlanEntry::Kind::finished:
            ++against->finished;
            break;
          case PlanEntry::Kind::rerun:
            ++against->rerun;
            break;
          case PlanEntry::Kind::resume:
            ++against->resume;
            break;
        }
      }
    } else {
      against->new_jobs = campaign.jobs.size();
    }
  }

  if (!remaining) {
    std::vector<RemainingJob> to_run;
    to_run.reserve(campaign.jobs.size());
    for (const auto& job : campaign.jobs) to_run.push_back(remaining_job(job));
    remaining = remaining_cost(campaign, nullptr, std::nullopt, to_run);
  }

  if (as_json) {
    std::cout << plan_to_json(campaign, summary, *remaining, against).dump(2) << '\n';
  } else {
    print_plan(campaign, summary, *remaining, against, std::cout);
  }
  return kExitSuccess;
}

}  // namespace rheo::cli
