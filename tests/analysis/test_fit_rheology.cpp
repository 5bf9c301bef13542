#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "rheo/analysis.hpp"
#include "synthetic.hpp"

namespace rheo {
namespace {

struct StateTruth {
  double P;
  long long N;
  double mu_c, A_mu, alpha_mu, phi_c, A_phi, alpha_phi;
};

// Noiseless points of one state at the given inertial numbers, with small error bars.
std::vector<RheologyPoint> state_points(const StateTruth& t, const std::vector<double>& I) {
  std::vector<RheologyPoint> out;
  for (double i : I) {
    RheologyPoint p;
    p.P = t.P;
    p.N = t.N;
    p.mu_ext = t.mu_c + t.A_mu * std::pow(i, t.alpha_mu);
    p.I = i;
    p.I_err = 0.01 * i;
    p.mu = p.mu_ext;
    p.mu_err = 1e-3;
    p.phi = t.phi_c - t.A_phi * std::pow(i, t.alpha_phi);
    p.phi_err = 5e-4;
    p.usable = true;
    out.push_back(p);
  }
  return out;
}

const StateTruth kLowA{1e-4, 1000, 0.10, 0.6, 0.40, 0.639, 0.30, 0.50};
const StateTruth kLowB{1e-4, 3000, 0.11, 0.5, 0.38, 0.641, 0.28, 0.45};
const StateTruth kHigh{1e-2, 1000, 0.09, 0.7, 0.45, 0.620, 0.35, 0.55};

void expect_truth(const StateFit& row, const StateTruth& t) {
  ASSERT_TRUE(row.mu.ok) << row.mu.message;
  ASSERT_TRUE(row.phi.ok) << row.phi.message;
  EXPECT_NEAR(row.mu.c, t.mu_c, 1e-6);
  EXPECT_NEAR(row.mu.A, t.A_mu, 1e-5);
  EXPECT_NEAR(row.mu.alpha, t.alpha_mu, 1e-6);
  EXPECT_NEAR(row.phi.c, t.phi_c, 1e-6);
  EXPECT_NEAR(row.phi.A, t.A_phi, 1e-5);
  EXPECT_NEAR(row.phi.alpha, t.alpha_phi, 1e-6);
}

std::vector<RheologyPoint> three_states() {
  const auto I = test::log_spaced(7e-3, 5e-2, 8);
  std::vector<RheologyPoint> points;
  for (const StateTruth& t : {kHigh, kLowB, kLowA}) {
    const auto s = state_points(t, I);
    points.insert(points.end(), s.begin(), s.end());
  }
  std::mt19937 rng(5);
  std::shuffle(points.begin(), points.end(), rng);
  return points;
}

TEST(FitRheology, GroupsByStateSortedByPThenN) {
  const auto rows = fit_rheology(three_states());
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0].P, 1e-4);
  EXPECT_EQ(rows[0].N, 1000);
  EXPECT_EQ(rows[1].N, 3000);
  EXPECT_EQ(rows[2].P, 1e-2);
  for (int k = 0; k < 3; ++k) {
    EXPECT_FALSE(rows[static_cast<std::size_t>(k)].pooled);
    EXPECT_EQ(rows[static_cast<std::size_t>(k)].n_points, 8);
    EXPECT_EQ(rows[static_cast<std::size_t>(k)].n_excluded, 0);
  }
  expect_truth(rows[0], kLowA);
  expect_truth(rows[1], kLowB);
  expect_truth(rows[2], kHigh);
}

