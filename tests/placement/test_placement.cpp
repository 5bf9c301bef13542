// Placement (rheo/placement.hpp) against a known flow rule: the decisions of place_state are
// fed back as runs whose I comes from the rule, as the orchestrator would, until nothing is
// left to run. No processes, no database.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <set>

#include "rheo/campaign.hpp"
#include "rheo/placement.hpp"

using namespace rheo;

namespace {

/// I(mu_ext) = ((mu - mu_c) / A)^(1/alpha) above mu_arrest, arrest below; log-normal noise.
struct Rule {
  double mu_c = 0.08, A = 0.6, alpha = 0.6, mu_arrest = 0.08, noise = 0.0, I_rel_err = 0.02;
  double I_of(double mu) const { return std::pow((mu - mu_c) / A, 1 / alpha); }
};

struct Loop {
  CampaignState state;
  int realizations = 3;
  Rule rule;
  std::vector<PlacementRun> runs;
  std::mt19937 rng{7};
  int rounds = 0;
  /// Decides; runs every request (the run's outcome from the rule); repeats until placement
  /// asks for nothing. Returns the last outcomes.
  std::vector<PlacementOutcome> run_to_end(const std::function<void(PlacementRun&)>& tamper = {}) {
    for (rounds = 0; rounds < 200; ++rounds) {
      const StatePlacement placement = place_state(state, realizations, runs);
      bool created = false;
      for (const auto& request : placement.requests) {
        const bool exists = std::any_of(runs.begin(), runs.end(), [&](const PlacementRun& r) {
          return r.mu_ext == request.mu_ext && r.realization == request.realization &&
                 r.role == request.role && r.target == request.target;
        });
        if (exists) continue;
        PlacementRun run;
        run.job_id = std::to_string(request.mu_ext) + "/" + std::to_string(request.realization);
        run.mu_ext = request.mu_ext;
        run.realization = request.realization;
        run.role = request.role;
        run.target = request.target;
        if (request.mu_ext < rule.mu_arrest || request.mu_ext <= rule.mu_c) {
          run.status = JobStatus::arrested;
        } else {
          std::normal_distribution<double> normal(0, 1);
          run.status = JobStatus::done;
          run.I = rule.I_of(request.mu_ext) * std::exp(rule.noise * normal(rng));
          run.I_err = rule.I_rel_err * *run.I;
        }
        if (tamper) tamper(run);
        // A job shared by two targets carries the same outcome.
        for (const auto& other : runs) {
          if (other.job_id == run.job_id) {
            run.status = other.status;
            run.I = other.I;
            run.I_err = other.I_err;
          }
        }
        runs.push_back(run);
        created = true;
      }
      if (!created) return placement.outcomes;
    }
    ADD_FAILURE() << "placement did not settle in 200 rounds";
    return {};
  }
  int jobs() const {
    std::set<std::string> ids;
    for (const auto& r : runs) ids.insert(r.job_id);
    return static_cast<int>(ids.size());
  }
};

CampaignState target_state(std::vector<double> targets) {
  CampaignState state;
  state.P = 1e-3;
  state.N = 1000;
  state.I_target = std::move(targets);
  return state;
}

}  // namespace

TEST(Placement, ReachesEveryTargetWithinToleranceInFewProbes) {
  Loop loop;
  loop.state = target_state({0.003, 0.01, 0.03, 0.1, 0.3});
  loop.rule.noise = 0.03;
  const auto outcomes = loop.run_to_end();
  ASSERT_EQ(outcomes.size(), 5u);
  int probes = 0;
  for (const auto& outcome : outcomes) {
    ASSERT_EQ(outcome.status, PlacementStatus::reached) << outcome.target << ": " << outcome.reason;
    ASSERT_TRUE(outcome.I && outcome.I_err && outcome.mu_ext);
    // The realizations' mean stays near the target (the probe alone decided).
    EXPECT_LE(std::abs(*outcome.I - outcome.target), 0.2 * outcome.target);
    EXPECT_LE(outcome.probes, 5) << "target " << outcome.target;
    probes += outcome.probes;
    // The other realizations run at the mu_ext found.
    int at_found = 0;
    for (const auto& run : loop.runs) at_found += run.mu_ext == *outcome.mu_ext;
    EXPECT_EQ(at_found, 3) << outcome.target;
  }
  EXPECT_LE(probes, 15);
  // Probes of one target that landed on another count once; each target adds 2 realizations.
  EXPECT_LE(loop.jobs(), probes + 5 * 2);
  if (loop.jobs() > probes + 10) {
    for (const auto& r : loop.runs) {
      std::printf("%s %s %g %g\n", r.job_id.c_str(), to_string(r.role).c_str(), r.target,
                  r.I.value_or(-1));
    }
  }
}

