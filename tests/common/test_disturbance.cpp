// The disturbance guard (rheo/disturbance.hpp): bursts of the box are found, steady noise, the
// dilute start and a creeping, nearly arrested packing are not; a burst in the steady window
// makes the run not_steady, one in the transient does not.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "rheo/disturbance.hpp"
#include "rheo/result_event.hpp"
#include "rheo/run_analysis.hpp"

namespace rheo {
namespace {

struct Sample {
  double ke, phi, pressure;
};

/// A dense steady sample stream: phi 0.628 +- 4e-4, ke 1e-8 with 30% noise, p 1e-5 +- 2%.
std::vector<Sample> steady(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Sample> out;
  for (std::size_t i = 0; i < n; ++i) {
    out.push_back(
        {1e-8 * std::exp(0.3 * g(rng)), 0.628 + 4e-4 * g(rng), 1e-5 * (1 + 0.02 * g(rng))});
  }
  return out;
}

std::vector<Disturbance> detect(const std::vector<Sample>& samples) {
  DisturbanceDetector d(1.0);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    d.observe(static_cast<std::int64_t>(500 * (i + 1)), samples[i].ke, samples[i].phi,
              samples[i].pressure);
  }
  return d.events();
}

TEST(Disturbance, SteadyNoiseDiluteStartAndCreepAreNoDisturbance) {
  EXPECT_TRUE(detect(steady(5000, 1)).empty());
  std::vector<Sample> dilute;  // compaction from phi 0.05: ke jumps by orders of magnitude
  dilute.reserve(200);
  for (int i = 0; i < 200; ++i) {
    dilute.push_back({(i % 7 == 0 ? 1e-3 : 1e-7), 0.05 + 0.002 * i, 1e-5});
  }
  EXPECT_TRUE(detect(dilute).empty());
  std::vector<Sample> creep = steady(300, 2);  // nearly arrested: ke far below 1e-4 p d^3
  for (std::size_t i = 0; i < creep.size(); ++i) creep[i].ke = (i % 2 ? 1e-16 : 1e-14);
  EXPECT_TRUE(detect(creep).empty());
}

TEST(Disturbance, ABurstOfTheBoxIsOneEventWithItsSizes) {
  std::vector<Sample> s = steady(400, 3);
  // As measured at P = 1e-5 after a write_restart checkpoint: ke x75 within a sample, then the
  // box blows up (phi 0.628 -> 0.60) and recovers over many samples.
  s[200].ke = 7.5e-7;
  s[201].ke = 3e-6;
  s[201].phi = 0.615;
  s[202].phi = 0.600;
  for (std::size_t i = 203; i < 260; ++i) {
    s[i].ke = 3e-6 * std::exp(-0.1 * static_cast<double>(i - 202));
    s[i].phi = 0.600 + 0.028 * (1 - std::exp(-0.1 * static_cast<double>(i - 202)));
  }
  const auto events = detect(s);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].row, 200);
  EXPECT_EQ(events[0].step, 500 * 201);
  EXPECT_GT(events[0].ke_ratio, 10);
  EXPECT_GT(events[0].phi_drop, 0.02);
  EXPECT_EQ(disturbances_from_json(to_json(events)), events);
  EXPECT_NE(describe(events).find("step 100500 (kinetic energy x"), std::string::npos);
}

TEST(Disturbance, EncodedInTheResultEventAndRejectedWhenMalformed) {
  ResultEvent r;
  r.steps = 10;
  r.disturbances = {{4, 2000, 80.0, 0.03}};
  const ResultEvent back = decode_result_event(encode_result_event(r));
  EXPECT_EQ(back.disturbances, r.disturbances);
  nlohmann::json bad = encode_result_event(r);
  bad["disturbances"][0].erase("step");
  EXPECT_THROW(decode_result_event(bad), ResultEventError);
  bad["disturbances"] = "many";
  EXPECT_THROW(decode_result_event(bad), ResultEventError);
}

}  // namespace
}  // namespace rheo
