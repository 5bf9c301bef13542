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

// --- the cost model -------------------------------------------------------------------------

#include "rheo/cost_model.hpp"

TEST(CostModel, CalibratesSpeedAndStepsFromFinishedRuns) {
  // steps = 2000 I^-0.5 at P = 1e-3; 1e6 particle-steps per core-second; one arrest at 0.12.
  std::vector<CostSample> runs;
  for (double mu : {0.15, 0.2, 0.3, 0.4}) {
    CostSample run;
    run.P = 1e-3;
    run.N = 1000;
    run.mu_ext = mu;
    run.I = std::pow((mu - 0.1) / 0.5, 2.0);
    run.steps = static_cast<std::int64_t>(2000 * std::pow(*run.I, -0.5));
    run.wall_s = double(run.N) * double(run.steps) / 1e6;
    runs.push_back(run);
  }
  CostSample arrested;
  arrested.P = 1e-3;
  arrested.N = 1000;
  arrested.mu_ext = 0.12;
  arrested.status = JobStatus::arrested;
  arrested.steps = 5000;
  arrested.wall_s = 5.0;
  runs.push_back(arrested);
  const CostModel model(runs);
  EXPECT_NEAR(model.particle_steps_per_core_second(), 1e6, 1e3);
  EXPECT_EQ(model.calibration_runs(), 5u);
  EXPECT_NEAR(model.expected_steps_at_I(1e-3, 0.01, 100, 10000000), 2000 / 0.1, 40);
  // Between two finished runs, I is interpolated; at or below an arrest, the arrest's steps.
  const auto I = model.expected_I(1e-3, 1000, 0.25);
  ASSERT_TRUE(I);
  EXPECT_GT(*I, *runs[1].I);
  EXPECT_LT(*I, *runs[2].I);
  EXPECT_FALSE(model.expected_I(1e-3, 1000, 0.11));
  EXPECT_DOUBLE_EQ(model.expected_steps(1e-3, 1000, 0.11, 100, 1000000), 5000);
  // Bounded by the run's limits; max_steps without any finished run.
  EXPECT_DOUBLE_EQ(model.expected_steps_at_I(1e-3, 1e-8, 100, 50000), 50000);
  const CostModel empty({});
  EXPECT_DOUBLE_EQ(empty.expected_steps(1e-3, 1000, 0.3, 100, 77777), 77777);
  EXPECT_DOUBLE_EQ(empty.particle_steps_per_core_second(), kParticleStepsPerCoreSecond);
}

TEST(CostModel, RunsAtTwoPressuresMeasureHowStepsGrowAsPFalls) {
  // steps = 100 I^-0.5 P^-0.9 at P = 1e-3 and 1e-4: a run at 1e-6 is extrapolated along both.
  std::vector<CostSample> runs;
  for (double P : {1e-3, 1e-4}) {
    for (double I : {0.01, 0.05}) {
      CostSample run;
      run.P = P;
      run.N = 1000;
      run.I = I;
      run.strain = 1.0;
      run.steps = static_cast<std::int64_t>(100 * std::pow(I, -0.5) * std::pow(P, -0.9));
      run.wall_s = 1;
      runs.push_back(run);
    }
  }
  const CostModel model(runs);
  EXPECT_NEAR(model.expected_steps_at_I(1e-6, 0.02, 1, 2000000000),
              100 * std::pow(0.02, -0.5) * std::pow(1e-6, -0.9), 1e-3 * 2.7e7);
}

TEST(CostModel, StrainNotStepsCarriesOverToAnotherPressure) {
  // Runs at P = 1e-3 that needed a strain of 2 I^-0.2 with the protocol's steps per unit of
  // strain (dt 0.02, rho_p 1.91, dbar 1): a run at P = 1e-5 needs the same strain at the same I,
  // and 10x the steps (time scales grow as P^-1/2), not the steps of the 1e-3 runs.
  const double per_strain = std::sqrt(1.91) / 0.02;  // steps I sqrt(P) per unit of strain
  std::vector<CostSample> runs;
  for (double I : {0.01, 0.03, 0.1}) {
    CostSample run;
    run.P = 1e-3;
    run.N = 1000;
    run.mu_ext = 0.2;
    run.I = I;
    run.strain = 2 * std::pow(I, -0.2);
    run.steps = static_cast<std::int64_t>(*run.strain * per_strain / (I * std::sqrt(run.P)));
    run.wall_s = 1;
    runs.push_back(run);
  }
  const CostModel model(runs);
  const double at_1e3 = model.expected_steps_at_I(1e-3, 0.02, 1, 2000000000);
  const double at_1e5 = model.expected_steps_at_I(1e-5, 0.02, 1, 2000000000);
  EXPECT_NEAR(at_1e5 / at_1e3, 10.0, 0.05);
  EXPECT_NEAR(at_1e5, 2 * std::pow(0.02, -0.2) * per_strain / (0.02 * std::sqrt(1e-5)),
              0.01 * at_1e5);
}

TEST(CostModel, APointOfAlikeJobsCostsItsJobsTimesOne) {
  Campaign campaign;  // no placement: only the runnable jobs count
  const CostModel model({});
  const RemainingJob one{1e-4, 1000, 0.3, 1000, 50000, 1};
  RemainingJob seven = one;
  seven.jobs = 7;
  const CostEstimate single = estimate_remaining(campaign, model, {one}, {});
  const CostEstimate grouped = estimate_remaining(campaign, model, {seven}, {});
  const CostEstimate listed = estimate_remaining(campaign, model, std::vector(7, one), {});
  EXPECT_EQ(grouped.jobs, 7u);
  EXPECT_GT(single.core_seconds, 0);
  EXPECT_DOUBLE_EQ(grouped.core_seconds, listed.core_seconds);
  EXPECT_DOUBLE_EQ(grouped.particle_steps, 7 * single.particle_steps);
  EXPECT_DOUBLE_EQ(grouped.upper_bound_core_seconds, listed.upper_bound_core_seconds);
  const RunnablePoint point{1e-4, 1000, 0.3, 0, 0, 4};  // no step range in the spec
  const RemainingJob from_point = remaining_job(point);
  EXPECT_EQ(from_point.jobs, 4);
  EXPECT_EQ(from_point.max_steps, RunParams{}.max_steps);
}
