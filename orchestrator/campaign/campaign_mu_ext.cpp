#include "campaign_mu_ext.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "campaign_diagnostics.hpp"

namespace rheo::campaign_detail {
namespace {

double round_significant(double value, int digits) {
  char text[40];
  std::snprintf(text, sizeof text, "%.*g", digits, value);
  return std::strtod(text, nullptr);
}

}  // namespace

std::vector<double> mu_ext_values(const nlohmann::json& spec, const std::string& where,
                                  std::vector<CampaignIssue>& issues) {
  std::vector<double> values;
  if (spec.is_array()) {
    for (const auto& v : spec) values.push_back(v.get<double>() == 0.0 ? 0.0 : v.get<double>());
  } else {
    const double from = spec.at("from").get<double>();
    const double to = spec.at("to").get<double>();
    const int count = spec.at("count").get<int>();
    const bool log = spec.value("spacing", std::string("linear")) == "log";
    if (count == 1 && from != to) {
      issues.push_back({where + "/count", "must be >= 2 when from (" + number_text(from) +
                                              ") differs from to (" + number_text(to) +
                                              "), found 1"});
      return {};
    }
    if (count > 1 && to <= from) {
      issues.push_back(
          {where + "/to", "must be > from (" + number_text(from) + "), found " + number_text(to)});
      return {};
    }
    if (log && from <= 0) {
      issues.push_back(
          {where + "/from", "must be > 0 for \"spacing\": \"log\", found " + number_text(from)});
      return {};
    }
    for (int i = 0; i < count; ++i) {
      const double t = count == 1 ? 0.0 : static_cast<double>(i) / (count - 1);
      double v = log ? from * std::pow(to / from, t) : from + (to - from) * t;
      if (i == 0)
        v = from;
      else if (i == count - 1)
        v = to;
      else
        v = round_significant(v, kMuExtRangeDigits);
      values.push_back(v);
    }
  }
  std::vector<double> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  if (auto dup = std::adjacent_find(sorted.begin(), sorted.end()); dup != sorted.end()) {
    issues.push_back(
        {where, "duplicate mu_ext value " + number_text(*dup) +
                    (spec.is_array() ? "" : " after rounding to 6 significant digits") +
                    "; expected unique values"});
    return {};
  }
  return sorted;
}

}  // namespace rheo::campaign_detail
