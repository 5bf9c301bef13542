#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "rheo/steady_state.hpp"

using namespace rheo;

namespace {

/// Portable standard normal deviates: mt19937_64's output is fixed by the standard, while
/// std::normal_distribution's algorithm is not.
class Gaussian {
 public:
  explicit Gaussian(std::uint64_t seed) : engine_(seed) {}
  double operator()() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = (static_cast<double>(engine_() >> 11) + 1) * 0x1.0p-53;  // (0, 1]
    const double u2 = static_cast<double>(engine_() >> 11) * 0x1.0p-53;        // [0, 1)
    const double r = std::sqrt(-2 * std::log(u1));
    spare_ = r * std::sin(2 * std::numbers::pi * u2);
    has_spare_ = true;
    return r * std::cos(2 * std::numbers::pi * u2);
  }

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0;
};

/// x_t = a x_{t-1} + e_t, e ~ N(0, 1), started from the stationary distribution.
std::vector<double> ar1(double a, std::size_t n, std::uint64_t seed) {
  Gaussian gauss(seed);
  std::vector<double> x(n);
  double prev = gauss() / std::sqrt(1 - a * a);
  for (auto& v : x) v = prev = a * prev + gauss();
  return x;
}

std::vector<double> iid(std::size_t n, double sigma, std::uint64_t seed) {
  Gaussian gauss(seed);
  std::vector<double> x(n);
  for (auto& v : x) v = sigma * gauss();
  return x;
}

BlockAverager blocked(const std::vector<double>& x) {
  BlockAverager b;
  for (double v : x) b.add(v);
  return b;
}

constexpr int kPlateauLevels = 3;
constexpr double kTolerance = 0.05;

}  // namespace

TEST(RunningMoments, MatchesTwoPassAndSkipsNonFinite) {
  const auto x = iid(1000, 2.0, 1);
  RunningMoments m;
  EXPECT_TRUE(std::isnan(m.mean()));
  EXPECT_TRUE(std::isnan(m.variance()));
  double sum = 0;
  for (double v : x) {
    m.add(v + 1e6);  // large offset: Welford stays accurate where sum of squares would not
    sum += v;
  }
  m.add(std::numeric_limits<double>::quiet_NaN());
  m.add(std::numeric_limits<double>::infinity());
  const double mean = sum / 1000;
  double ss = 0;
  for (double v : x) ss += (v - mean) * (v - mean);
  EXPECT_EQ(m.count(), 1000);
  EXPECT_EQ(m.skipped(), 2);
  EXPECT_NEAR(m.mean(), mean + 1e6, 1e-9);
  EXPECT_NEAR(m.variance(), ss / 1000, 1e-8);
}

TEST(BlockAverager, IidNoiseErrorIsSigmaOverRootN) {
  const std::size_t n = 1 << 16;
  const auto x = iid(n, 1.0, 7);
  const BlockAverager b = blocked(x);
  EXPECT_EQ(b.count(), static_cast<std::int64_t>(n));
  const auto levels = b.levels();
  ASSERT_EQ(levels.size(), 16u);  // block sizes 1 .. 2^15 (2 blocks)
  EXPECT_EQ(levels[0].blocks, static_cast<std::int64_t>(n));
  EXPECT_EQ(levels[15].blocks, 2);
  const PlateauResult p = detect_plateau(levels, b.variance(), kPlateauLevels, kTolerance);
  ASSERT_TRUE(p.found);
  const double expected = 1 / std::sqrt(static_cast<double>(n));
  EXPECT_NEAR(p.error / expected, 1, 0.05) << "error " << p.error;
  EXPECT_NEAR(p.n_effective / static_cast<double>(n), 1, 0.1);
  EXPECT_LE(p.level, 2);  // uncorrelated: flat from the first level
  EXPECT_LT(std::abs(b.mean()), 4 * expected);
  EXPECT_NEAR(b.variance(), 1, 0.02);
}

