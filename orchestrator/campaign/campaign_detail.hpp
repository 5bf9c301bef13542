#pragma once
// Internals of the campaign library shared between its translation units (not installed).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rheo/campaign.hpp"

namespace rheo::campaign_detail {

/// Longest string (value or key) a campaign may hold; longer ones are reported before the
/// schema's patterns are matched (std::regex recursion would overflow the stack).
inline constexpr std::size_t kMaxCampaignString = 1024;

/// The embedded text of schemas/campaign.schema.json.
const nlohmann::json& campaign_schema();

/// Validates DOC against the campaign schema and turns valijson's reports into issues that
/// name the offending field and say what was expected and what was found. Container reports
/// ("failed to validate item #3") are dropped in favour of the specific ones beneath them.
std::vector<CampaignIssue> schema_issues(const nlohmann::json& doc);

/// Short human form of a value for messages: numbers and strings as JSON, long containers
/// abbreviated.
std::string describe_value(const nlohmann::json& value);

/// Whether campaign_from_document expands the states into jobs.
enum class Expansion { jobs, states_only };

/// The Campaign of DOC read from SOURCE (named in errors): ISSUES (found in the text before,
/// such as duplicate keys) and the schema's and the states' issues are thrown together as one
/// CampaignError, sorted top-down without repeats; so are the expansion's after them.
/// With Expansion::states_only, Campaign::jobs stays empty.
Campaign campaign_from_document(const nlohmann::json& doc, const std::string& source,
                                std::vector<CampaignIssue> issues, Expansion expansion);

}  // namespace rheo::campaign_detail
