#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "rheo/steady_estimator.hpp"

using namespace rheo;

namespace {

/// Portable standard normal deviates (Box-Muller on mt19937_64, whose output is fixed).
class Gaussian {
 public:
  explicit Gaussian(std::uint64_t seed) : engine_(seed) {}
  double operator()() {
    const double u1 = (static_cast<double>(engine_() >> 11) + 1) * 0x1.0p-53;
    const double u2 = static_cast<double>(engine_() >> 11) * 0x1.0p-53;
    return std::sqrt(-2 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
  }

 private:
  std::mt19937_64 engine_;
};

std::vector<double> ar1(double a, std::size_t n, std::uint64_t seed) {
  Gaussian gauss(seed);
  std::vector<double> x(n);
  double prev = gauss() / std::sqrt(1 - a * a);
  for (auto& v : x) v = prev = a * prev + gauss();
  return x;
}

FlowSampleSource source_of(const std::vector<FlowSample>& samples, std::size_t count) {
  return [&samples, count](const std::function<void(const FlowSample&)>& visit) {
    for (std::size_t i = 0; i < count && i < samples.size(); ++i) visit(samples[i]);
  };
}

FlowSampleSource source_of(const std::vector<FlowSample>& samples) {
  return source_of(samples, samples.size());
}

/// Stress with pressure P, shear stress -tau (so that mu > 0 for dv_x/dy > 0) and a normal
/// stress difference.
Mat3 stress(double P, double tau, double dxx = 0) {
  return Mat3{{{-P + dxx, tau, 0}, {tau, -P - dxx, 0}, {0, 0, -P}}};
}

/// A simple-shear box history: lx, lz fixed, ly breathing by AMPLITUDE (relative), the tilt
/// advancing by g ly_mid dt each interval and flipping at half a box length. The stress is
/// constant; phi carries NOISE (a series of deviations) around 0.6.
std::vector<FlowSample> shear_history(std::size_t n, double g, double amplitude, double dt,
                                      const std::vector<double>& phi_noise = {}) {
  std::vector<FlowSample> out;
  double xy = 0;
  double previous_ly = 10;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    const double ly = 10 * (1 + amplitude * std::sin(0.7 * static_cast<double>(k)));
    if (k > 0) xy += g * 0.5 * (ly + previous_ly) * dt;
    previous_ly = ly;
    double wrapped = std::remainder(xy, 10.0);  // lx = 10: flip into [-5, 5]
    FlowSample s;
    s.time = t;
    s.cell = Cell{10, ly, 10, wrapped, 0, 0};
    s.sigma = stress(1e-3, 1.5e-4);
    s.phi = 0.6 + (k < phi_noise.size() ? phi_noise[k] : 0.0);
    s.Z = 5.5;
    s.ke = 1e-6;
    s.fabric = {0.1, -0.05, -0.05, 0.2, 0, 0};
    out.push_back(s);
  }
  return out;
}

}  // namespace

TEST(HeadlineValues, IsotropicDilationLeavesShearObservablesUnchanged) {
  MeanState shear;
  shear.L = Mat3{{{0, 2e-4, 0}, {0, 0, 0}, {0, 0, 0}}};
  shear.sigma = Mat3{{{-1.02e-3, 1.4e-4, 0}, {1.4e-4, -0.99e-3, 0}, {0, 0, -0.99e-3}}};
  MeanState dilated = shear;
  for (int i = 0; i < 3; ++i) dilated.L[i][i] += 3e-5;  // a compacting-or-dilating box
  const auto a = headline_values(shear, 1.0, 1.91), b = headline_values(dilated, 1.0, 1.91);
  for (const char* name : {"mu", "N0_P", "N1_P", "beta", "shear_rate", "I", "tau"}) {
    EXPECT_NEAR(a.at(name), b.at(name), 1e-12 * std::fabs(a.at(name)) + 1e-15) << name;
  }
  EXPECT_NEAR(b.at("D_trace"), 9e-5, 1e-18);
  EXPECT_NEAR(b.at("trD_g"), 9e-5 / 2e-4, 1e-12);
  EXPECT_NEAR(a.at("mu"), 1.4e-4 / 1e-3, 1e-12);
  EXPECT_NEAR(std::fabs(a.at("beta")), 1.0, 1e-12);
}

TEST(SteadyEstimator, FluctuatingBoxWithFlipsGivesTheExactMeanShearRate) {
  const double g = 3e-4, dt = 2.0;
  const auto samples = shear_history(4001, g, 0.05, dt);  // strain 2.4: several flips
  EstimatorSettings settings;
  const EstimatorResult r = estimate_steady_window(source_of(samples), settings);
  EXPECT_EQ(r.intervals, 4000);
  EXPECT_NEAR(r.mean_L[0][1], g, 1e-9 * g);  // exact up to rounding, flips and breathing undone
  // L_yy averages to ln(ly_end / ly_start) / T: small here, and D' removes only its trace part.
  EXPECT_NEAR(r.estimates.at("shear_rate").value, g, 2e-3 * g);
  EXPECT_NEAR(r.estimates.at("mu").value, 0.15, 2e-3 * 0.15);
  EXPECT_NEAR(r.strain, g * 4000 * dt, 3e-3 * g * 4000 * dt);
  // The per-sample formula on the same history is biased by the breathing: its mean g is far off.
  double per_sample = 0;
  for (std::size_t k = 1; k < samples.size(); ++k) {
    Cell before = samples[k - 1].cell, after = samples[k].cell;
    after = unwrap_cell(before, after);
    per_sample += decompose(velocity_gradient(before, after, dt)).g;
  }
  per_sample /= 4000;
  EXPECT_GT(per_sample, 10 * g);
}