TEST(BlockAverager, Ar1StandardErrorMatchesAnalytic) {
  const double a = 0.9;
  const std::size_t n = 1 << 18;
  const auto x = ar1(a, n, 20240601);
  const BlockAverager b = blocked(x);
  const double var = 1 / (1 - a * a);
  const double analytic = std::sqrt(var / static_cast<double>(n) * (1 + a) / (1 - a));
  const PlateauResult p = detect_plateau(b.levels(), b.variance(), kPlateauLevels, kTolerance);
  ASSERT_TRUE(p.found);
  const double ratio = p.error / analytic;
  std::cout << "[ AR(1) a=0.9 n=2^18 ] plateau level " << p.level << ", error " << p.error
            << ", analytic " << analytic << ", ratio " << ratio << ", n_eff " << p.n_effective
            << "\n";
  EXPECT_NEAR(ratio, 1, 0.15);
  // The naive (level 0) error is wrong by sqrt((1+a)/(1-a)) ~ 4.4: the test can tell.
  EXPECT_LT(b.levels()[0].error / analytic, 0.3);
  // Blocks must be longer than the correlation time (~1/(1-a) = 10 samples) at the plateau.
  EXPECT_GE(p.level, 4);
}

TEST(BlockAverager, NoPlateauForStronglyCorrelatedOrShortSeries) {
  // Random walk: errors grow with block size forever.
  {
    Gaussian gauss(3);
    BlockAverager b;
    double walk = 0;
    for (int i = 0; i < (1 << 14); ++i) b.add(walk += gauss());
    const PlateauResult p = detect_plateau(b.levels(), b.variance(), kPlateauLevels, kTolerance);
    EXPECT_FALSE(p.found);
    EXPECT_EQ(p.level, -1);
    EXPECT_GT(p.error, 0);  // the largest trustworthy level's error, a lower bound
  }
  // Correlation time (~10^4 samples) far beyond the 2^13 samples.
  {
    const BlockAverager b = blocked(ar1(0.9999, 1 << 13, 11));
    EXPECT_FALSE(detect_plateau(b.levels(), b.variance(), kPlateauLevels, kTolerance).found);
  }
  // Too few samples for three levels of 16 blocks each.
  {
    const BlockAverager b = blocked(iid(60, 1.0, 5));
    const PlateauResult p = detect_plateau(b.levels(), b.variance(), kPlateauLevels, kTolerance);
    EXPECT_FALSE(p.found);
    EXPECT_TRUE(std::isfinite(p.error));
  }
  {
    const PlateauResult p = detect_plateau({}, 1.0, kPlateauLevels, kTolerance);
    EXPECT_FALSE(p.found);
    EXPECT_TRUE(std::isnan(p.error));
  }
}

TEST(BlockAverager, LevelsAreExactBlockMeans) {
  // 8 samples: level 1 block means (1.5, 3.5, 5.5, 7.5), level 2 (2.5, 6.5), level 3 (4.5).
  BlockAverager b;
  for (int i = 1; i <= 8; ++i) b.add(i);
  const auto levels = b.levels();
  ASSERT_EQ(levels.size(), 3u);
  auto expected_error = [](const std::vector<double>& m) {
    double mean = 0;
    for (double v : m) mean += v / static_cast<double>(m.size());
    double c0 = 0;
    for (double v : m) c0 += (v - mean) * (v - mean) / static_cast<double>(m.size());
    return std::sqrt(c0 / static_cast<double>(m.size() - 1));
  };
  EXPECT_NEAR(levels[0].error, expected_error({1, 2, 3, 4, 5, 6, 7, 8}), 1e-14);
  EXPECT_NEAR(levels[1].error, expected_error({1.5, 3.5, 5.5, 7.5}), 1e-14);
  EXPECT_NEAR(levels[2].error, expected_error({2.5, 6.5}), 1e-14);
  EXPECT_EQ(levels[2].blocks, 2);
  EXPECT_NEAR(levels[1].error_of_error, levels[1].error / std::sqrt(6.0), 1e-15);
  EXPECT_DOUBLE_EQ(b.mean(), 4.5);
  EXPECT_DOUBLE_EQ(b.variance(), 5.25);
}

