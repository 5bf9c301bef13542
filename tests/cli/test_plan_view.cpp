// The text and JSON of `rheosweep plan`, from the typed campaign and its plan summary.
#include <gtest/gtest.h>

#include <sstream>

#include "plan_view.hpp"
#include "rheo/campaign.hpp"

using namespace rheo;
using namespace rheo::cli;

namespace {

// A state that places runs by I_target and arrest_boundary, one with a mu_ext list and one
// with a target in the paper's convention.
Campaign placement_campaign() {
  return campaign_from_json(nlohmann::json::parse(R"({
      "name": "place", "seed": 5, "realizations": 2,
      "run": {"min_steps": 1000, "max_steps": 2000},
      "states": [
        {"P": 1e-3, "N": 300, "I_target": [1e-4, 0.02], "I_convention": "standard",
         "arrest_boundary": {"tolerance": 0.01, "realizations": 2}},
        {"P": 1e-3, "N": 400, "mu_ext": [0.3, 0.4]},
        {"P": 1e-2, "N": 300, "I_target": [0.01], "I_tolerance": 0.1}]})"),
                            "/tmp/place.json");
}

RemainingCost default_speed_cost(std::size_t jobs, double placement_runs) {
  RemainingCost cost;
  cost.estimate.jobs = jobs;
  cost.estimate.placement_runs = placement_runs;
  cost.estimate.core_seconds = 2.2;
  cost.estimate.upper_bound_core_seconds = 2.2;
  cost.particle_steps_per_core_second = 8e6;
  cost.cores = 2;
  return cost;
}

}  // namespace

// The text `plan` printed before it printed from the typed plan (the same campaign run through
// the JSON-reading code gave these lines, byte for byte).
TEST(PlanView, PlacementColumnsTotalsAndTheDatabaseLine) {
  const Campaign campaign = placement_campaign();
  const PlanSummary summary = summarize_plan(campaign);
  PlanAgainstDatabase against;
  against.file = "a.db";
  against.new_jobs = 1;
  against.finished = 2;
  against.rerun = 3;
  against.resume = 4;
  std::ostringstream out;
  print_plan(campaign, summary, default_speed_cost(4, 24), against, out);
  EXPECT_EQ(out.str(),
            "campaign \"place\" (/tmp/place.json)\n"
            "state      P    N  mu_ext   placement                           ranks  max_steps  "
            "jobs     cost  placed_runs\n"
            "-----  -----  ---  -------  ----------------------------------  -----  ---------  "
            "----  -------  -----------\n"
            "    0  0.001  300  -        I 0.0001,0.02 +-15%; arrest +-0.01      1       2000  "
            "   0        0  ~20\n"
            "    1  0.001  400  0.3,0.4  -                                       1       2000  "
            "   4  3.2e+06  ~0\n"
            "    2   0.01  300  -        I_paper 0.01 +-10%                      1       2000  "
            "   0        0  ~4\n"
            "3 states, 2 realizations: 4 simulations + about 24 placed by I_target / "
            "arrest_boundary (3 probes per target); estimated cost 1.76e+07 particle-steps (at "
            "most 0.0 core-minutes)\n"
            "remaining: 4 jobs + about 24 placed runs, about 2 core-seconds (at most 2 "
            "core-seconds), ETA under 1 min on 2 cores; 8e+06 particle-steps per core-second "
            "(default: no finished run yet)\n"
            "against a.db: 1 new, 2 finished, 3 to re-run (failed), 4 to resume; `run` would "
            "start 8\n");
}

TEST(PlanView, WithoutPlacementTheTableHasNoPlacementColumns) {
  const Campaign campaign =
      campaign_from_json(nlohmann::json::parse(R"({"name": "small", "seed": 1, "realizations": 1,
          "run": {"max_steps": 3000000},
          "states": [{"P": 1e-4, "N": 1000, "mu_ext": [0.1, 0.2], "mpi_ranks": 4}]})"),
                         "small.json");
  std::ostringstream out;
  print_plan(campaign, summarize_plan(campaign), default_speed_cost(2, 0), std::nullopt, out);
  EXPECT_EQ(out.str(),
            "campaign \"small\" (small.json)\n"
            "state       P     N  mu_ext   ranks  max_steps  jobs   cost\n"
            "-----  ------  ----  -------  -----  ---------  ----  -----\n"
            "    0  0.0001  1000  0.1,0.2      4    3000000     2  6e+09\n"
            "1 states, 1 realization: 2 simulations; estimated cost 6e+09 particle-steps (at most "
            "12.5 core-minutes)\n"
            "remaining: 2 jobs, about 2 core-seconds (at most 2 core-seconds), ETA under 1 min on "
            "2 cores; 8e+06 particle-steps per core-second (default: no finished run yet)\n");
}

TEST(PlanView, JsonIsThePlanSummaryWithRemainingAndDatabase) {
  const Campaign campaign = placement_campaign();
  const PlanSummary summary = summarize_plan(campaign);
  PlanAgainstDatabase against;
  against.file = "a.db";
  against.new_jobs = 4;
  const auto doc = plan_to_json(campaign, summary, default_speed_cost(4, 24), against);
  nlohmann::json expected = plan_summary(campaign);
  expected["remaining"] = to_json(default_speed_cost(4, 24));
  expected["db"] = {{"file", "a.db"}, {"new", 4},    {"finished", 0},
                    {"rerun", 0},     {"resume", 0}, {"to_run", 4}};
  EXPECT_EQ(doc, expected);
  EXPECT_EQ(doc["expected_placement_runs"], 24);
  EXPECT_EQ(doc["states"][0]["expected_placement_runs"], 20);
  EXPECT_FALSE(
      plan_to_json(campaign, summary, default_speed_cost(4, 24), std::nullopt).contains("db"));
}
