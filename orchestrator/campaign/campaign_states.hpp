#pragma once
// The (P, N) states of a campaign document: its "states" and "grid" read, checked against each
// other and against the rules between values, each with its settings layered (not installed).
#include <nlohmann/json.hpp>
#include <vector>

#include "rheo/backend_settings.hpp"
#include "rheo/campaign.hpp"

namespace rheo::campaign_detail {

struct CampaignStates {
  std::vector<CampaignState> states;  ///< in document order: "states", then each grid's P x N
  BackendSettings settings;           ///< the `backend` object, read and checked
};

/// The states and backend settings of DOC (an object). ISSUES holds what was found before
/// (schema, duplicate keys); a part of DOC at or below the pointer of one of them is not read
/// further, and the issues found here are appended. A document that would expand to more than
/// kMaxCampaignJobs simulations is refused before any state is read. The result is complete
/// only when no issue was added.
CampaignStates read_states(const nlohmann::json& doc, std::vector<CampaignIssue>& issues);

}  // namespace rheo::campaign_detail