TEST(BlockAverager, MemoryIsLogarithmic) {
  BlockAverager b;
  Gaussian gauss(9);
  for (int i = 0; i < 100000; ++i) b.add(gauss());
  EXPECT_EQ(b.to_json()["levels"].size(), 17u);  // ceil(log2(100000))
}

TEST(Serialisation, RoundTripContinuesIdentically) {
  const auto first = ar1(0.8, 12345, 17);
  const auto second = ar1(0.8, 20001, 18);
  BlockAverager blocks;
  CoarseSeries coarse(64);
  RunningMoments moments;
  for (double v : first) {
    blocks.add(v);
    coarse.add(v);
    moments.add(v);
  }
  moments.add(std::nan(""));
  // Through text, as in a checkpoint file.
  BlockAverager blocks2 = BlockAverager::from_json(nlohmann::json::parse(blocks.to_json().dump()));
  CoarseSeries coarse2 = CoarseSeries::from_json(nlohmann::json::parse(coarse.to_json().dump()));
  RunningMoments moments2 =
      RunningMoments::from_json(nlohmann::json::parse(moments.to_json().dump()));
  EXPECT_EQ(blocks2.to_json(), blocks.to_json());
  for (double v : second) {
    blocks.add(v);
    blocks2.add(v);
    coarse.add(v);
    coarse2.add(v);
    moments.add(v);
    moments2.add(v);
  }
  EXPECT_EQ(blocks2.to_json().dump(), blocks.to_json().dump());
  EXPECT_EQ(coarse2.to_json().dump(), coarse.to_json().dump());
  EXPECT_EQ(moments2.to_json().dump(), moments.to_json().dump());
  EXPECT_EQ(moments2.skipped(), 1);
  const auto l1 = blocks.levels(), l2 = blocks2.levels();
  ASSERT_EQ(l1.size(), l2.size());
  for (std::size_t i = 0; i < l1.size(); ++i) {
    EXPECT_EQ(l1[i].blocks, l2[i].blocks);
    EXPECT_EQ(l1[i].error, l2[i].error);  // bit-identical, not merely close
  }
  EXPECT_EQ(blocks.mean(), blocks2.mean());
  EXPECT_EQ(coarse.bins(), coarse2.bins());
  EXPECT_EQ(coarse.bin_width(), coarse2.bin_width());
}

