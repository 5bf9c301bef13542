// The campaigns shipped in campaigns/: the paper's full grid and the quickstart.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>

#include "rheo/campaign.hpp"

namespace {

const std::filesystem::path kCampaigns = std::filesystem::path(RHEO_SOURCE_DIR) / "campaigns";

TEST(PaperCampaign, Has27StatesAnd1728Simulations) {
  const auto c = rheo::load_campaign(kCampaigns / "paper.json");
  EXPECT_EQ(c.name, "paper");
  EXPECT_EQ(c.realizations, 3);
  EXPECT_EQ(c.states.size(), 27U);
  EXPECT_EQ(c.jobs.size(), 1728U);
  std::set<std::string> ids;
  for (const auto& job : c.jobs) ids.insert(job.job_id);
  EXPECT_EQ(ids.size(), 1728U);
  const auto plan = rheo::plan_summary(c);
  EXPECT_EQ(plan.at("total_jobs"), 1728);
  EXPECT_EQ(plan.at("total_states"), 27);
}

TEST(PaperCampaign, CoversThePapersPressuresAndSizes) {
  const auto c = rheo::load_campaign(kCampaigns / "paper.json");
  std::set<double> pressures;
  std::set<std::int64_t> sizes;
  for (const auto& s : c.states) {
    pressures.insert(s.P);
    sizes.insert(s.N);
    EXPECT_GE(s.mu_ext.size(), 10U) << s.where;
    EXPECT_EQ(s.run.min_steps, 1000000) << s.where;
    EXPECT_LE(s.run.max_steps, 800000000) << s.where;
    // Lower pressure: slower dynamics, longer runs.
    for (const auto& other : c.states) {
      if (other.P < s.P) {
        EXPECT_GT(other.run.max_steps, s.run.max_steps);
      }
    }
  }
  EXPECT_EQ(pressures, (std::set<double>{1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2}));
  EXPECT_EQ(sizes, (std::set<std::int64_t>{300, 1000, 3000, 10000, 30000, 100000}));
  // The longest runs are the paper's 8e8 steps at the lowest pressure.
  for (const auto& s : c.states) {
    if (s.P == 1e-7) {
      EXPECT_EQ(s.run.max_steps, 800000000);
    }
  }
}

TEST(PaperCampaign, IncludesFigureOnesStressRatios) {
  // Fig. 1 of the paper: I ~ 5e-3 at these (P, N, mu_ext).
  const auto c = rheo::load_campaign(kCampaigns / "paper.json");
  const std::map<std::pair<double, std::int64_t>, double> figure = {
      {{1e-4, 1000}, 0.2}, {{1e-4, 10000}, 0.193}, {{1e-4, 100000}, 0.18},
      {{1e-6, 1000}, 0.4}, {{1e-6, 10000}, 0.445}, {{1e-6, 100000}, 0.4}};
  for (const auto& [key, mu] : figure) {
    bool found = false;
    for (const auto& s : c.states) {
      if (s.P == key.first && s.N == key.second) {
        found = std::find(s.mu_ext.begin(), s.mu_ext.end(), mu) != s.mu_ext.end();
      }
    }
    EXPECT_TRUE(found) << "P=" << key.first << " N=" << key.second << " mu_ext=" << mu;
  }
}

TEST(PaperCampaign, LargeSystemsUseSeveralRanks) {
  const auto c = rheo::load_campaign(kCampaigns / "paper.json");
  for (const auto& s : c.states) {
    if (s.N <= 3000) {
      EXPECT_EQ(s.mpi_ranks, 1) << s.where;
    }
    if (s.N == 100000) {
      EXPECT_EQ(s.mpi_ranks, 8) << s.where;
    }
  }
}

TEST(QuickstartCampaign, IsSmallAndShowsFlowAndArrest) {
  const auto c = rheo::load_campaign(kCampaigns / "quickstart.json");
  std::set<double> pressures;
  std::set<std::int64_t> sizes;
  bool arrest_candidate = false;
  for (const auto& s : c.states) {
    pressures.insert(s.P);
    sizes.insert(s.N);
    EXPECT_GE(s.mu_ext.size(), 4U);
    // N = 300 below the critical stress ratio (~0.1) arrests quickly.
    if (s.N == 300 && s.mu_ext.front() <= 0.08) arrest_candidate = true;
  }
  EXPECT_GE(pressures.size() + sizes.size(), 3U);
  EXPECT_TRUE(arrest_candidate);
  const auto plan = rheo::plan_summary(c);
  // Upper bound of the work: ~2e9 particle-steps is ~2 minutes on 2 cores.
  EXPECT_LE(plan.at("total_cost").get<double>(), 2e9);
  EXPECT_GE(plan.at("total_jobs").get<int>(), 8);
}

}  // namespace

namespace {

TEST(PaperAdaptiveCampaign, HasThePapersStatesWithTargetsInsteadOfGrids) {
  const auto paper = rheo::load_campaign(kCampaigns / "paper.json");
  const auto adaptive = rheo::load_campaign(kCampaigns / "paper-adaptive.json");
  ASSERT_EQ(adaptive.states.size(), paper.states.size());
  EXPECT_TRUE(adaptive.jobs.empty());
  EXPECT_TRUE(rheo::has_placement(adaptive));
  for (std::size_t i = 0; i < paper.states.size(); ++i) {
    const auto& a = adaptive.states[i];
    const auto& p = paper.states[i];
    EXPECT_EQ(a.P, p.P);
    EXPECT_EQ(a.N, p.N);
    EXPECT_EQ(a.mpi_ranks, p.mpi_ranks) << a.where;
    EXPECT_EQ(a.I_target.size(), 6U) << a.where;
    EXPECT_TRUE(a.I_target_paper);
    if (a.P >= 1e-4 || a.P < 1e-6) {
      // Same protocol and run settings, so a placed job at a grid mu_ext is the grid's job.
      EXPECT_EQ(a.run.max_steps, p.run.max_steps) << a.where;
      EXPECT_EQ(rheo::job_identity(rheo::planned_job(adaptive, i, 0.2, 0).spec).dump(),
                rheo::job_identity(rheo::planned_job(paper, i, 0.2, 0).spec).dump());
    } else {
      // P = 1e-5 and 1e-6: run lengths and sample intervals from the measured low-pressure
      // costs (docs/benchmarks.md, "What low pressure costs"), shorter than the paper's.
      EXPECT_LT(a.run.max_steps, p.run.max_steps) << a.where;
      EXPECT_GT(a.run.sample_interval, p.run.sample_interval) << a.where;
    }
  }
  const auto plan = rheo::plan_summary(adaptive);
  EXPECT_LT(plan.at("expected_placement_runs").get<int>(), 1728 / 1.5);
}

}  // namespace
