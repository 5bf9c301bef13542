// The layering of a state's settings and the blame of values out of order (campaign_layers.hpp).
#include <gtest/gtest.h>

#include <vector>

#include "campaign_layers.hpp"
#include "rheo/job_spec.hpp"

using nlohmann::json;
using namespace rheo;
using namespace rheo::campaign_detail;

TEST(CampaignLayers, LaterLayersWinAndRecordWhereEachValueWasSet) {
  const json campaign = json::parse(R"({"run": {"max_steps": 1000, "min_steps": 10},
                                        "mpi_ranks": 2})");
  const json state = json::parse(R"({"run": {"max_steps": 5e3}, "protocol": {"d_min": 0.8}})");
  const LayeredSettings settings =
      layered_settings({layer_of(campaign, ""), layer_of(state, "/states/3")});
  EXPECT_EQ(settings.run["max_steps"], 5000);
  EXPECT_TRUE(settings.run["max_steps"].is_number_integer());  // 5e3 as written: integral
  EXPECT_EQ(settings.run["min_steps"], 10);
  EXPECT_EQ(settings.protocol["d_min"], 0.8);
  EXPECT_EQ(settings.protocol["d_max"], to_json(ProtocolParams{})["d_max"]);
  EXPECT_EQ(settings.mpi_ranks, 2);
  EXPECT_EQ(settings.origins.at("run/max_steps").where, "/states/3/run/max_steps");
  EXPECT_EQ(settings.origins.at("run/max_steps").layer, 1);
  EXPECT_EQ(settings.origins.at("run/min_steps").where, "/run/min_steps");
  EXPECT_EQ(settings.origins.count("protocol/d_max"), 0U);
}

TEST(CampaignLayers, OverrideRulesMatchTheirPressuresAndSizes) {
  const json doc = json::parse(R"({"overrides": [
      {"where": {"P": [1e-3, 1e-2]}, "run": {"max_steps": 10}},
      {"where": {"N": 300}, "mpi_ranks": 4}]})");
  const auto rules = override_rules(doc);
  ASSERT_EQ(rules.size(), 2U);
  EXPECT_EQ(rules[0].layer.where, "/overrides/0");
  EXPECT_TRUE(rules[0].matches(1e-2, 5000));
  EXPECT_FALSE(rules[0].matches(1e-4, 5000));
  EXPECT_TRUE(rules[1].matches(1e-4, 300));
  EXPECT_FALSE(rules[1].matches(1e-4, 301));
  EXPECT_EQ(rules[1].layer.mpi_ranks, 4);
  EXPECT_TRUE(override_rules(json::object()).empty());
}

TEST(CampaignLayers, OrderIssueBlamesTheMoreSpecificSetting) {
  const json campaign = json::parse(R"({"run": {"min_steps": 500}})");
  const json state = json::parse(R"({"run": {"max_steps": 100}})");
  const LayeredSettings settings =
      layered_settings({layer_of(campaign, ""), layer_of(state, "/states/0")});
  const auto issue =
      order_issue(settings, settings.run, "/states/0", "run/min_steps", "run/max_steps");
  ASSERT_TRUE(issue.has_value());
  EXPECT_EQ(issue->where, "/states/0/run/max_steps");
  EXPECT_EQ(issue->message, "must be >= min_steps (500, set at /run/min_steps), found 100");

  const LayeredSettings flipped =
      layered_settings({layer_of(state, ""), layer_of(campaign, "/states/0")});
  const auto low = order_issue(flipped, flipped.run, "/states/0", "run/min_steps", "run/max_steps");
  ASSERT_TRUE(low.has_value());
  EXPECT_EQ(low->where, "/states/0/run/min_steps");
  EXPECT_EQ(low->message, "must be <= max_steps (100, set at /run/max_steps), found 500");

  const LayeredSettings defaults = layered_settings({});
  EXPECT_FALSE(order_issue(defaults, defaults.run, "/states/0", "run/min_steps", "run/max_steps"));
}
