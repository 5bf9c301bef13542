#pragma once
// `rheosweep plan`: a campaign's states, jobs and estimated cost, the cost model's estimate of
// what is left and, with --db, what `run` would do against that database (docs/cli.md).
#include <cstddef>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <string>

#include "remaining_cost.hpp"
#include "rheo/campaign.hpp"

namespace rheo::cli {

/// The campaign's jobs counted against a database (`plan --db`).
struct PlanAgainstDatabase {
  std::string file;  ///< the database as named on the command line
  std::size_t new_jobs = 0, finished = 0, rerun = 0, resume = 0;

  /// What `run` would start: new, re-run and resumed jobs.
  std::size_t to_run() const { return new_jobs + rerun + resume; }
};

/// The `plan --json` document: plan_summary_to_json with "remaining" and, with a database,
/// "db".
nlohmann::json plan_to_json(const Campaign& campaign, const PlanSummary& summary,
                            const RemainingCost& remaining,
                            const std::optional<PlanAgainstDatabase>& against);

/// The text of `plan`: the campaign (named by Campaign::file), a table of its states (with
/// placement columns when a state places runs), the totals, the remaining cost and, with a
/// database, what `run` would do.
void print_plan(const Campaign& campaign, const PlanSummary& summary,
                const RemainingCost& remaining, const std::optional<PlanAgainstDatabase>& against,
                std::ostream& out);

}  // namespace rheo::cli