TEST(FitRheology, PoolsTheLowPressureStates) {
  const auto rows = fit_rheology(three_states());
  ASSERT_EQ(rows.size(), 4u);
  const StateFit& pooled = rows.back();
  EXPECT_TRUE(pooled.pooled);
  EXPECT_EQ(pooled.P, 1e-4);
  EXPECT_EQ(pooled.n_points, 16);
  ASSERT_EQ(pooled.members.size(), 2u);
  EXPECT_EQ(pooled.members[0], std::make_pair(1e-4, 1000LL));
  EXPECT_EQ(pooled.members[1], std::make_pair(1e-4, 3000LL));
  ASSERT_TRUE(pooled.mu.ok);
  // Two different curves pooled: mu_c lies between theirs and the fit is imperfect.
  EXPECT_GT(pooled.mu.c, 0.095);
  EXPECT_LT(pooled.mu.c, 0.115);
  EXPECT_LT(pooled.mu.r2, 1 - 1e-6);
}

TEST(FitRheology, PooledRowNeedsTwoStatesAndCanBeDisabled) {
  const auto I = test::log_spaced(7e-3, 5e-2, 8);
  auto points = state_points(kLowA, I);
  const auto high = state_points(kHigh, I);
  points.insert(points.end(), high.begin(), high.end());
  const auto rows = fit_rheology(points);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_FALSE(rows.back().pooled);

  FitOptions no_pool;
  no_pool.pooled_P_max = std::nullopt;
  EXPECT_EQ(fit_rheology(three_states(), no_pool).size(), 3u);
}

TEST(FitRheology, PressuresEqualToRoundingAreOneState) {
  const auto I = test::log_spaced(7e-3, 5e-2, 8);
  auto points = state_points(kLowA, I);
  for (std::size_t k = 0; k < points.size(); k += 2) points[k].P *= 1 + 1e-13;
  const auto rows = fit_rheology(points);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].n_points, 8);
}

TEST(FitRheology, OnlyPointsStrictlyInsideTheIRangeAreFitted) {
  auto points = state_points(kLowA, test::log_spaced(7e-3, 5e-2, 8));
  // Far off the curve: any of them inside the fit would spoil the exact recovery.
  for (double I : {1e-4, 1e-3, 6e-3, 6e-2, 0.2}) {
    RheologyPoint p = points[0];
    p.I = I;
    p.mu = 5.0;
    p.phi = 0.1;
    points.push_back(p);
  }
  const auto rows = fit_rheology(points);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].n_points, 8);
  EXPECT_EQ(rows[0].n_excluded, 5);
  EXPECT_EQ(rows[0].I_min, 6e-3);
  EXPECT_EQ(rows[0].I_max, 6e-2);
  expect_truth(rows[0], kLowA);

  FitOptions wide;
  wide.I_min = 1e-5;
  wide.I_max = 1.0;
  const auto wide_rows = fit_rheology(points, wide);
  EXPECT_EQ(wide_rows[0].n_points, 13);
  EXPECT_LT(wide_rows[0].mu.r2, 0.9);
}

TEST(FitRheology, UnusablePointsAreExcludedUnlessAsked) {
  auto points = state_points(kLowA, test::log_spaced(7e-3, 5e-2, 8));
  auto bad = state_points(kLowA, test::log_spaced(8e-3, 4e-2, 3));
  for (auto& p : bad) {
    p.mu += 0.2;
    p.usable = false;
  }
  points.insert(points.end(), bad.begin(), bad.end());
  const auto rows = fit_rheology(points);
  EXPECT_EQ(rows[0].n_points, 8);
  EXPECT_EQ(rows[0].n_excluded, 3);
  expect_truth(rows[0], kLowA);

  FitOptions include;
  include.include_unusable = true;
  const auto all = fit_rheology(points, include);
  EXPECT_EQ(all[0].n_points, 11);
  EXPECT_GT(std::abs(all[0].mu.c - kLowA.mu_c), 1e-3);
}

TEST(FitRheology, NonFiniteObservablesAreExcluded) {
  auto points = state_points(kLowA, test::log_spaced(7e-3, 5e-2, 8));
  points[3].phi = std::nan("");
  const auto rows = fit_rheology(points);
  EXPECT_EQ(rows[0].n_points, 7);
  EXPECT_EQ(rows[0].n_excluded, 1);
  EXPECT_TRUE(rows[0].mu.ok && rows[0].phi.ok);
}

