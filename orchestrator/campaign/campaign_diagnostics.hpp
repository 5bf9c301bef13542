#pragma once
// How campaign issues are worded, located and ordered for CampaignError (not installed).
#include <cstddef>
#include <string>
#include <vector>

#include "rheo/campaign.hpp"

namespace rheo::campaign_detail {

/// CampaignError::what(): one "FILE: WHERE: MESSAGE" line per issue ("FILE: MESSAGE" when
/// WHERE is empty), joined by newlines.
std::string format_issues(const std::string& file, const std::vector<CampaignIssue>& issues);

/// "12:7" for the character at zero-based OFFSET of TEXT (lines and columns count from 1);
/// an OFFSET past the end names the end.
std::string line_and_column(const std::string& text, std::size_t offset);

/// Order of JSON pointers token by token, array indices numerically ("/states/2" before
/// "/states/10"), so that issues read top-down through the file; "" comes first.
bool pointer_less(const std::string& a, const std::string& b);

/// ISSUES with repeats removed (same where and message; the first is kept: states that
/// inherit one bad setting report it once), stably sorted by pointer_less of their where.
std::vector<CampaignIssue> sorted_unique_issues(std::vector<CampaignIssue> issues);

/// A number for a message: whole numbers without a fraction ("3000", not "3000.0"), others
/// as JSON (round-trip).
std::string number_text(double value);

}  // namespace rheo::campaign_detail
