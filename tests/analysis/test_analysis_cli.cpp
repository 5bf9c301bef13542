// `rheosweep fit` and `rheosweep report` end to end on a synthetic database: exit codes,
// what they print, and what `fit` stores.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>

#include "rheo/store.hpp"
#include "support/synthetic_db.hpp"
#include "synthetic.hpp"

namespace rheo {
namespace {

namespace fs = std::filesystem;

struct CliRun {
  int rc = -1;
  std::string out;
};

CliRun rheosweep(const std::string& args) {
  const std::string cmd = std::string(RHEOSWEEP_EXE) + " " + args + " 2>&1";
  CliRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int status = ::pclose(p);
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class AnalysisCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rheo_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    test::SyntheticCampaign c;
    c.states = {{1e-5, 1000, 0.10, 0.6, 0.35, 0.639, 0.3, 0.5},
                {1e-4, 1000, 0.10, 0.6, 0.35, 0.639, 0.3, 0.5}};
    c.I_paper = test::log_spaced(7e-3, 5e-2, 6);
    c.series_samples = 5;
    db_ = dir_ / "s.db";
    test::build_synthetic_db(db_, c);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  long long count(const std::string& sql) {
    auto store = Store::open(db_, Store::Mode::read_only);
    return store->query(sql).rows.at(0).at(0).get<long long>();
  }
  fs::path dir_, db_;
};

TEST_F(AnalysisCli, FitPrintsAndStoresBothVariants) {
  const CliRun r = rheosweep("fit --db " + db_.string());
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("I = I_paper (paper convention)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("per-state mu_c: chi2"), std::string::npos) << r.out;
  EXPECT_EQ(count("SELECT count(*) FROM fits"), 6);  // 2 variants x (2 states + pooled)
  EXPECT_EQ(count("SELECT count(*) FROM fits WHERE ok_mu = 1 AND abs(mu_c - 0.1) < 1e-6"), 6);
  EXPECT_EQ(count("SELECT count(*) FROM fluctuation_fits"), 8);
  const CliRun again = rheosweep("fit --db " + db_.string() + " --alpha-mu 0.35 --split-I 0.02");
  ASSERT_EQ(again.rc, 0) << again.out;
  EXPECT_EQ(count("SELECT count(*) FROM fits"), 6);
  EXPECT_EQ(count("SELECT count(*) FROM fluctuation_fits"), 24);
}

TEST_F(AnalysisCli, NoStoreOnlyPrints) {
  const CliRun r = rheosweep("fit --db " + db_.string() + " --no-store --format csv");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_EQ(r.out.rfind("P,N,pooled,", 0), 0u) << r.out;
  EXPECT_EQ(count("SELECT count(*) FROM fits"), 0);
}

TEST_F(AnalysisCli, ReportPrintsTheIndexPath) {
  const fs::path out = dir_ / "rep";
  const CliRun r = rheosweep("report --db " + db_.string() + " --out " + out.string());
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find((out / "index.html").string()), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(2 jobs still open)"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(out / "index.html"));
  EXPECT_TRUE(fs::exists(out / "fits.csv"));
}

TEST_F(AnalysisCli, BadInputExitsTwo) {
  EXPECT_EQ(rheosweep("fit --db " + db_.string() + " --I-convention bogus").rc, 2);
  EXPECT_EQ(rheosweep("fit --db " + db_.string() + " --I-min 0.1 --I-max 0.01").rc, 2);
  EXPECT_EQ(rheosweep("report --db " + db_.string()).rc, 2);  // --out missing
  EXPECT_EQ(rheosweep("report --db " + db_.string() + " --out x --campaign nope").rc, 2);
  EXPECT_EQ(rheosweep("fit --db " + (dir_ / "none.db").string()).rc, 1);
  {
    auto store = Store::open(db_, Store::Mode::read_write);
    test::exec_sql(store->handle(),
                   "INSERT INTO campaigns (name, source, hash, created_at, updated_at) VALUES "
                   "('second', '{}', '1', 'then', 'then')");
  }
  const CliRun r = rheosweep("report --db " + db_.string() + " --out " + (dir_ / "r2").string());
  EXPECT_EQ(r.rc, 2) << r.out;
  EXPECT_NE(r.out.find("--campaign"), std::string::npos) << r.out;
  // One CSV/JSON document per call: several campaigns need --campaign; the table lists each.
  EXPECT_EQ(rheosweep("fit --no-store --format json --db " + db_.string()).rc, 2);
  EXPECT_EQ(rheosweep("fit --no-store --format json --campaign synthetic --db " + db_.string()).rc,
            0);
  const CliRun table = rheosweep("fit --no-store --db " + db_.string());
  EXPECT_EQ(table.rc, 0) << table.out;
  EXPECT_NE(table.out.find("campaign \"second\""), std::string::npos) << table.out;
}

}  // namespace
}  // namespace rheo
