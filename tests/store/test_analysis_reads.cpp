// Tests of the Store's analysis reads (orchestrator/store/analysis_reads.cpp) on a synthetic
// database of two campaigns, one with a hostile name: bound parameters return its rows and
// only its rows, and text that looks like SQL matches nothing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <tuple>

#include "rheo/store.hpp"
#include "support/synthetic_db.hpp"

namespace rheo {
namespace {

namespace fs = std::filesystem;

// Quotes, an SQL statement, a comment and non-ASCII text: spliced into SQL it would break out
// of the literal (the job ids start with its first three bytes, "it'").
const std::string kHostileName = "it's'; DROP TABLE jobs; -- \xc3\xbc\xe2\x88\x9e \"x\"";

test::SyntheticCampaign hostile_campaign() {
  test::SyntheticCampaign c;
  c.name = kHostileName;
  c.states = {{1e-3, 1000, 0.1, 1.0, 0.5, 0.6, 0.3, 0.6},
              {1e-2, 2000, 0.11, 1.1, 0.5, 0.6, 0.3, 0.6}};
  c.I_paper = {1e-3, 3e-3, 1e-2};
  c.series_samples = 20;
  c.jamming = {{4.2, 3.0, 0.7}};
  return c;
}

test::SyntheticCampaign plain_campaign() {
  test::SyntheticCampaign c;
  c.name = "plain";
  c.states = {{5e-3, 500, 0.2, 1.0, 0.5, 0.6, 0.3, 0.6}};
  c.I_paper = {2e-3};
  c.unusable_point = false;
  c.series_samples = 5;
  return c;
}

class StoreAnalysisReadsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("rheo_analysis_reads_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    db_ = dir_ / "sweep.db";
    test::build_synthetic_db(db_, hostile_campaign());
    test::build_synthetic_db(db_, plain_campaign());
    store_ = Store::open(db_, Store::Mode::read_only);
  }
  void TearDown() override {
    store_.reset();
    fs::remove_all(dir_);
  }