TEST(Placement, UsesEveryFinishedRunOfTheState) {
  Loop loop;
  loop.state = target_state({0.05});
  // Grid runs that bracket the target tightly: the first probe is already close.
  for (double mu : {0.2, 0.3}) {
    PlacementRun run;
    run.job_id = "grid" + std::to_string(mu);
    run.mu_ext = mu;
    run.status = JobStatus::done;
    run.I = loop.rule.I_of(mu);
    run.I_err = 0.02 * *run.I;
    loop.runs.push_back(run);
  }
  const auto outcomes = loop.run_to_end();
  ASSERT_EQ(outcomes[0].status, PlacementStatus::reached) << outcomes[0].reason;
  EXPECT_LE(outcomes[0].probes, 2);
}

TEST(Placement, ArrestedProbesBoundTheBracketFromBelow) {
  Loop loop;
  // Arrest far above mu_c: the initial guess for small I arrests, the search climbs out.
  loop.rule.mu_arrest = 0.35;
  const double target = loop.rule.I_of(0.37);
  loop.state = target_state({target});
  const auto outcomes = loop.run_to_end();
  ASSERT_EQ(outcomes[0].status, PlacementStatus::reached) << outcomes[0].reason;
  const bool some_arrested = std::any_of(loop.runs.begin(), loop.runs.end(), [](const auto& r) {
    return r.status == JobStatus::arrested;
  });
  EXPECT_TRUE(some_arrested);
  EXPECT_LE(outcomes[0].probes, 8);
}

TEST(Placement, TargetBelowTheArrestEndsUnreachableWithAReason) {
  Loop loop;
  loop.rule.mu_arrest = 0.25;  // no flow with I below I(0.25) ~ 0.12
  loop.state = target_state({0.01});
  loop.state.max_probes = 12;
  const auto outcomes = loop.run_to_end();
  ASSERT_EQ(outcomes[0].status, PlacementStatus::unreachable);
  EXPECT_FALSE(outcomes[0].reason.empty());
  EXPECT_LE(outcomes[0].probes, 12);
  ASSERT_TRUE(outcomes[0].lo && outcomes[0].hi);
  EXPECT_LE(*outcomes[0].lo, 0.25);
  EXPECT_GE(*outcomes[0].hi, 0.25);
}

TEST(Placement, AProbeThatFailsEndsItsTargetWithTheReason) {
  Loop loop;
  loop.state = target_state({0.02});
  const auto outcomes = loop.run_to_end([](PlacementRun& run) {
    run.status = JobStatus::failed;
    run.I.reset();
    run.reason = "Lost atoms";
  });
  ASSERT_EQ(outcomes[0].status, PlacementStatus::unreachable);
  EXPECT_NE(outcomes[0].reason.find("Lost atoms"), std::string::npos) << outcomes[0].reason;
  EXPECT_EQ(outcomes[0].probes, 1);
}

TEST(Placement, AProbeThatIsNotSteadyPlacesTheBracketButReachesNothing) {
  Loop loop;
  loop.state = target_state({0.02});
  bool first = true;
  const auto outcomes = loop.run_to_end([&first](PlacementRun& run) {
    if (!first) return;
    first = false;
    run.status = JobStatus::not_steady;  // keeps its I
  });
  ASSERT_EQ(outcomes[0].status, PlacementStatus::reached) << outcomes[0].reason;
  EXPECT_GE(outcomes[0].probes, 2);
  EXPECT_NE(*outcomes[0].mu_ext, loop.runs[0].mu_ext);
}

TEST(Placement, WaitsForARunningProbeInsteadOfStartingAnother) {
  CampaignState state = target_state({0.02});
  StatePlacement first = place_state(state, 3, {});
  ASSERT_EQ(first.requests.size(), 1u);
  PlacementRun pending;
  pending.job_id = "p";
  pending.mu_ext = first.requests[0].mu_ext;
  pending.role = PlacementRole::probe;
  pending.target = 0.02;
  pending.status = JobStatus::running;
  const StatePlacement second = place_state(state, 3, {pending});
  EXPECT_TRUE(second.requests.empty());
  EXPECT_EQ(second.outcomes[0].status, PlacementStatus::searching);
}

TEST(Placement, GivesUpAfterMaxProbes) {
  Loop loop;
  loop.state = target_state({0.02});
  loop.state.max_probes = 2;
  loop.state.I_tolerance = 0.001;  // tighter than the 2% error of every probe
  const auto outcomes = loop.run_to_end();
  ASSERT_EQ(outcomes[0].status, PlacementStatus::unreachable);
  EXPECT_EQ(outcomes[0].probes, 2);
  EXPECT_NE(outcomes[0].reason.find("max_probes"), std::string::npos) << outcomes[0].reason;
}

