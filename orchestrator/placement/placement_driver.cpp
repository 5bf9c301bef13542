#include "rheo/placement_driver.hpp"

#include <spdlog/spdlog.h>

#include <cstdio>
#include <set>

namespace rheo {
namespace {

std::string fmt(double value) {
  return placement_number(value);
}

}  // namespace

PlacementDriver::PlacementDriver(const Campaign& campaign, Store& store, std::int64_t campaign_id,
                                 std::filesystem::path jobs_root)
    : campaign_(campaign),
      store_(store),
      campaign_id_(campaign_id),
      jobs_root_(std::move(jobs_root)) {}

std::vector<std::string> PlacementDriver::top_up() {
  std::vector<std::string> fresh;
  if (!has_placement(campaign_)) return fresh;
  std::map<std::pair<double, std::int64_t>, std::size_t> state_of;
  for (std::size_t s = 0; s < campaign_.states.size(); ++s) {
    const CampaignState& state = campaign_.states[s];
    if (!state.I_target.empty() || state.arrest_boundary) state_of[{state.P, state.N}] = s;
  }
  std::map<std::size_t, std::vector<PlacementRun>> runs_of;
  std::vector<PlacedJob> relink;
  std::set<std::string> checked;
  for (const PlacementJobRow& row : store_.placement_runs(campaign_id_)) {
    const auto it = state_of.find({row.P, row.N});
    if (it == state_of.end()) continue;
    const std::size_t s = it->second;
    const CampaignState& state = campaign_.states[s];
    if (row.role != PlacementRole::grid) {
      // A job placement made earlier counts only while its physics is still the campaign's
      // (a changed protocol makes a different job id; the search then starts over).
      const PlannedJob expected = planned_job(campaign_, s, row.mu_ext, row.realization);
      if (expected.job_id != row.job_id) continue;
      if (!row.in_campaign && checked.insert(row.job_id).second) {
        relink.push_back({expected, row.role, row.target});
        if (!is_terminal(row.status)) fresh.push_back(row.job_id);
      }
    }
    PlacementRun run;
    run.job_id = row.job_id;
    run.mu_ext = row.mu_ext;
    run.realization = row.realization;
    run.status = row.status;
    run.I = state.I_target_paper ? row.I_paper : row.I;
    run.I_err = state.I_target_paper ? row.I_paper_err : row.I_err;
    run.reason = row.reason;
    run.role = row.role;
    run.target = row.target;
    runs_of[s].push_back(std::move(run));
  }
  if (!relink.empty()) store_.add_placement_jobs(campaign_id_, relink, jobs_root_);

  std::vector<PlacedJob> created;
  std::vector<PlacementRecord> records;
  last_.clear();
  for (const auto& [key, s] : state_of) {
    const CampaignState& state = campaign_.states[s];
    StatePlacement placement = place_state(state, campaign_.realizations, runs_of[s]);
    std::set<std::string> existing;
    for (const auto& run : runs_of[s]) existing.insert(run.job_id);
    for (const PlacementRequest& request : placement.requests) {
      PlannedJob job = planned_job(campaign_, s, request.mu_ext, request.realization);
      if (!existing.count(job.job_id)) fresh.push_back(job.job_id);
      created.push_back({std::move(job), request.role, request.target});
    }
    for (const PlacementOutcome& outcome : placement.outcomes) {
      PlacementRecord record;
      record.P = state.P;
      record.N = state.N;
      record.kind = outcome.arrest_boundary ? kArrestBoundaryKind : kITargetKind;
      record.target = outcome.target;
      record.I_convention = state.I_target_paper ? "paper" : "standard";
      record.tolerance =
          outcome.arrest_boundary ? state.arrest_boundary->tolerance : state.I_tolerance;
      record.status = outcome.status;
      record.mu_ext = outcome.mu_ext;
      record.I = outcome.I;
      record.I_err = outcome.I_err;
      record.lo = outcome.lo;
      record.hi = outcome.hi;
      record.probes = outcome.probes;
      record.reason = outcome.reason;
      records.push_back(record);

      const std::string what =
          "P=" + fmt(state.P) + " N=" + std::to_string(state.N) + " " +
          (outcome.arrest_boundary ? "arrest boundary" : "I target " + fmt(outcome.target));
      std::string line = to_string(record.status);
      if (outcome.status == PlacementStatus::reached && outcome.mu_ext) {
        line += " at mu_ext=" + fmt(*outcome.mu_ext);
        if (outcome.I) line += " (I=" + fmt(*outcome.I) + ")";
        if (outcome.lo && outcome.hi && outcome.arrest_boundary) {
          line += " in [" + fmt(*outcome.lo) + ", " + fmt(*outcome.hi) + "]";
        }
      } else if (!outcome.reason.empty()) {
        line += ": " + outcome.reason;
      }
      if (said_[what] != line) {
        said_[what] = line;
        if (outcome.status == PlacementStatus::unreachable) {
          spdlog::warn("{}: {}", what, line);
        } else {
          spdlog::info("{}: {}", what, line);
        }
      }
    }
    last_.emplace(s, std::move(placement));
  }
  if (!created.empty()) store_.add_placement_jobs(campaign_id_, created, jobs_root_);
  store_.record_placements(campaign_id_, records);
  return fresh;
}

}  // namespace rheo