  fs::path dir_, db_;
  std::unique_ptr<Store> store_;
};

TEST_F(StoreAnalysisReadsTest, CampaignNamesComeInCreationOrderAsStored) {
  EXPECT_EQ(store_->campaign_names(), (std::vector<std::string>{kHostileName, "plain"}));
}

TEST_F(StoreAnalysisReadsTest, RheologyPointsOfTheHostileNameAreItsOwn) {
  const auto points = store_->rheology_points(kHostileName);
  // Per state: three points of three done realizations, and the unusable one.
  ASSERT_EQ(points.size(), 8U);
  for (std::size_t k = 1; k < points.size(); ++k) {
    EXPECT_LE(std::tie(points[k - 1].P, points[k - 1].N, points[k - 1].mu_ext),
              std::tie(points[k].P, points[k].N, points[k].mu_ext));
  }
  const auto unusable = std::find_if(points.begin(), points.end(),
                                     [](const RheologyPointRow& p) { return !p.usable; });
  ASSERT_NE(unusable, points.end());
  EXPECT_EQ(std::count_if(points.begin(), points.end(),
                          [](const RheologyPointRow& p) { return !p.usable; }),
            2);
  EXPECT_EQ(unusable->n_realizations, 3);
  EXPECT_EQ(unusable->n_done, 1);
  EXPECT_EQ(unusable->n_arrested, 1);
  EXPECT_EQ(unusable->n_failed, 0);

  const RheologyPointRow& p = *std::find_if(points.begin(), points.end(), [](const auto& r) {
    return r.P == 1e-3 && r.I_paper && std::abs(*r.I_paper - 3e-3) < 1e-12;
  });
  EXPECT_EQ(p.N, 1000);
  EXPECT_TRUE(p.usable);
  EXPECT_EQ(p.n_done, 3);
  ASSERT_TRUE(p.I && p.mu && p.phi && p.Z && p.N1_P && p.N0_P && p.I_paper_err);
  EXPECT_NEAR(*p.I, 4 * 3e-3, 1e-12);                         // the standard convention
  EXPECT_NEAR(*p.mu, 0.1 + 1.0 * std::pow(3e-3, 0.5), 1e-9);  // the realizations' mean
  EXPECT_NEAR(*p.N1_P, 0.1 * 3e-3, 1e-12);
  EXPECT_NEAR(*p.N0_P, -0.2 * 3e-3, 1e-12);
}

TEST_F(StoreAnalysisReadsTest, AnotherCampaignAndTextThatLooksLikeSqlReadNothingOfIt) {
  const auto plain = store_->rheology_points("plain");
  ASSERT_EQ(plain.size(), 1U);
  EXPECT_EQ(plain[0].P, 5e-3);
  for (const std::string& name :
       {std::string("nope"), std::string("' OR '1'='1"), std::string("it"),
        std::string("plain' OR campaign <> '"), kHostileName + " "}) {
    EXPECT_TRUE(store_->rheology_points(name).empty()) << name;
    EXPECT_TRUE(store_->campaign_runs(name).empty()) << name;
    EXPECT_TRUE(store_->jamming_rows(name).empty()) << name;
    EXPECT_TRUE(store_->point_variances(name, {"Z"}).empty()) << name;
  }
  sqlite3_stmt* stmt = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(store_->handle(), "SELECT count(*) FROM jobs", -1, &stmt, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int64(stmt, 0), 28 + 3);  // every job is still there
  sqlite3_finalize(stmt);
}

TEST_F(StoreAnalysisReadsTest, PointVariancesAverageTheDoneRunsOfEachObservableAsked) {
  const auto rows = store_->point_variances(kHostileName, {"pressure", "Z", "pressure"});
  ASSERT_EQ(rows.size(), 8U);  // the unusable point has one done run
  const test::SyntheticCampaign c = hostile_campaign();
  const auto& table = paper_scaling_exponents();
  const auto pressure = *std::find_if(table.begin(), table.end(), [](const ScalingExponents& e) {
    return e.property == "pressure";
  });
  const auto Z = *std::find_if(table.begin(), table.end(),
                               [](const ScalingExponents& e) { return e.property == "Z"; });
  for (const PointVarianceRow& r : rows) {
    ASSERT_EQ(r.mean_variance.size(), 3U);
    ASSERT_TRUE(r.I_paper && r.I && r.mean_variance[0] && r.mean_variance[1]);
    EXPECT_NEAR(*r.I, 4 * *r.I_paper, 1e-12);
    EXPECT_DOUBLE_EQ(*r.mean_variance[0], test::synthetic_delta(c, pressure, r.P, r.N, *r.I_paper));
    EXPECT_DOUBLE_EQ(*r.mean_variance[1], test::synthetic_delta(c, Z, r.P, r.N, *r.I_paper));
    EXPECT_EQ(r.mean_variance[2], r.mean_variance[0]);
  }
}

TEST_F(StoreAnalysisReadsTest, PointVariancesRefuseAnObservableNotInTheList) {
  for (const std::string& bad :
       {std::string("pressure_var"), std::string("Z\") FROM jobs; --"), std::string("")}) {
    try {
      (void)store_->point_variances(kHostileName, {"Z", bad});
      ADD_FAILURE() << "no error for " << bad;
    } catch (const StoreError& e) {
      EXPECT_NE(std::string(e.what()).find("'" + bad + "' is not an observable"), std::string::npos)
          << e.what();
    }
  }
}

TEST_F(StoreAnalysisReadsTest, JammingRowsAreTheIsotropicJobsOfEachState) {
  const auto rows = store_->jamming_rows(kHostileName);
  ASSERT_EQ(rows.size(), 1U);  // only the first state has a jamming reference
  EXPECT_EQ(rows[0].P, 1e-3);
  EXPECT_EQ(rows[0].N, 1000);
  EXPECT_EQ(rows[0].n_realizations, 4);
  EXPECT_EQ(rows[0].n_jammed, 3);
  EXPECT_EQ(rows[0].n_failed, 1);
  ASSERT_TRUE(rows[0].Z_J && rows[0].Z_J_err && rows[0].phi_J && rows[0].phi_J_err);
  EXPECT_NEAR(*rows[0].Z_J, 4.2, 1e-12);
  EXPECT_NEAR(*rows[0].phi_J, 0.64, 1e-12);
  EXPECT_NEAR(*rows[0].Z_J_err, 0.02 / std::sqrt(3.0), 1e-12);
  EXPECT_TRUE(store_->jamming_rows("plain").empty());
}

TEST_F(StoreAnalysisReadsTest, CampaignRunsAreTheLinkedJobsInPointOrder) {
  const auto runs = store_->campaign_runs(kHostileName);
  // Per state 3 x 3 done jobs and 3 of the unusable point; 4 isotropic jobs of state 0.
  ASSERT_EQ(runs.size(), 2U * 12U + 4U);
  std::set<std::string> ids;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const CampaignRunRow& r = runs[k];
    ids.insert(r.job_id);
    EXPECT_EQ(r.job_id.rfind("it'", 0), 0U) << r.job_id;
    if (k > 0) {
      const CampaignRunRow& q = runs[k - 1];
      EXPECT_LE(std::tie(q.P, q.N, q.mu_ext, q.realization, q.job_id),
                std::tie(r.P, r.N, r.mu_ext, r.realization, r.job_id));
    }
    if (r.status == JobStatus::pending) {
      EXPECT_FALSE(r.converged);
      EXPECT_FALSE(r.analysis_version);
      EXPECT_FALSE(r.I);
    } else if (r.status == JobStatus::done || r.status == JobStatus::arrested) {
      EXPECT_EQ(r.converged, true) << r.job_id;
      EXPECT_EQ(r.analysis_version, 1) << r.job_id;
    }
    EXPECT_TRUE(r.kind == JobKind::shear || r.kind == JobKind::isotropic);
    if (r.kind == JobKind::shear && r.status == JobStatus::done) {
      ASSERT_TRUE(r.I && r.I_paper);
      EXPECT_NEAR(*r.I, 4 * *r.I_paper, 1e-15);
    }
  }
  EXPECT_EQ(ids.size(), runs.size());
  EXPECT_EQ(std::count_if(runs.begin(), runs.end(),
                          [](const CampaignRunRow& r) { return r.kind == JobKind::isotropic; }),
            4);
  EXPECT_EQ(std::count_if(runs.begin(), runs.end(),
                          [](const CampaignRunRow& r) { return r.status == JobStatus::failed; }),
            1);
  EXPECT_EQ(store_->campaign_runs("plain").size(), 3U);
}

