#pragma once
// A state's "mu_ext" as written (a list, or a range {from, to, count, spacing}) turned into its
// values (not installed).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rheo/campaign.hpp"

namespace rheo::campaign_detail {

/// Significant digits the inner values of a mu_ext range are rounded to (the ends are kept
/// exactly as written).
inline constexpr int kMuExtRangeDigits = 6;

/// The values of SPEC (schema-valid: a list of numbers, or a range object), ascending, -0
/// written as 0. A range spaces COUNT values linearly, or geometrically for "spacing": "log".
/// A range that cannot be spaced (count 1 with from != to, to <= from, log from <= 0) or values
/// that repeat (after rounding, for a range) add one issue at WHERE (the mu_ext's pointer) or
/// below it to ISSUES and give no values.
std::vector<double> mu_ext_values(const nlohmann::json& spec, const std::string& where,
                                  std::vector<CampaignIssue>& issues);

}  // namespace rheo::campaign_detail