TEST(Serialisation, MalformedJsonIsRejectedWithContext) {
  BlockAverager b;
  for (int i = 0; i < 5; ++i) b.add(i);
  nlohmann::json j = b.to_json();
  j["levels"][1]["n"] = 3;  // odd count without a pending block mean
  try {
    BlockAverager::from_json(j);
    FAIL() << "accepted an inconsistent level";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("BlockAverager JSON: /levels/1"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(BlockAverager::from_json(nlohmann::json::object()), std::invalid_argument);
  EXPECT_THROW(RunningMoments::from_json(nlohmann::json{{"n", -1}, {"mean", 0}, {"m2", 0}}),
               std::invalid_argument);
  CoarseSeries c(8);
  for (int i = 0; i < 5; ++i) c.add(i);
  nlohmann::json jc = c.to_json();
  jc["total"] = 6;
  EXPECT_THROW(CoarseSeries::from_json(jc), std::invalid_argument);
  jc = c.to_json();
  jc["width"] = 3;
  EXPECT_THROW(CoarseSeries::from_json(jc), std::invalid_argument);
}

TEST(CoarseSeries, MemoryBoundedAndBinsAreExactMeans) {
  const std::size_t capacity = 64;
  CoarseSeries c(capacity);
  const auto x = ar1(0.5, 100000, 4);
  for (double v : x) {
    c.add(v);
    ASSERT_LT(c.bins().size(), capacity);
  }
  EXPECT_EQ(c.count(), 100000);
  // 100000 / 63 < width: 2048 samples per bin, 48 complete bins.
  EXPECT_EQ(c.bin_width(), 2048);
  EXPECT_EQ(c.bins().size(), 100000u / 2048u);
  for (std::size_t i = 0; i < c.bins().size(); ++i) {
    double sum = 0;
    for (auto k = c.bin_start(i); k < c.bin_start(i + 1); ++k)
      sum += x[static_cast<std::size_t>(k)];
    EXPECT_NEAR(c.bins()[i], sum / 2048, 1e-12) << "bin " << i;
  }
  EXPECT_THROW(CoarseSeries(7), std::invalid_argument);
  EXPECT_THROW(CoarseSeries(4), std::invalid_argument);
}

namespace {

/// Linear ramp from AMPLITUDE down to 0 over the first RAMP samples, then stationary; plus
/// noise.
std::vector<double> ramp_series(std::size_t n, std::size_t ramp, double amplitude,
                                const std::vector<double>& noise) {
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double drift =
        i < ramp ? amplitude * (1 - static_cast<double>(i) / static_cast<double>(ramp)) : 0;
    x[i] = 0.6 + drift + noise[i];
  }
  return x;
}

std::int64_t coarse_transient_end(const std::vector<double>& x) {
  CoarseSeries c(1024);
  for (double v : x) c.add(v);
  const auto end = mser_transient_end(c.bins());
  EXPECT_TRUE(end.has_value());
  return end ? c.bin_start(*end) : -1;
}

}  // namespace

TEST(Mser, FindsEndOfLinearRampWithinTenPercent) {
  const std::size_t n = 1 << 17, ramp = n / 5;
  const auto x = ramp_series(n, ramp, 0.5, iid(n, 0.1, 21));
  const std::int64_t end = coarse_transient_end(x);
  const double rel =
      static_cast<double>(end - static_cast<std::int64_t>(ramp)) / static_cast<double>(ramp);
  std::cout << "[ linear ramp, iid noise ] true end " << ramp << ", found " << end
            << ", relative error " << rel << "\n";
  EXPECT_LT(std::abs(rel), 0.10);
}

TEST(Mser, FindsEndOfRampWithCorrelatedNoise) {
  // MSER truncates where the remaining drift is comparable to the noise of one bin; with
  // correlated noise that noise is larger (sd 0.115 * sqrt(19 / 256) ~ 0.03 for 256-sample
  // bins), so the ramp must stand out more than in the iid case: amplitude 1 means the cut
  // falls ~1.4 * 0.03 / 1 of the ramp length early.
  const std::size_t n = 1 << 17, ramp = n / 5;
  auto noise = ar1(0.9, n, 22);
  for (double& v : noise) v *= 0.05;  // stationary sd 0.115
  const auto x = ramp_series(n, ramp, 1.0, noise);
  const std::int64_t end = coarse_transient_end(x);
  const double rel =
      static_cast<double>(end - static_cast<std::int64_t>(ramp)) / static_cast<double>(ramp);
  std::cout << "[ linear ramp, AR(1) noise ] true end " << ramp << ", found " << end
            << ", relative error " << rel << "\n";
  EXPECT_LT(std::abs(rel), 0.10);
}

TEST(Mser, ExponentialRelaxationTruncatedWhereDriftMeetsNoise) {
  // x = A exp(-t / tau): the truncation must fall after the drift is large compared with the
  // bin noise and before it is negligible.
  const std::size_t n = 1 << 17;
  const double tau = n / 25.0, amplitude = 1.0;
  const auto noise = iid(n, 0.1, 23);
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i)
    x[i] = amplitude * std::exp(-static_cast<double>(i) / tau) + noise[i];
  const std::int64_t end = coarse_transient_end(x);
  // Drift falls to 1e-2 at 4.6 tau and to 1e-4 at 9.2 tau; bin noise is 0.1/sqrt(256) ~ 6e-3.
  EXPECT_GT(static_cast<double>(end), 3 * tau);
  EXPECT_LT(static_cast<double>(end), 9 * tau);
}

