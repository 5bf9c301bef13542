#include "campaign_diagnostics.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>

namespace rheo {
namespace campaign_detail {

std::string format_issues(const std::string& file, const std::vector<CampaignIssue>& issues) {
  std::string out;
  for (const auto& issue : issues) {
    if (!out.empty()) out += '\n';
    out += file + ": ";
    if (!issue.where.empty()) out += issue.where + ": ";
    out += issue.message;
  }
  return out;
}

std::string line_and_column(const std::string& text, std::size_t offset) {
  offset = std::min(offset, text.size());
  std::size_t line = 1;
  std::size_t line_start = 0;
  for (std::size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++line;
      line_start = i + 1;
    }
  }
  return std::to_string(line) + ":" + std::to_string(offset - line_start + 1);
}

bool pointer_less(const std::string& a, const std::string& b) {
  auto tokens = [](const std::string& pointer) {
    std::vector<std::string> out;
    std::size_t start = 1;
    while (start <= pointer.size() && !pointer.empty()) {
      const auto end = pointer.find('/', start);
      out.push_back(pointer.substr(start, end == std::string::npos ? end : end - start));
      if (end == std::string::npos) break;
      start = end + 1;
    }
    return out;
  };
  const auto ta = tokens(a);
  const auto tb = tokens(b);
  auto numeric = [](const std::string& t) {
    return !t.empty() && t.size() < 10 &&
           std::all_of(t.begin(), t.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
  };
  for (std::size_t i = 0; i < std::min(ta.size(), tb.size()); ++i) {
    if (ta[i] == tb[i]) continue;
    if (numeric(ta[i]) && numeric(tb[i])) return std::stol(ta[i]) < std::stol(tb[i]);
    return ta[i] < tb[i];
  }
  return ta.size() < tb.size();
}

std::vector<CampaignIssue> sorted_unique_issues(std::vector<CampaignIssue> issues) {
  std::vector<CampaignIssue> unique;
  for (auto& issue : issues) {
    const bool seen = std::any_of(unique.begin(), unique.end(), [&](const CampaignIssue& u) {
      return u.where == issue.where && u.message == issue.message;
    });
    if (!seen) unique.push_back(std::move(issue));
  }
  std::stable_sort(unique.begin(), unique.end(),
                   [](const auto& a, const auto& b) { return pointer_less(a.where, b.where); });
  return unique;
}

std::string number_text(double value) {
  if (std::abs(value) < 1e15 && value == std::floor(value)) {
    return std::to_string(static_cast<std::int64_t>(value));
  }
  return nlohmann::json(value).dump();
}

}  // namespace campaign_detail

CampaignError::CampaignError(std::string file, std::vector<CampaignIssue> issues)
    : std::runtime_error(campaign_detail::format_issues(file, issues)),
      file_(std::move(file)),
      issues_(std::move(issues)) {}

}  // namespace rheo
