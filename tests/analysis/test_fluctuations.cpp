// Fluctuation scaling fits, the agreement test and the fixed-exponent GSL fits on synthetic
// data with known parameters.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rheo/analysis.hpp"
#include "synthetic.hpp"

namespace rheo {
namespace {

const ScalingExponents& exponents(const std::string& property) {
  for (const auto& e : paper_scaling_exponents())
    if (e.property == property) return e;
  throw std::runtime_error(property);
}

// N^a P^b Delta = K (P^c I)^d with a known d.
std::vector<FluctuationPoint> scaling_points(const ScalingExponents& e, double K, double d,
                                             double noise, std::mt19937_64* rng) {
  std::vector<FluctuationPoint> out;
  std::normal_distribution<double> gauss(0.0, noise);
  for (double P : {1e-6, 1e-4, 1e-2})
    for (long long N : {1000LL, 10000LL})
      for (double I : test::log_spaced(1e-4, 1e-1, 10)) {
        FluctuationPoint p;
        p.P = P;
        p.N = N;
        p.I = I;
        const double y = K * std::pow(std::pow(P, e.c) * I, d);
        p.delta = y / (std::pow(static_cast<double>(N), e.a) * std::pow(P, e.b)) *
                  (rng ? std::pow(10.0, gauss(*rng)) : 1.0);
        out.push_back(p);
      }
  return out;
}

TEST(PaperExponents, TableHasEveryPropertyAndItsE) {
  const auto& t = paper_scaling_exponents();
  ASSERT_EQ(t.size(), 8u);
  for (const char* p : {"pressure", "shear_rate", "tau", "N1", "N0", "phi", "Z", "a_c"})
    EXPECT_NO_THROW(exponents(p)) << p;
  // The paper's e = d (c - 1/2) - b holds, to its printed precision, for these rows. Its
  // printed e of shear_rate (0.73; the formula gives 0.46), a_c (-0.1; -0.2) and N0 (1.5;
  // 1.0) do not follow from its own a, b, c, d: the table is kept as printed.
  for (const char* p : {"pressure", "tau", "N1", "phi", "Z"}) {
    const auto& e = exponents(p);
    EXPECT_NEAR(e.paper_d * (e.c - 0.5) - e.b, e.paper_e, 0.011) << p;
  }
  EXPECT_DOUBLE_EQ(exponents("tau").b, -1);
  EXPECT_DOUBLE_EQ(exponents("N0").b, -0.5);
  EXPECT_DOUBLE_EQ(exponents("pressure").b, -0.73);
}

TEST(FluctuationFit, RecoversTheExponentExactly) {
  for (const auto& e : paper_scaling_exponents()) {
    const auto pts = scaling_points(e, 0.3, 0.42, 0, nullptr);
    const auto fits = fit_fluctuation(pts, e);
    ASSERT_EQ(fits.size(), 1u);
    ASSERT_TRUE(fits[0].ok) << fits[0].message;
    EXPECT_EQ(fits[0].range, "all");
    EXPECT_EQ(fits[0].n, 60);
    EXPECT_NEAR(fits[0].d, 0.42, 1e-9) << e.property;
    EXPECT_NEAR(fits[0].log10_K, std::log10(0.3), 1e-9);
    EXPECT_NEAR(fits[0].e, 0.42 * (e.c - 0.5) - e.b, 1e-9);
    EXPECT_NEAR(fits[0].r2, 1.0, 1e-12);
  }
}

TEST(FluctuationFit, NoisyExponentWithinItsError) {
  std::mt19937_64 rng(11);
  const auto& e = exponents("tau");
  const auto pts = scaling_points(e, 1.0, -0.8, 0.05, &rng);
  const auto fit = fit_fluctuation(pts, e).at(0);
  ASSERT_TRUE(fit.ok);
  EXPECT_GT(fit.d_err, 0);
  EXPECT_LT(std::abs(fit.d + 0.8), 4 * fit.d_err);
  EXPECT_NEAR(fit.e_err, std::abs(e.c - 0.5) * fit.d_err, 1e-15);
}

TEST(FluctuationFit, TwoRangesSplitAtI) {
  const auto& e = exponents("a_c");
  // Slope 0.2 below I = 0.01 and 0.88 above, continuous at the split.
  std::vector<FluctuationPoint> pts;
  for (double I : test::log_spaced(1e-4, 1e-1, 16)) {
    FluctuationPoint p{1e-4, 1000, I, 0, true};
    const double x = std::pow(p.P, e.c) * I, xs = std::pow(p.P, e.c) * 0.01;
    const double y = I < 0.01 ? std::pow(x, 0.2) : std::pow(xs, 0.2) * std::pow(x / xs, 0.88);
    p.delta = y / std::pow(1000.0, e.a);
    pts.push_back(p);
  }
  FluctuationOptions o;
  o.split_I = 0.01;
  const auto fits = fit_fluctuation(pts, e, o);
  ASSERT_EQ(fits.size(), 3u);
  EXPECT_EQ(fits[1].range, "low");
  EXPECT_EQ(fits[2].range, "high");
  EXPECT_NEAR(fits[1].d, 0.2, 1e-9);
  EXPECT_NEAR(fits[2].d, 0.88, 1e-9);
  EXPECT_EQ(fits[1].n + fits[2].n, 16);
  EXPECT_GT(fits[0].d, 0.2);
  EXPECT_LT(fits[0].d, 0.88);
}

TEST(FluctuationFit, UnusableAndInvalidPointsAreSkipped) {
  const auto& e = exponents("phi");
  std::vector<FluctuationPoint> pts{{1e-4, 1000, 1e-3, 1e-6, true},
                                    {1e-4, 1000, 1e-2, 2e-6, true},
                                    {1e-4, 1000, 1e-1, 0, true},
                                    {1e-4, 1000, 5e-2, 3e-6, false}};
  auto fit = fit_fluctuation(pts, e).at(0);
  EXPECT_FALSE(fit.ok);
  EXPECT_EQ(fit.n, 2);
  EXPECT_NE(fit.message.find("too few points"), std::string::npos);
  FluctuationOptions o;
  o.include_unusable = true;
  fit = fit_fluctuation(pts, e, o).at(0);
  EXPECT_TRUE(fit.ok) << fit.message;
  EXPECT_EQ(fit.n, 3);
  o.split_I = -1;
  EXPECT_THROW(fit_fluctuation(pts, e, o), std::invalid_argument);
}

TEST(Agreement, EqualValuesAgreeAndDistantOnesDoNot) {
  auto t = test_agreement({0.100, 0.101, 0.099}, {0.002, 0.002, 0.002});
  ASSERT_TRUE(t.ok);
  EXPECT_EQ(t.n, 3);
  EXPECT_EQ(t.dof, 2);
  EXPECT_NEAR(t.mean, 0.1, 1e-12);
  EXPECT_NEAR(t.mean_err, 0.002 / std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(t.chi2, 0.5, 1e-9);
  EXPECT_NEAR(t.p_value, std::exp(-0.25), 1e-9);  // chi2 with 2 dof: Q = exp(-chi2/2)
  EXPECT_TRUE(t.agree);
  t = test_agreement({0.10, 0.12}, {0.002, 0.002});
  EXPECT_TRUE(t.ok);
  EXPECT_FALSE(t.agree);
  EXPECT_LT(t.p_value, 1e-6);
  t = test_agreement({0.1, NAN, 0.2}, {0.01, 0.01, 0});
  EXPECT_FALSE(t.ok);
  EXPECT_EQ(t.n, 1);
}

TEST(Agreement, WeightedMeanUsesInverseVariances) {
  const auto t = test_agreement({1.0, 2.0}, {1.0, 0.5});
  EXPECT_NEAR(t.mean, (1.0 + 2.0 * 4) / 5, 1e-12);
}

TEST(GslPowerLaw, FixedDeGiuliExponentRecoversCAndA) {
  const auto x = test::log_spaced(7e-3, 5e-2, 6);
  const auto y = test::power_law(x, 0.1, 0.55, 0.35, Sign::plus);
  const std::vector<double> err(x.size(), 1e-3);
  const PowerLawFit f = fit_power_law(x, y, err, Sign::plus, 0.35);
  ASSERT_TRUE(f.ok) << f.message;
  EXPECT_NEAR(f.c, 0.1, 1e-9);
  EXPECT_NEAR(f.A, 0.55, 1e-8);
  EXPECT_DOUBLE_EQ(f.alpha, 0.35);
  EXPECT_EQ(f.alpha_err, 0);
  EXPECT_GT(f.c_err, 0);
  EXPECT_NEAR(f.chi2_per_dof, 0, 1e-12);
}

TEST(GslPowerLaw, ErrorsMatchTheLinearizedCovariance) {
  // For fixed alpha the model is linear: the GSL covariance must equal (X^T W X)^-1.
  const auto x = test::log_spaced(1e-2, 1e-1, 5);
  const auto y = test::power_law(x, 0.6, 0.3, 0.5, Sign::minus);
  const std::vector<double> err{1e-3, 2e-3, 1e-3, 3e-3, 1e-3};
  const PowerLawFit f = fit_power_law(x, y, err, Sign::minus, 0.5);
  ASSERT_TRUE(f.ok);
  double s00 = 0, s01 = 0, s11 = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double w = 1 / (err[i] * err[i]), t = -std::sqrt(x[i]);
    s00 += w;
    s01 += w * t;
    s11 += w * t * t;
  }
  const double det = s00 * s11 - s01 * s01;
  EXPECT_NEAR(f.c_err, std::sqrt(s11 / det), 1e-9);
  EXPECT_NEAR(f.A_err, std::sqrt(s00 / det), 1e-9);
}

TEST(IConvention, NamesAndColumns) {
  EXPECT_EQ(i_column(IConvention::paper), "I_paper");
  EXPECT_EQ(i_column(IConvention::standard), "I");
  EXPECT_EQ(parse_i_convention("standard"), IConvention::standard);
  EXPECT_EQ(to_string(parse_i_convention("paper")), "paper");
  EXPECT_THROW(parse_i_convention("Paper"), std::invalid_argument);
}

}  // namespace
}  // namespace rheo
