#include "rheo/disturbance.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace rheo {

void DisturbanceDetector::observe(std::int64_t step, double ke, double phi, double pressure) {
  const std::int64_t row = row_++;
  if (row >= 2 && std::isfinite(ke) && std::isfinite(phi) && phi_[1] >= kDisturbanceDensePhi) {
    const double ke_reference = std::min(ke_[0], ke_[1]);
    const double phi_reference = std::max(phi_[0], phi_[1]);
    const double floor =
        kDisturbanceKeFloor * std::fabs(pressure_prev_) * std::pow(mean_diameter_, 3);
    const double ratio = ke_reference > 0 ? ke / ke_reference : 0.0;
    const bool ke_burst = ke > floor && ke > kDisturbanceKeFactor * ke_reference;
    const double drop = phi_reference - phi;
    const bool phi_fall = drop > kDisturbancePhiDrop;
    if (ke_burst || phi_fall) {
      if (!events_.empty() && row - last_trigger_row_ <= kDisturbanceMerge) {
        Disturbance& e = events_.back();
        if (ke_burst) e.ke_ratio = std::max(e.ke_ratio, ratio);
        if (phi_fall) e.phi_drop = std::max(e.phi_drop, drop);
      } else {
        events_.push_back({row, step, ke_burst ? ratio : 1.0, phi_fall ? drop : 0.0});
      }
      last_trigger_row_ = row;
    }
  }
  ke_[0] = ke_[1];
  ke_[1] = ke;
  phi_[0] = phi_[1];
  phi_[1] = phi;
  pressure_prev_ = pressure;
}

std::string describe(const std::vector<Disturbance>& events, std::size_t at_most) {
  std::string out;
  char text[160];
  for (std::size_t i = 0; i < events.size() && i < at_most; ++i) {
    std::snprintf(text, sizeof text, "%sstep %lld (kinetic energy x%.3g, phi -%.3g)",
                  i == 0 ? "" : "; ", static_cast<long long>(events[i].step), events[i].ke_ratio,
                  events[i].phi_drop);
    out += text;
  }
  if (events.size() > at_most) out += "; " + std::to_string(events.size() - at_most) + " more";
  return out;
}

nlohmann::json to_json(const std::vector<Disturbance>& events) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& e : events) {
    out.push_back(
        {{"step", e.step}, {"row", e.row}, {"ke_ratio", e.ke_ratio}, {"phi_drop", e.phi_drop}});
  }
  return out;
}

std::vector<Disturbance> disturbances_from_json(const nlohmann::json& j) {
  if (!j.is_array()) throw std::runtime_error("/disturbances: expected an array");
  std::vector<Disturbance> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string at = "/disturbances/" + std::to_string(i);
    const auto& e = j[i];
    if (!e.is_object() || !e.contains("step") || !e["step"].is_number_integer() ||
        !e.contains("ke_ratio") || !e["ke_ratio"].is_number() || !e.contains("phi_drop") ||
        !e["phi_drop"].is_number()) {
      throw std::runtime_error(at +
                               ": expected {step: integer, ke_ratio: number, phi_drop: number}");
    }
    out.push_back({e.value("row", std::int64_t{0}), e["step"].get<std::int64_t>(),
                   e["ke_ratio"].get<double>(), e["phi_drop"].get<double>()});
  }
  return out;
}

}  // namespace rheo