TEST(Placement, BisectionFindsAKnownArrestThreshold) {
  for (double threshold : {0.1234, 0.187, 0.31}) {
    Loop loop;
    loop.rule.mu_arrest = threshold;
    loop.state.P = 1e-3;
    loop.state.N = 300;
    loop.state.arrest_boundary = ArrestBoundarySearch{0.005, 3, 20};
    const auto outcomes = loop.run_to_end();
    ASSERT_EQ(outcomes.size(), 1u);
    const auto& boundary = outcomes[0];
    ASSERT_EQ(boundary.status, PlacementStatus::reached) << threshold << ": " << boundary.reason;
    ASSERT_TRUE(boundary.lo && boundary.hi && boundary.mu_ext);
    EXPECT_LE(*boundary.lo, threshold);
    EXPECT_GE(*boundary.hi, threshold);
    EXPECT_LE(*boundary.hi - *boundary.lo, 0.005 + 1e-12);
    EXPECT_LE(boundary.probes, 12);
    // Every probe ran all three realizations.
    std::map<double, int> per_mu;
    for (const auto& run : loop.runs) ++per_mu[run.mu_ext];
    for (const auto& [mu, n] : per_mu) EXPECT_EQ(n, 3) << mu;
  }
}

TEST(Placement, InitialGuessesAreTheDocumentedFormulas) {
  EXPECT_NEAR(initial_mu_ext_guess(0.01), 0.1 + 0.4 * std::pow(0.01, 0.45), 1e-15);
  EXPECT_NEAR(peyneau_roux_mu_c(1000), 0.091 + 2.87 / std::sqrt(1000.0), 1e-15);
}

TEST(Placement, StaysWithinItsProbeBudgetUnderNoise) {
  int worst = 0, total = 0, trials = 0;
  for (unsigned seed = 1; seed <= 30; ++seed) {
    Loop loop;
    loop.rng.seed(seed);
    loop.rule.noise = 0.05;
    loop.state = target_state({0.003, 0.01, 0.03, 0.1});
    for (const auto& outcome : loop.run_to_end()) {
      ASSERT_EQ(outcome.status, PlacementStatus::reached)
          << "seed " << seed << " target " << outcome.target << ": " << outcome.reason;
      worst = std::max(worst, outcome.probes);
      total += outcome.probes;
      ++trials;
    }
  }
  EXPECT_LE(worst, 6);
  EXPECT_LE(double(total) / trials, 3.0);
}

namespace {

Campaign campaign_of(const nlohmann::json& state) {
  return campaign_from_json({{"name", "t"}, {"seed", 3}, {"realizations", 3}, {"states", {state}}},
                            "t.json");
}

}  // namespace

TEST(PlacementCampaign, ReadsTargetsToleranceAndBoundary) {
  const Campaign c = campaign_of({{"P", 1e-3},
                                  {"N", 300},
                                  {"I_target", {0.03, 0.003}},
                                  {"I_tolerance", 0.1},
                                  {"I_convention", "standard"},
                                  {"arrest_boundary", {{"tolerance", 0.01}}}});
  ASSERT_EQ(c.states.size(), 1u);
  EXPECT_TRUE(c.jobs.empty());
  EXPECT_TRUE(has_placement(c));
  const CampaignState& s = c.states[0];
  EXPECT_EQ(s.I_target, (std::vector<double>{0.003, 0.03}));
  EXPECT_DOUBLE_EQ(s.I_tolerance, 0.1);
  EXPECT_FALSE(s.I_target_paper);
  ASSERT_TRUE(s.arrest_boundary);
  EXPECT_DOUBLE_EQ(s.arrest_boundary->tolerance, 0.01);
  EXPECT_EQ(s.arrest_boundary->realizations, 3);
  EXPECT_EQ(s.max_probes, kDefaultMaxProbes);
}

TEST(PlacementCampaign, PlacedJobsAreTheJobsAMuExtListWouldMake) {
  const Campaign listed = campaign_of({{"P", 1e-3}, {"N", 300}, {"mu_ext", {0.1234, 0.2}}});
  const Campaign placed = campaign_of({{"P", 1e-3}, {"N", 300}, {"I_target", {0.01}}});
  for (const PlannedJob& job : listed.jobs) {
    const PlannedJob same = planned_job(placed, 0, job.spec.mu_ext, job.realization);
    EXPECT_EQ(same.job_id, job.job_id);
    EXPECT_EQ(same.spec.seed, job.spec.seed);
    EXPECT_EQ(same.cost, job.cost);
  }
}

TEST(PlacementCampaign, RefusesAStateWithNothingToRunAndStrayOptions) {
  try {
    campaign_of({{"P", 1e-3}, {"N", 300}, {"I_tolerance", 0.1}});
    FAIL() << "accepted";
  } catch (const CampaignError& e) {
    const std::string text = e.what();
    EXPECT_NE(text.find("t.json: /states/0: missing: a state needs \"mu_ext\", \"I_target\", "
                        "\"arrest_boundary\" or \"isotropic\""),
              std::string::npos)
        << text;
    EXPECT_NE(text.find("/states/0/I_tolerance: applies only with \"I_target\""), std::string::npos)
        << text;
  }
  try {
    campaign_of({{"P", 1e-3}, {"N", 300}, {"I_target", {-0.1}}});
    FAIL() << "accepted";
  } catch (const CampaignError& e) {
    EXPECT_NE(std::string(e.what()).find("/states/0/I_target/0"), std::string::npos) << e.what();
  }
}