TEST(FitRheology, StateWithTooFewPointsIsReportedNotOk) {
  auto points = state_points(kLowA, test::log_spaced(7e-3, 5e-2, 8));
  const auto sparse = state_points(kHigh, test::log_spaced(7e-3, 5e-2, 3));
  points.insert(points.end(), sparse.begin(), sparse.end());
  const auto rows = fit_rheology(points);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_TRUE(rows[0].mu.ok);
  EXPECT_EQ(rows[1].n_points, 3);
  EXPECT_FALSE(rows[1].mu.ok);
  EXPECT_FALSE(rows[1].phi.ok);
  EXPECT_NE(rows[1].mu.message.find("too few points"), std::string::npos);

  FitOptions fixed;
  fixed.fixed_alpha_mu = 0.45;
  const auto fixed_rows = fit_rheology(points, fixed);
  EXPECT_TRUE(fixed_rows[1].mu.ok) << fixed_rows[1].mu.message;
  EXPECT_NEAR(fixed_rows[1].mu.c, kHigh.mu_c, 1e-9);
  EXPECT_FALSE(fixed_rows[1].phi.ok);
}

TEST(FitRheology, FixedAlphaMuLeavesPhiFree) {
  FitOptions options;
  options.fixed_alpha_mu = 0.35;
  const auto rows = fit_rheology(three_states(), options);
  for (const StateFit& row : rows) {
    ASSERT_TRUE(row.mu.ok) << row.mu.message;
    EXPECT_TRUE(row.mu.alpha_fixed);
    EXPECT_EQ(row.mu.alpha, 0.35);
    EXPECT_FALSE(row.phi.alpha_fixed);
  }
  EXPECT_NEAR(rows[0].phi.c, kLowA.phi_c, 1e-6);
  EXPECT_NEAR(rows[0].phi.alpha, kLowA.alpha_phi, 1e-6);
  EXPECT_LT(rows[0].mu.r2, 1 - 1e-8);
}

TEST(FitRheology, MissingErrorsFallBackToUnweighted) {
  auto points = state_points(kLowA, test::log_spaced(7e-3, 5e-2, 8));
  points[2].mu_err = 0;
  const auto rows = fit_rheology(points);
  ASSERT_TRUE(rows[0].mu.ok);
  EXPECT_NE(rows[0].mu.message.find("unweighted: some mu_err"), std::string::npos);
  EXPECT_TRUE(rows[0].phi.message.empty()) << rows[0].phi.message;
  expect_truth(rows[0], kLowA);
}

TEST(FitRheology, WeightsChangeTheFit) {
  std::mt19937_64 rng(11);
  auto points = state_points(kLowA, test::log_spaced(7e-3, 5e-2, 10));
  std::normal_distribution<double> gauss(0, 1);
  for (std::size_t k = 0; k < points.size(); ++k) {
    points[k].mu_err = k < 5 ? 1e-4 : 1e-2;
    points[k].mu += points[k].mu_err * gauss(rng);
  }
  FitOptions unweighted;
  unweighted.weighted = false;
  const auto w = fit_rheology(points);
  const auto u = fit_rheology(points, unweighted);
  ASSERT_TRUE(w[0].mu.ok && u[0].mu.ok);
  EXPECT_NE(w[0].mu.c, u[0].mu.c);
  EXPECT_TRUE(u[0].mu.message.empty());
}

TEST(FitRheology, InvalidOptionsThrow) {
  FitOptions reversed;
  reversed.I_min = 0.1;
  reversed.I_max = 0.01;
  EXPECT_THROW(fit_rheology({}, reversed), std::invalid_argument);
  FitOptions bad_pool;
  bad_pool.pooled_P_max = -1;
  EXPECT_THROW(fit_rheology({}, bad_pool), std::invalid_argument);
  EXPECT_TRUE(fit_rheology({}).empty());
}

}  // namespace
}  // namespace rheo