TEST_F(StoreAnalysisReadsTest, JobSamplesOfAHostileJobIdAreItsSeriesInStepOrder) {
  const auto runs = store_->campaign_runs(kHostileName);
  const auto done = std::find_if(runs.begin(), runs.end(), [](const CampaignRunRow& r) {
    return r.kind == JobKind::shear && r.status == JobStatus::done;
  });
  ASSERT_NE(done, runs.end());
  const auto samples = store_->job_samples(done->job_id);
  ASSERT_EQ(samples.size(), 20U);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    EXPECT_DOUBLE_EQ(samples[k].time, 0.5 * static_cast<double>(k));
    EXPECT_DOUBLE_EQ(samples[k].phi, samples[0].phi);
    EXPECT_NEAR(samples[k].I_paper, *done->I_paper * (1 + 0.1 * std::sin(static_cast<double>(k))),
                1e-12);
    EXPECT_FALSE(std::isnan(samples[k].mu));
    EXPECT_FALSE(std::isnan(samples[k].Z));
  }
  EXPECT_NEAR(samples[0].I, 4 * samples[0].I_paper, 1e-15);
  EXPECT_TRUE(store_->job_samples(done->job_id + "' OR '1'='1").empty());
  EXPECT_TRUE(store_->job_samples("nope").empty());
  EXPECT_EQ(store_->job_samples("plaj0").size(), 5U);
}

}  // namespace
}  // namespace rheo
