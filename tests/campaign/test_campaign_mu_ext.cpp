// A state's mu_ext list or range turned into its values (campaign_mu_ext.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "campaign_mu_ext.hpp"

using nlohmann::json;
using rheo::CampaignIssue;
using rheo::campaign_detail::mu_ext_values;

namespace {

std::vector<double> values_of(const char* spec, std::vector<CampaignIssue>& issues) {
  return mu_ext_values(json::parse(spec), "/states/0/mu_ext", issues);
}

}  // namespace

TEST(MuExtValues, ListIsSortedWithNegativeZeroAsZero) {
  std::vector<CampaignIssue> issues;
  const auto values = values_of("[0.3, -0.0, 0.1]", issues);
  EXPECT_TRUE(issues.empty());
  ASSERT_EQ(values, (std::vector<double>{0.0, 0.1, 0.3}));
  EXPECT_FALSE(std::signbit(values[0]));
}

TEST(MuExtValues, LinearRangeKeepsItsEndsAndRoundsTheInnerValues) {
  std::vector<CampaignIssue> issues;
  EXPECT_EQ(values_of(R"({"from": 0.1, "to": 0.2, "count": 4})", issues),
            (std::vector<double>{0.1, 0.133333, 0.166667, 0.2}));
  EXPECT_TRUE(issues.empty());
}

TEST(MuExtValues, LogRangeSpacesGeometrically) {
  std::vector<CampaignIssue> issues;
  EXPECT_EQ(values_of(R"({"from": 0.01, "to": 1, "count": 3, "spacing": "log"})", issues),
            (std::vector<double>{0.01, 0.1, 1}));
  EXPECT_TRUE(issues.empty());
}

TEST(MuExtValues, RangesThatCannotBeSpacedAreReportedWhereTheyAreWrong) {
  struct Case {
    const char* spec;
    const char* where;
    const char* message;
  };
  const Case cases[] = {
      {R"({"from": 0.1, "to": 0.2, "count": 1})", "/states/0/mu_ext/count",
       "must be >= 2 when from (0.1) differs from to (0.2), found 1"},
      {R"({"from": 0.2, "to": 0.1, "count": 3})", "/states/0/mu_ext/to",
       "must be > from (0.2), found 0.1"},
      {R"({"from": 0, "to": 0.1, "count": 3, "spacing": "log"})", "/states/0/mu_ext/from",
       "must be > 0 for \"spacing\": \"log\", found 0"},
      {"[0.1, 0.2, 0.1]", "/states/0/mu_ext", "duplicate mu_ext value 0.1; expected unique values"},
      {R"({"from": 0.1, "to": 0.1000001, "count": 5})", "/states/0/mu_ext",
       "duplicate mu_ext value 0.1 after rounding to 6 significant digits; expected unique "
       "values"},
  };
  for (const auto& c : cases) {
    std::vector<CampaignIssue> issues;
    EXPECT_TRUE(values_of(c.spec, issues).empty()) << c.spec;
    ASSERT_EQ(issues.size(), 1U) << c.spec;
    EXPECT_EQ(issues[0].where, c.where) << c.spec;
    EXPECT_EQ(issues[0].message, c.message) << c.spec;
  }
}