TEST(Mser, StationaryAndDriftingSeries) {
  const auto stationary = iid(512, 1.0, 31);
  const auto end = mser_transient_end(stationary);
  ASSERT_TRUE(end.has_value());
  EXPECT_LT(*end, 128u);
  std::vector<double> drifting(512);
  for (std::size_t i = 0; i < drifting.size(); ++i) drifting[i] = static_cast<double>(i);
  EXPECT_FALSE(mser_transient_end(drifting).has_value());
  EXPECT_FALSE(mser_transient_end(std::vector<double>(7, 1.0)).has_value());
}

TEST(SteadyStats, StatisticsOfTheSteadyPartOnly) {
  const std::size_t n = 1 << 16, ramp = n / 5;
  const auto noise = iid(n, 0.1, 41);
  const auto x = ramp_series(n, ramp, 5.0, noise);
  const SteadyStats s = steady_stats(x, ramp, kPlateauLevels, kTolerance);
  EXPECT_EQ(s.samples, static_cast<std::int64_t>(n - ramp));
  EXPECT_TRUE(s.plateau);
  const double expected_error = 0.1 / std::sqrt(static_cast<double>(n - ramp));
  EXPECT_NEAR(s.mean, 0.6, 4 * expected_error);
  EXPECT_NEAR(s.variance, 0.01, 0.0005);
  EXPECT_NEAR(s.std_error / expected_error, 1, 0.1);
  // Including the transient ruins the mean: the truncation matters.
  const SteadyStats all = steady_stats(x, 0, kPlateauLevels, kTolerance);
  EXPECT_GT(all.mean - 0.6, 0.3);

  const SteadyStats none = steady_stats(x, n, kPlateauLevels, kTolerance);
  EXPECT_EQ(none.samples, 0);
  EXPECT_TRUE(std::isnan(none.mean));
  const nlohmann::json j = none.to_json();
  EXPECT_TRUE(j["mean"].is_null());
  EXPECT_EQ(j["n"], 0);
  EXPECT_EQ(j["plateau"], false);
  const nlohmann::json js = s.to_json();
  for (const char* key : {"mean", "var", "err", "n", "n_eff", "plateau"})
    EXPECT_TRUE(js.contains(key)) << key;
  EXPECT_EQ(js["n"], s.samples);
}

TEST(Convergence, CheckFromCoarseSeriesAlone) {
  const std::size_t n = 1 << 17, ramp = n / 5;
  auto noise = ar1(0.9, n, 51);
  for (double& v : noise) v *= 0.05;
  const auto x = ramp_series(n, ramp, 1.0, noise);
  CoarseSeries c(1024);
  std::size_t i = 0;
  // Early on (still inside the ramp) the run must not be declared converged.
  for (; i < ramp / 2; ++i) c.add(x[i]);
  EXPECT_FALSE(check_convergence(c, kPlateauLevels, kTolerance).converged);
  for (; i < n; ++i) c.add(x[i]);
  const ConvergenceCheck check = check_convergence(c, kPlateauLevels, kTolerance);
  ASSERT_TRUE(check.transient_found);
  EXPECT_NEAR(static_cast<double>(check.transient_end), static_cast<double>(ramp), 0.1 * ramp);
  EXPECT_TRUE(check.plateau.found);
  EXPECT_TRUE(check.converged);
  EXPECT_GE(check.steady_samples, check.transient_end);
  EXPECT_NEAR(check.steady_mean, 0.6, 0.02);
  // The steady mean's error from the bins matches the analytic AR(1) value.
  const double a = 0.9, var = 0.05 * 0.05 / (1 - a * a);
  const double analytic =
      std::sqrt(var / static_cast<double>(check.steady_samples) * (1 + a) / (1 - a));
  EXPECT_NEAR(check.plateau.error / analytic, 1, 0.3);
}
