#pragma once
// The disturbance guard (docs/physics.md, "Disturbances"): what no steady granular flow does.
// In a dense packing (phi of the previous sample at least kDisturbanceDensePhi) a sample is a
// disturbance when
//   * its kinetic energy per particle exceeds kDisturbanceKeFactor times the smaller of the two
//     samples before it, and kDisturbanceKeFloor * p * dbar^3 (p the previous sample's
//     pressure: below that the grains hardly move, and ratios of tiny numbers are noise), or
//   * its volume fraction is more than kDisturbancePhiDrop below the larger of the two samples
//     before it.
// Triggers within kDisturbanceMerge samples of each other are one event; its sizes are the
// largest of the ratio and of the drop. Pure logic over a series.
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace rheo {

inline constexpr double kDisturbanceDensePhi = 0.5;
inline constexpr double kDisturbanceKeFactor = 10.0;
inline constexpr double kDisturbanceKeFloor = 1e-4;
inline constexpr double kDisturbancePhiDrop = 0.01;
inline constexpr std::int64_t kDisturbanceMerge = 2;

struct Disturbance {
  std::int64_t row = 0;   ///< first triggering sample (0-based row of the series)
  std::int64_t step = 0;  ///< its step
  double ke_ratio = 1;    ///< largest kinetic-energy ratio to the reference samples
  double phi_drop = 0;    ///< largest fall of phi below the reference samples
  bool operator==(const Disturbance&) const = default;
};

/// Feeds samples in order; returns the events found so far.
class DisturbanceDetector {
 public:
  explicit DisturbanceDetector(double mean_diameter) : mean_diameter_(mean_diameter) {}
  void observe(std::int64_t step, double ke, double phi, double pressure);
  const std::vector<Disturbance>& events() const { return events_; }

 private:
  double mean_diameter_;
  std::int64_t row_ = 0;
  std::int64_t last_trigger_row_ = -1000;
  double ke_[2] = {0, 0}, phi_[2] = {0, 0}, pressure_prev_ = 0;
  std::vector<Disturbance> events_;
};

/// One line per event for a reason text: "step S (kinetic energy x R, phi -D)".
std::string describe(const std::vector<Disturbance>& events, std::size_t at_most = 3);

nlohmann::json to_json(const std::vector<Disturbance>& events);
/// Throws std::runtime_error naming the bad field.
std::vector<Disturbance> disturbances_from_json(const nlohmann::json& j);

}  // namespace rheo
