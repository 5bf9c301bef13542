// The cost model (rheo/cost_model.hpp): speed and steps calibrated from finished runs, and the
// remaining cost of what is left. No processes, no database.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "rheo/cost_model.hpp"

using namespace rheo;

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