TEST(SteadyEstimator, ProjectedShearStressAveragesToTheHeadlineValue) {
  Gaussian gauss(7);
  std::vector<FlowSample> samples = shear_history(2001, 2e-4, 0.02, 2.0);
  for (auto& s : samples)
    s.sigma = stress(1e-3 * (1 + 0.1 * gauss()), 1.2e-4 * (1 + 0.3 * gauss()), 1e-5 * gauss());
  const EstimatorResult r = estimate_steady_window(source_of(samples), EstimatorSettings{});
  const RateDecomposition rates = decompose(r.mean_L);
  const Mat3 D = deviator(rates.D);
  const double g = std::sqrt(2 * contract(D, D));
  double mean_tau = 0, mean_P = 0;
  for (std::size_t k = 1; k < samples.size(); ++k) {
    mean_tau += contract(samples[k].sigma, D) / g;
    mean_P += -trace(samples[k].sigma) / 3;
  }
  mean_tau /= 2000;
  mean_P /= 2000;
  EXPECT_NEAR(r.estimates.at("tau").value, mean_tau, 1e-12 * std::fabs(mean_tau));
  EXPECT_NEAR(r.estimates.at("pressure").value, mean_P, 1e-12 * mean_P);
  EXPECT_NEAR(r.estimates.at("mu").value, mean_tau / mean_P, 1e-12);
  EXPECT_GT(r.estimates.at("tau").var, 0);
}

TEST(SteadyEstimator, JackknifeAndBlockingAgreeWithTheAnalyticErrorOfAnAr1Series) {
  const double a = 0.9, sd = 1e-3;
  const std::size_t n = 1 << 16;
  auto noise = ar1(a, n + 1, 11);
  for (auto& v : noise) v *= sd * std::sqrt(1 - a * a);  // stationary standard deviation sd
  const auto samples = shear_history(n + 1, 2e-4, 0.0, 2.0, noise);
  const EstimatorResult r = estimate_steady_window(source_of(samples), EstimatorSettings{});
  const Estimate& phi = r.estimates.at("phi");
  const double analytic = sd * std::sqrt((1 + a) / (1 - a) / static_cast<double>(n));
  EXPECT_NEAR(phi.err, analytic, 0.25 * analytic);
  EXPECT_NEAR(phi.var, sd * sd, 0.2 * sd * sd);
  const double tau_analytic = 0.5 * (1 + a) / (1 - a);  // 9.5 samples
  EXPECT_NEAR(phi.tau_int, tau_analytic, 0.3 * tau_analytic);
  EXPECT_TRUE(phi.plateau);
  // The blocking error of the linearised series (tau_int) and the jackknife agree.
  const double blocking = std::sqrt(2 * phi.tau_int * phi.var / static_cast<double>(n));
  EXPECT_NEAR(phi.err, blocking, 0.25 * blocking);
  for (const char* name : kKeyObservables) {
    EXPECT_TRUE(r.estimates.at(name).plateau) << name << " tau " << r.estimates.at(name).tau_int;
  }
  EXPECT_TRUE(r.decorrelated) << r.decorrelated_blocks;
  EXPECT_EQ(r.blocks, 32);
}

TEST(StoppingRule, StopsAnAr1RunNearTheAnalyticLength) {
  const double a = 0.95, sd = 2e-3, target = 1e-4;
  // n* such that sd sqrt((1 + a)/(1 - a)/n*) = target.
  const double analytic = sd * sd * (1 + a) / (1 - a) / (target * target);  // 15,600 samples
  auto noise = ar1(a, 200000, 5);
  for (auto& v : noise) v *= sd * std::sqrt(1 - a * a);
  const auto samples = shear_history(noise.size(), 2e-4, 0.0, 2.0, noise);
  PrecisionTargets targets;
  targets.mu_rel_err = 0;
  targets.phi_err = target;
  std::size_t stopped = 0;
  for (double n = 1000; n < 200000; n *= 1.1) {  // decision points, as the worker has them
    const auto count = static_cast<std::size_t>(n);
    const EstimatorResult r =
        estimate_steady_window(source_of(samples, count), EstimatorSettings{});
    const PrecisionVerdict v = judge_precision(r, targets);
    if (v.targets_met && v.stationary) {
      stopped = count;
      break;
    }
  }
  ASSERT_GT(stopped, 0U);
  EXPECT_GT(static_cast<double>(stopped), 0.6 * analytic);
  EXPECT_LT(static_cast<double>(stopped), 1.6 * analytic);
}

TEST(StoppingRule, ACompactingWindowIsNotStationary) {
  // lz shrinks by 2% over the window: tr(D)/g clearly negative.
  auto samples = shear_history(3001, 2e-4, 0.0, 2.0);
  Gaussian gauss(3);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    samples[k].cell.lz = 10 * (1 - 0.02 * static_cast<double>(k) / 3000) + 1e-3 * gauss();
  }
  const EstimatorResult r = estimate_steady_window(source_of(samples), EstimatorSettings{});
  const PrecisionVerdict v = judge_precision(r, PrecisionTargets{});
  EXPECT_FALSE(v.stationary);
  EXPECT_NE(v.not_stationary.find("compacts"), std::string::npos) << v.not_stationary;
  EXPECT_LT(r.estimates.at("trD_g").value, 0);
}

TEST(SteadyEstimator, TooFewSamplesGiveNaNErrorsNotACrash) {
  const auto samples = shear_history(2, 2e-4, 0.0, 2.0);
  const EstimatorResult r = estimate_steady_window(source_of(samples), EstimatorSettings{});
  EXPECT_EQ(r.intervals, 1);
  EXPECT_TRUE(std::isnan(r.estimates.at("mu").err));
  EXPECT_FALSE(r.decorrelated);
  EXPECT_FALSE(judge_precision(r, PrecisionTargets{}).targets_met);
}
