// How campaign issues are worded, located and ordered (campaign_diagnostics.hpp).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "campaign_diagnostics.hpp"
#include "rheo/campaign.hpp"

using namespace rheo;
using namespace rheo::campaign_detail;

TEST(CampaignDiagnostics, IssuesAreOneLinePerIssueNamingFileAndPlace) {
  const std::vector<CampaignIssue> issues{{"/seed", "expected integer"}, {"", "too many"}};
  EXPECT_EQ(format_issues("c.json", issues), "c.json: /seed: expected integer\nc.json: too many");
  EXPECT_EQ(CampaignError("c.json", issues).what(), format_issues("c.json", issues));
  EXPECT_EQ(format_issues("c.json", {}), "");
}

TEST(CampaignDiagnostics, LineAndColumnCountFromOne) {
  const std::string text = "{\n  \"a\": 1,\n}";
  EXPECT_EQ(line_and_column(text, 0), "1:1");
  EXPECT_EQ(line_and_column(text, 1), "1:2");
  EXPECT_EQ(line_and_column(text, 2), "2:1");
  EXPECT_EQ(line_and_column(text, 11), "2:10");
  EXPECT_EQ(line_and_column(text, 12), "3:1");
  EXPECT_EQ(line_and_column(text, 1000), "3:2");  // past the end: the end
}

TEST(CampaignDiagnostics, PointersSortTopDownWithNumericIndices) {
  EXPECT_TRUE(pointer_less("/states/2", "/states/10"));
  EXPECT_FALSE(pointer_less("/states/10", "/states/2"));
  EXPECT_TRUE(pointer_less("", "/name"));
  EXPECT_TRUE(pointer_less("/states/1", "/states/1/P"));
  EXPECT_TRUE(pointer_less("/grid", "/states"));
  EXPECT_FALSE(pointer_less("/states/1", "/states/1"));
}

TEST(CampaignDiagnostics, RepeatedIssuesAreReportedOnceInFileOrder) {
  const auto sorted = sorted_unique_issues({{"/states/10/P", "bad"},
                                            {"/run/max_steps", "low"},
                                            {"/states/2", "second"},
                                            {"/run/max_steps", "low"},
                                            {"/states/2", "first"}});
  ASSERT_EQ(sorted.size(), 4U);
  EXPECT_EQ(sorted[0].where, "/run/max_steps");
  EXPECT_EQ(sorted[1].message, "second");  // stable: same place keeps the order found
  EXPECT_EQ(sorted[2].message, "first");
  EXPECT_EQ(sorted[3].where, "/states/10/P");
}

TEST(CampaignDiagnostics, WholeNumbersPrintWithoutAFraction) {
  EXPECT_EQ(number_text(3000), "3000");
  EXPECT_EQ(number_text(-2), "-2");
  EXPECT_EQ(number_text(0.1), "0.1");
  EXPECT_EQ(number_text(1e20), "1e+20");
}
