#pragma once
// The layering of a state's settings: defaults < campaign < matching overrides < grid or state,
// each level's "protocol" and "run" merged over the ones below, and where each effective value
// was set, to blame the right line when two values disagree (not installed).
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "rheo/campaign.hpp"

namespace rheo::campaign_detail {

/// One level of settings: the campaign itself, an override rule, a grid or a state.
struct Layer {
  std::string where;                         ///< JSON pointer of the object ("" for the campaign)
  const nlohmann::json* protocol = nullptr;  ///< its "protocol" object, if any
  const nlohmann::json* run = nullptr;       ///< its "run" object, if any
  std::optional<int> mpi_ranks;
};

/// The settings OBJECT (found at WHERE) gives; members of the wrong type are ignored (the
/// schema reports them). OBJECT must outlive the layer.
Layer layer_of(const nlohmann::json& object, std::string where);

/// An entry of "overrides": its settings and the (P, N) values it applies to.
struct OverrideRule {
  Layer layer;
  const nlohmann::json* where_P = nullptr;  ///< a number or a list of them; null: any P
  const nlohmann::json* where_N = nullptr;  ///< the same for N
  bool used = false;                        ///< set by whoever layers a state with it

  bool matches(double P, std::int64_t N) const;
};

/// The rules of DOC's "overrides", in order; DOC's overrides must be schema-valid (each entry
/// has a "where" object). None when DOC has no "overrides" array.
std::vector<OverrideRule> override_rules(const nlohmann::json& doc);

/// Where an effective value was last set: index of its layer (-1: the default) and pointer.
struct Origin {
  int layer = -1;
  std::string where;
};

/// The effective settings of a stack of layers.
struct LayeredSettings {  // NOLINT(bugprone-exception-escape): implicit members only move and free
  nlohmann::json protocol;  ///< to_json(ProtocolParams{}) merge-patched by every layer
  nlohmann::json run;       ///< to_json(RunParams{}) the same, step counts integral
  int mpi_ranks = 1;
  /// "protocol/KEY" and "run/KEY" of each value some layer set; absent ones are defaults
  std::map<std::string, Origin> origins;
};

/// Merges LAYERS, lowest first.
LayeredSettings layered_settings(const std::vector<Layer>& layers);

/// Step counts of RUN written as floats (8e8) turned into the integers the job document wants.
void make_step_counts_integral(nlohmann::json& run);

/// The issue when VALUES[LOW_KEY] > VALUES[HIGH_KEY] ("run/min_steps" and "run/max_steps", the
/// part after the '/' indexing VALUES): it blames the value set at the more specific layer (the
/// low one when both are at the same layer), or STATE_WHERE when both are defaults, and names
/// the other value with where it was set. None when they are in order.
std::optional<CampaignIssue> order_issue(const LayeredSettings& settings,
                                         const nlohmann::json& values,
                                         const std::string& state_where, const std::string& low_key,
                                         const std::string& high_key);

}  // namespace rheo::campaign_detail
