#include "campaign_layers.hpp"

#include <algorithm>
#include <cstdint>

namespace rheo::campaign_detail {

using nlohmann::json;

Layer layer_of(const json& object, std::string where) {
  Layer layer;
  layer.where = std::move(where);
  if (auto it = object.find("protocol"); it != object.end() && it->is_object()) {
    layer.protocol = &*it;
  }
  if (auto it = object.find("run"); it != object.end() && it->is_object()) layer.run = &*it;
  if (auto it = object.find("mpi_ranks"); it != object.end() && it->is_number_integer()) {
    layer.mpi_ranks = it->get<int>();
  }
  return layer;
}

namespace {

bool value_matches(const json* condition, double value) {
  if (condition == nullptr) return true;
  if (condition->is_number()) return condition->get<double>() == value;
  return std::any_of(condition->begin(), condition->end(),
                     [&](const json& v) { return v.is_number() && v.get<double>() == value; });
}

}  // namespace

bool OverrideRule::matches(double P, std::int64_t N) const {
  return value_matches(where_P, P) && value_matches(where_N, static_cast<double>(N));
}

std::vector<OverrideRule> override_rules(const json& doc) {
  std::vector<OverrideRule> rules;
  auto it = doc.find("overrides");
  if (it == doc.end() || !it->is_array()) return rules;
  for (std::size_t i = 0; i < it->size(); ++i) {
    const json& entry = (*it)[i];
    OverrideRule rule;
    rule.layer = layer_of(entry, "/overrides/" + std::to_string(i));
    const json& where = entry.at("where");
    if (auto p = where.find("P"); p != where.end()) rule.where_P = &*p;
    if (auto n = where.find("N"); n != where.end()) rule.where_N = &*n;
    rules.push_back(std::move(rule));
  }
  return rules;
}

LayeredSettings layered_settings(const std::vector<Layer>& layers) {
  LayeredSettings settings;
  settings.protocol = to_json(ProtocolParams{});
  settings.run = to_json(RunParams{});
  for (std::size_t i = 0; i < layers.size(); ++i) {
    const Layer& layer = layers[i];
    const int index = static_cast<int>(i);
    if (layer.protocol != nullptr) {
      settings.protocol.merge_patch(*layer.protocol);
      for (const auto& [key, unused] : layer.protocol->items()) {
        settings.origins["protocol/" + key] = {index, layer.where + "/protocol/" + key};
      }
    }
    if (layer.run != nullptr) {
      settings.run.merge_patch(*layer.run);
      for (const auto& [key, value] : layer.run->items()) {
        settings.origins["run/" + key] = {index, layer.where + "/run/" + key};
      }
    }
    if (layer.mpi_ranks) settings.mpi_ranks = *layer.mpi_ranks;
  }
  make_step_counts_integral(settings.run);
  return settings;
}

void make_step_counts_integral(json& run) {
  for (const char* key : {"sample_interval", "min_steps", "max_steps", "checkpoint_interval"}) {
    if (run[key].is_number_float()) run[key] = static_cast<std::int64_t>(run[key].get<double>());
  }
}

std::optional<CampaignIssue> order_issue(const LayeredSettings& settings, const json& values,
                                         const std::string& state_where, const std::string& low_key,
                                         const std::string& high_key) {
  auto field = [](const std::string& key) { return key.substr(key.find('/') + 1); };
  const json& low = values.at(field(low_key));
  const json& high = values.at(field(high_key));
  if (low.get<double>() <= high.get<double>()) return std::nullopt;
  auto origin = [&](const std::string& key) {
    auto it = settings.origins.find(key);
    return it == settings.origins.end() ? Origin{-1, ""} : it->second;
  };
  const Origin low_origin = origin(low_key);
  const Origin high_origin = origin(high_key);
  auto source = [&](const Origin& o) {
    return o.layer < 0 ? std::string("default") : "set at " + o.where;
  };
  if (low_origin.layer >= high_origin.layer) {
    return CampaignIssue{low_origin.layer < 0 ? state_where : low_origin.where,
                         "must be <= " + field(high_key) + " (" + high.dump() + ", " +
                             source(high_origin) + "), found " + low.dump()};
  }
  return CampaignIssue{high_origin.where, "must be >= " + field(low_key) + " (" + low.dump() +
                                              ", " + source(low_origin) + "), found " +
                                              high.dump()};
}

}  // namespace rheo::campaign_detail
