#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rheo/analysis.hpp"
#include "synthetic.hpp"

namespace rheo {
namespace {

using test::add_noise;
using test::log_spaced;
using test::power_law;

TEST(PowerLawFit, RecoversNoiselessPlusParametersExactly) {
  const auto x = log_spaced(1e-3, 1e-1, 20);
  const auto y = power_law(x, 0.1, 0.6, 0.4, Sign::plus);
  const PowerLawFit fit = fit_power_law(x, y, {}, Sign::plus, std::nullopt);
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_NEAR(fit.c, 0.1, 1e-6);
  EXPECT_NEAR(fit.A, 0.6, 1e-6);
  EXPECT_NEAR(fit.alpha, 0.4, 1e-6);
  EXPECT_GT(fit.r2, 1 - 1e-12);
  EXPECT_EQ(fit.n, 20);
  EXPECT_FALSE(fit.alpha_fixed);
  EXPECT_TRUE(fit.message.empty()) << fit.message;
}

TEST(PowerLawFit, RecoversNoiselessParametersWithWeights) {
  const auto x = log_spaced(1e-3, 1e-1, 15);
  const auto y = power_law(x, 0.1, 0.6, 0.4, Sign::plus);
  std::vector<double> err;
  for (std::size_t i = 0; i < x.size(); ++i) err.push_back(1e-3 * (1 + static_cast<double>(i)));
  const PowerLawFit fit = fit_power_law(x, y, err, Sign::plus, std::nullopt);
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_NEAR(fit.c, 0.1, 1e-6);
  EXPECT_NEAR(fit.A, 0.6, 1e-6);
  EXPECT_NEAR(fit.alpha, 0.4, 1e-6);
  EXPECT_LT(fit.chi2_per_dof, 1e-12);
}

TEST(PowerLawFit, RecoversNoiselessMinusParametersForPhi) {
  const auto x = log_spaced(1e-3, 1e-1, 20);
  const auto y = power_law(x, 0.639, 0.3, 0.5, Sign::minus);
  const PowerLawFit fit = fit_power_law(x, y, {}, Sign::minus, std::nullopt);
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_NEAR(fit.c, 0.639, 1e-6);
  EXPECT_NEAR(fit.A, 0.3, 1e-6);
  EXPECT_NEAR(fit.alpha, 0.5, 1e-6);
}

TEST(PowerLawFit, WrongSignGivesNegativeAmplitude) {
  const auto x = log_spaced(1e-3, 1e-1, 20);
  const auto y = power_law(x, 0.639, 0.3, 0.5, Sign::minus);
  const PowerLawFit fit = fit_power_law(x, y, {}, Sign::plus, std::nullopt);
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_NEAR(fit.A, -0.3, 1e-6);
  EXPECT_NEAR(fit.alpha, 0.5, 1e-6);
}

TEST(PowerLawFit, NoisyDataRecoveredWithinErrorBars) {
  std::mt19937_64 rng(20261213);
  const auto x = log_spaced(6e-3, 6e-2, 12);
  auto y = power_law(x, 0.1, 0.6, 0.4, Sign::plus);
  const double sigma = 2e-3;
  add_noise(y, sigma, rng);
  const std::vector<double> err(x.size(), sigma);
  const PowerLawFit fit = fit_power_law(x, y, err, Sign::plus, std::nullopt);
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_NEAR(fit.c, 0.1, 4 * fit.c_err);
  EXPECT_NEAR(fit.A, 0.6, 4 * fit.A_err);
  EXPECT_NEAR(fit.alpha, 0.4, 4 * fit.alpha_err);
  EXPECT_GT(fit.c_err, 0);
  EXPECT_LT(fit.c_err, 0.1);
  EXPECT_GT(fit.chi2_per_dof, 0.2);
  EXPECT_LT(fit.chi2_per_dof, 3.0);
  EXPECT_GT(fit.r2, 0.9);
}

// Z - Z_J = A (P^-1/2 I)^alpha: no constant term (the paper's Z-hat, its hard-sphere limit).
TEST(PowerLawFitNoConstant, RecoversThePapersHardSphereLimit) {
  const auto x = log_spaced(0.05, 20.0, 10);
  const auto y = power_law(x, 0.0, -2.592, 0.2861, Sign::plus);
  const PowerLawFit fit = fit_power_law_no_constant(x, y, {});
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_EQ(fit.c, 0.0);
  EXPECT_EQ(fit.c_err, 0.0);
  EXPECT_NEAR(fit.A, -2.592, 1e-9);
  EXPECT_NEAR(fit.alpha, 0.2861, 1e-9);
  EXPECT_NEAR(fit.r2, 1.0, 1e-12);
}

TEST(PowerLawFitNoConstant, NoisyDataWithinErrorsAndTooFewPointsRefused) {
  std::mt19937_64 rng(20261216);
  const auto x = log_spaced(0.02, 5.0, 14);
  auto y = power_law(x, 0.0, -1.5, 0.35, Sign::plus);
  const double sigma = 0.02;
  add_noise(y, sigma, rng);
  const PowerLawFit fit = fit_power_law_no_constant(x, y, std::vector<double>(x.size(), sigma));
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_NEAR(fit.A, -1.5, 4 * fit.A_err);
  EXPECT_NEAR(fit.alpha, 0.35, 4 * fit.alpha_err);
  EXPECT_GT(fit.A_err, 0);
  EXPECT_LT(fit.A_err, 0.1);
  EXPECT_GT(fit.chi2_per_dof, 0.2);
  EXPECT_LT(fit.chi2_per_dof, 3.0);
  // alpha fixed: only A, one parameter.
  const PowerLawFit fixed = fit_power_law_no_constant(x, y, {}, 0.35);
  ASSERT_TRUE(fixed.ok) << fixed.message;
  EXPECT_NEAR(fixed.A, -1.5, 0.05);
  EXPECT_EQ(fixed.alpha_err, 0.0);
  const PowerLawFit two = fit_power_law_no_constant({1.0, 2.0}, {-1.0, -1.2}, {});
  EXPECT_FALSE(two.ok);
  EXPECT_NE(two.message.find("too few points: 2, need at least 3"), std::string::npos)
      << two.message;
}

// Per state against its jamming reference; the Z_J error enters the parameter errors.
TEST(ZhatFit, StatesWithAndWithoutAJammingReference) {
  const double P = 1e-4, Z_J = 6.02, A = -2.0, alpha = 0.3;
  std::vector<ZhatPoint> points;
  for (double I : log_spaced(1e-4, 5e-2, 8))
    points.push_back({P, 1000, I, Z_J + A * std::pow(I / std::sqrt(P), alpha), 0.01, true});
  points.push_back({P, 1000, 2e-5, 0.0, 0.01, false});   // unusable: left out
  points.push_back({1e-3, 300, 1e-2, 6.0, 0.01, true});  // no reference
  const std::vector<JammingReference> refs{{P, 1000, 3, 3, 0, Z_J, 0.01, 0.64, 1e-3}};
  const auto fits = fit_zhat(points, refs);
  ASSERT_EQ(fits.size(), 2u);
  const ZhatFit& f = fits[0];
  ASSERT_TRUE(f.ok) << f.message;
  EXPECT_EQ(f.P, P);
  EXPECT_EQ(f.n_points, 8);
  EXPECT_NEAR(f.fit.A, A, 1e-7);
  EXPECT_NEAR(f.fit.alpha, alpha, 1e-7);
  EXPECT_GT(f.shift_A, 0);
  EXPECT_GE(f.fit.A_err, f.shift_A);
  EXPECT_NEAR(f.x_min, 1e-4 / std::sqrt(P), 1e-12);
  EXPECT_FALSE(fits[1].ok);
  EXPECT_NE(fits[1].message.find("no jamming reference"), std::string::npos);
}

struct Coverage {
  int c = 0, A = 0, alpha = 0, fits = 0;
};

Coverage coverage(bool weighted, Sign sign, double c, double A, double alpha, double sigma) {
  std::mt19937_64 rng(7);
  const auto x = log_spaced(1e-3, 1e-1, 20);
  const std::vector<double> err(x.size(), sigma);
  Coverage cov;
  for (int trial = 0; trial < 200; ++trial) {
    auto y = power_law(x, c, A, alpha, sign);
    add_noise(y, sigma, rng);
    const PowerLawFit fit =
        fit_power_law(x, y, weighted ? err : std::vector<double>{}, sign, std::nullopt);
    if (!fit.ok) continue;
    ++cov.fits;
    cov.c += std::abs(fit.c - c) <= fit.c_err;
    cov.A += std::abs(fit.A - A) <= fit.A_err;
    cov.alpha += std::abs(fit.alpha - alpha) <= fit.alpha_err;
  }
  return cov;
}

void expect_one_sigma_coverage(const Coverage& cov) {
  ASSERT_EQ(cov.fits, 200);
  for (int hits : {cov.c, cov.A, cov.alpha}) {
    const double fraction = hits / 200.0;
    EXPECT_GE(fraction, 0.55);
    EXPECT_LE(fraction, 0.80);
  }
}

TEST(PowerLawFit, WeightedErrorsHaveOneSigmaCoverage) {
  expect_one_sigma_coverage(coverage(true, Sign::plus, 0.1, 0.6, 0.4, 1e-3));
}

TEST(PowerLawFit, UnweightedScaledErrorsHaveOneSigmaCoverage) {
  expect_one_sigma_coverage(coverage(false, Sign::minus, 0.639, 0.3, 0.5, 5e-4));
}

TEST(PowerLawFit, UnweightedErrorsScaleWithTheScatter) {
  std::mt19937_64 rng(3);
  const auto x = log_spaced(1e-3, 1e-1, 20);
  auto small = power_law(x, 0.1, 0.6, 0.4, Sign::plus);
  auto large = small;
  std::vector<double> noise(x.size(), 0.0);
  add_noise(noise, 1e-5, rng);  // small: errors are linear in the scatter
  for (std::size_t i = 0; i < x.size(); ++i) {
    small[i] += noise[i];
    large[i] += 10 * noise[i];
  }
  const PowerLawFit a = fit_power_law(x, small, {}, Sign::plus, std::nullopt);
  const PowerLawFit b = fit_power_law(x, large, {}, Sign::plus, std::nullopt);
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_NEAR(b.c_err / a.c_err, 10, 0.5);
  EXPECT_NEAR(b.chi2_per_dof / a.chi2_per_dof, 100, 5);
}

TEST(PowerLawFit, FixedAlphaFitsOnlyCAndA) {
  const auto x = log_spaced(6e-3, 6e-2, 3);
  const auto y = power_law(x, 0.1, 0.6, 0.35, Sign::plus);
  const PowerLawFit fit = fit_power_law(x, y, {}, Sign::plus, 0.35);
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_TRUE(fit.alpha_fixed);
  EXPECT_EQ(fit.alpha, 0.35);
  EXPECT_EQ(fit.alpha_err, 0.0);
  EXPECT_NEAR(fit.c, 0.1, 1e-9);
  EXPECT_NEAR(fit.A, 0.6, 1e-9);
}

TEST(PowerLawFit, FixedAlphaDifferentFromTheDataFitsWorse) {
  const auto x = log_spaced(1e-3, 1e-1, 20);
  const auto y = power_law(x, 0.1, 0.6, 0.4, Sign::plus);
  const PowerLawFit fixed = fit_power_law(x, y, {}, Sign::plus, 0.35);
  ASSERT_TRUE(fixed.ok) << fixed.message;
  EXPECT_LT(fixed.r2, 1 - 1e-8);
  EXPECT_GT(fixed.r2, 0.99);
  EXPECT_GT(fixed.c_err, 0);
}

TEST(PowerLawFit, TooFewPointsIsNotOk) {
  const auto x3 = log_spaced(1e-3, 1e-1, 3);
  const auto y3 = power_law(x3, 0.1, 0.6, 0.4, Sign::plus);
  const PowerLawFit free3 = fit_power_law(x3, y3, {}, Sign::plus, std::nullopt);
  EXPECT_FALSE(free3.ok);
  EXPECT_NE(free3.message.find("too few points: 3, need at least 4"), std::string::npos)
      << free3.message;
  EXPECT_TRUE(std::isnan(free3.c));

  const std::vector<double> x2(x3.begin(), x3.begin() + 2), y2(y3.begin(), y3.begin() + 2);
  const PowerLawFit fixed2 = fit_power_law(x2, y2, {}, Sign::plus, 0.4);
  EXPECT_FALSE(fixed2.ok);
  EXPECT_NE(fixed2.message.find("need at least 3 with alpha fixed"), std::string::npos);

  const PowerLawFit none = fit_power_law({}, {}, {}, Sign::minus, std::nullopt);
  EXPECT_FALSE(none.ok);
  EXPECT_EQ(none.n, 0);

  const auto x4 = log_spaced(1e-3, 1e-1, 4);
  const PowerLawFit free4 =
      fit_power_law(x4, power_law(x4, 0.1, 0.6, 0.4, Sign::plus), {}, Sign::plus, std::nullopt);
  EXPECT_TRUE(free4.ok) << free4.message;
}

TEST(PowerLawFit, InvalidInputIsReportedNotThrown) {
  const auto x = log_spaced(1e-3, 1e-1, 6);
  const auto y = power_law(x, 0.1, 0.6, 0.4, Sign::plus);
  auto message = [](const PowerLawFit& f) {
    EXPECT_FALSE(f.ok);
    return f.message;
  };
  EXPECT_NE(message(fit_power_law(x, {1, 2}, {}, Sign::plus, std::nullopt)).find("y has 2"),
            std::string::npos);
  EXPECT_NE(message(fit_power_law(x, y, {1, 2}, Sign::plus, std::nullopt)).find("y_err has 2"),
            std::string::npos);
  auto bad_x = x;
  bad_x[2] = 0;
  EXPECT_NE(message(fit_power_law(bad_x, y, {}, Sign::plus, std::nullopt)).find("x[2] = 0"),
            std::string::npos);
  auto bad_y = y;
  bad_y[4] = std::nan("");
  EXPECT_NE(message(fit_power_law(x, bad_y, {}, Sign::plus, std::nullopt)).find("y[4]"),
            std::string::npos);
  std::vector<double> bad_err(x.size(), 1e-3);
  bad_err[1] = 0;
  EXPECT_NE(message(fit_power_law(x, y, bad_err, Sign::plus, std::nullopt)).find("y_err[1]"),
            std::string::npos);
  EXPECT_NE(message(fit_power_law(x, y, {}, Sign::plus, -1.0)).find("fixed alpha"),
            std::string::npos);
}

TEST(PowerLawFit, DegenerateDataIsNotOk) {
  const std::vector<double> same_x(6, 0.01), y{0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
  const PowerLawFit a = fit_power_law(same_x, y, {}, Sign::plus, std::nullopt);
  EXPECT_FALSE(a.ok);
  EXPECT_NE(a.message.find("distinct x"), std::string::npos) << a.message;

  const auto x = log_spaced(1e-3, 1e-1, 8);
  const std::vector<double> flat(x.size(), 0.3);
  const PowerLawFit b = fit_power_law(x, flat, {}, Sign::plus, std::nullopt);
  EXPECT_FALSE(b.ok);
  EXPECT_TRUE(std::isnan(b.alpha_err));
}

TEST(PowerLawFit, ExponentOnTheSearchBoundIsFlagged) {
  const auto x = log_spaced(1e-3, 1e-1, 20);
  const auto y = power_law(x, 0.1, 5.0, 2.5, Sign::plus);
  const PowerLawFit fit = fit_power_law(x, y, {}, Sign::plus, std::nullopt);
  ASSERT_TRUE(fit.ok) << fit.message;
  EXPECT_NEAR(fit.alpha, kAlphaMax, 1e-6);
  EXPECT_NE(fit.message.find("bound"), std::string::npos) << fit.message;
}

}  // namespace
}  // namespace rheo
