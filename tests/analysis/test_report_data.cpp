// What the report reads (report_data.hpp), from a synthetic database.
#include <gtest/gtest.h>
#include <unistd.h>

#include "report_data.hpp"
#include "support/synthetic_db.hpp"
#include "synthetic.hpp"

namespace rheo::analysis_detail {
namespace {

namespace fs = std::filesystem;

class ReadReportData : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rheo_report_data_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    options_.db = dir_ / "synthetic.db";
    test::SyntheticCampaign c;
    c.states = {{1e-5, 1000, 0.10, 0.60, 0.35, 0.639, 0.30, 0.50},
                {1e-2, 300, 0.08, 0.70, 0.45, 0.620, 0.35, 0.55}};
    c.I_paper = test::log_spaced(2e-3, 5e-2, 4);
    test::build_synthetic_db(options_.db, c);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::unique_ptr<Store> open() const { return Store::open(options_.db, Store::Mode::read_only); }
  fs::path dir_;
  ReportOptions options_;
};

TEST_F(ReadReportData, TheOnlyCampaignItsJobsAndTheirCounts) {
  const ReportData d = read_report_data(*open(), options_);
  EXPECT_EQ(d.campaign, "synthetic");
  EXPECT_EQ(d.analysis.campaign, "synthetic");
  // Per state: 4 I x 3 realizations done, plus done + arrested + pending at I = 1e-4.
  EXPECT_EQ(d.runs.size(), 2u * (12 + 3));
  EXPECT_EQ(d.open_jobs, 2);
  EXPECT_EQ(d.status_counts.at("done"), 2 * 13);
  EXPECT_EQ(d.status_counts.at("arrested"), 2);
  EXPECT_EQ(d.status_counts.at("pending"), 2);
  int versioned = 0;
  for (const auto& [v, n] : d.analysis_versions) versioned += n;
  EXPECT_EQ(versioned, 2 * 14);  // every job with a result; pending ones have none
  for (std::size_t k = 1; k < d.runs.size(); ++k) EXPECT_LE(d.runs[k - 1].P, d.runs[k].P);
}

TEST_F(ReadReportData, AnUnknownCampaignIsBadInput) {
  options_.campaign = "nope";
  EXPECT_THROW(read_report_data(*open(), options_), std::invalid_argument);
}

TEST_F(ReadReportData, SeriesAreTheChosenJobsOrOnePerStateNearTheTarget) {
  const auto store = open();
  const ReportData d = read_report_data(*store, options_);
  std::vector<std::string> warnings;
  const auto chosen = read_series(*store, d, options_, warnings);
  ASSERT_EQ(chosen.size(), 2u);  // two states, max_series 4
  EXPECT_LT(chosen[0].run.P, chosen[1].run.P);
  for (const auto& s : chosen) {
    EXPECT_EQ(s.run.status, "done");
    EXPECT_FALSE(s.samples.empty());
  }
  EXPECT_TRUE(warnings.empty());

  options_.max_series = 1;
  EXPECT_EQ(read_series(*store, d, options_, warnings).size(), 1u);

  options_.series_jobs = {d.runs.back().job_id};
  const auto one = read_series(*store, d, options_, warnings);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].run.job_id, d.runs.back().job_id);

  options_.series_jobs = {"no-such-job"};
  EXPECT_THROW(read_series(*store, d, options_, warnings), std::invalid_argument);
}

TEST_F(ReadReportData, AJobIdThatIsNoFileNameIsLeftOutWithAWarning) {
  const auto store = open();
  ReportData d = read_report_data(*store, options_);
  RunRow hostile = d.runs.front();
  hostile.job_id = "../x\n!touch pwned";
  d.runs.push_back(hostile);
  options_.series_jobs = {hostile.job_id};
  std::vector<std::string> warnings;
  EXPECT_TRUE(read_series(*store, d, options_, warnings).empty());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("\"../x\\n!touch pwned\""), std::string::npos) << warnings[0];
}

TEST_F(ReadReportData, NoPlacementsNoTargets) {
  EXPECT_TRUE(read_targets(*open(), "synthetic").empty());
  EXPECT_TRUE(read_targets(*open(), "never synced").empty());
}

}  // namespace
}  // namespace rheo::analysis_detail
