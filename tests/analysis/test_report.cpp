// The report and the stored fits, from a synthetic database with known parameters.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "rheo/analysis_db.hpp"
#include "rheo/report.hpp"
#include "support/synthetic_db.hpp"
#include "synthetic.hpp"

namespace rheo {
namespace {

namespace fs = std::filesystem;

// Truth in the paper's I convention. Two low-pressure states share (mu_c, A, alpha) so the
// pooled agreement test must say they agree; the high-pressure state differs.
const test::SyntheticState kA{1e-5, 1000, 0.10, 0.60, 0.35, 0.639, 0.30, 0.50};
const test::SyntheticState kB{1e-4, 3000, 0.10, 0.60, 0.35, 0.639, 0.30, 0.50};
const test::SyntheticState kC{1e-2, 1000, 0.08, 0.70, 0.45, 0.620, 0.35, 0.55};

// Z_J, A_Z, alpha_Z, phi_J of states A and C.
const test::SyntheticJamming kJamA{6.05, -1.2, 0.30, 0.638};
const test::SyntheticJamming kJamC{6.90, -1.8, 0.40, 0.660};

test::SyntheticCampaign campaign() {
  test::SyntheticCampaign c;
  c.states = {kA, kB, kC};
  c.I_paper = test::log_spaced(7e-3, 5e-2, 7);
  // Points outside the fit window, for the fluctuation fits and the figures.
  for (double I : {5e-4, 1e-3, 2e-3, 1e-1}) c.I_paper.push_back(I);
  // Jamming references (isotropic jobs) for A and C; B has none.
  c.jamming = {kJamA, {}, kJamC};
  return c;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
};

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char ch = line[i];
    if (quoted) {
      if (ch == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cell += '"';
        ++i;
      } else if (ch == '"') {
        quoted = false;
      } else {
        cell += ch;
      }
    } else if (ch == '"') {
      quoted = true;
    } else if (ch == ',') {
      out.push_back(cell);
      cell.clear();
    } else {
      cell += ch;
    }
  }
  out.push_back(cell);
  return out;
}

Csv read_csv(const fs::path& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  Csv csv;
  std::string line;
  std::getline(in, line);
  csv.header = split_csv_line(line);
  while (std::getline(in, line)) {
    const auto cells = split_csv_line(line);
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < cells.size() && k < csv.header.size(); ++k)
      row[csv.header[k]] = cells[k];
    csv.rows.push_back(row);
  }
  return csv;
}

double d(const std::map<std::string, std::string>& row, const std::string& col) {
  const auto it = row.find(col);
  if (it == row.end() || it->second.empty()) return NAN;
  return std::stod(it->second);
}

class ReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rheo_report_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    db_ = dir_ / "synthetic.db";
    test::build_synthetic_db(db_, campaign());
  }
  void TearDown() override {
    if (std::getenv("RHEO_KEEP_TEST_DIRS")) {
      std::cout << "kept " << dir_.string() << '\n';
    } else if (!HasFailure()) {
      fs::remove_all(dir_);
    }
  }
  fs::path dir_, db_;
};

const test::SyntheticState& truth_of(double P) {
  if (std::abs(P - kA.P) < 1e-12) return kA;
  if (std::abs(P - kB.P) < 1e-10) return kB;
  return kC;
}

TEST_F(ReportTest, TablesCarryTheKnownFitParameters) {
  ReportOptions o;
  o.db = db_;
  o.out = dir_ / "report";
  o.analysis.fluctuations.split_I = 5e-3;
  const ReportSummary s = write_report(o);
  EXPECT_EQ(s.campaign, "synthetic");
  EXPECT_EQ(s.open_jobs, 3);  // one pending job per state
  EXPECT_TRUE(fs::exists(s.index));

  const Csv fits = read_csv(o.out / "fits.csv");
  int free_states = 0, fixed_states = 0;
  for (const auto& row : fits.rows) {
    if (row.at("pooled") == "1") continue;
    const auto& t = truth_of(d(row, "P"));
    ASSERT_FALSE(row.at("mu_c").empty()) << row.at("message");
    EXPECT_NEAR(d(row, "phi_c"), t.phi_c, 1e-6);
    EXPECT_NEAR(d(row, "A_phi"), t.A_phi, 1e-5);
    EXPECT_NEAR(d(row, "alpha_phi"), t.alpha_phi, 1e-5);
    EXPECT_EQ(row.at("n_points"), "7");
    if (row.at("variant") == "free") {
      ++free_states;
      EXPECT_NEAR(d(row, "mu_c"), t.mu_c, 1e-6);
      EXPECT_NEAR(d(row, "A_mu"), t.A_mu, 1e-5);
      EXPECT_NEAR(d(row, "alpha_mu"), t.alpha_mu, 1e-5);
      EXPECT_GT(d(row, "R2_mu"), 0.999999);
      EXPECT_GT(d(row, "mu_c_err"), 0);
    } else {
      ++fixed_states;
      EXPECT_DOUBLE_EQ(d(row, "alpha_mu"), 0.35);
      if (t.alpha_mu == 0.35) {
        EXPECT_NEAR(d(row, "mu_c"), t.mu_c, 1e-6);
        EXPECT_NEAR(d(row, "A_mu"), t.A_mu, 1e-5);
      }
    }
  }
  EXPECT_EQ(free_states, 3);
  EXPECT_EQ(fixed_states, 3);

  // The two low-pressure states are identical: their parameters agree.
  const Csv agreement = read_csv(o.out / "fit_agreement.csv");
  bool saw_mu_c = false;
  for (const auto& row : agreement.rows) {
    if (row.at("variant") != "free" || row.at("parameter") != "mu_c") continue;
    saw_mu_c = true;
    EXPECT_EQ(row.at("n_states"), "2");
    EXPECT_NEAR(d(row, "mean"), 0.10, 1e-6);
    EXPECT_EQ(row.at("agree"), "1");
  }
  EXPECT_TRUE(saw_mu_c);

  // Fluctuation exponents: d is the paper's d (how the data were made), e = d (c - 1/2) - b,
  // over the whole range and both halves.
  const Csv fl = read_csv(o.out / "fluctuation_exponents.csv");
  EXPECT_EQ(fl.rows.size(), 3 * paper_scaling_exponents().size());
  for (const auto& row : fl.rows) {
    const ScalingExponents* ex = nullptr;
    for (const auto& e : paper_scaling_exponents())
      if (e.property == row.at("property")) ex = &e;
    ASSERT_NE(ex, nullptr) << row.at("property");
    EXPECT_NEAR(d(row, "d"), ex->paper_d, 1e-6) << ex->property << " " << row.at("range");
    EXPECT_NEAR(d(row, "e"), ex->paper_d * (ex->c - 0.5) - ex->b, 1e-6) << ex->property;
    EXPECT_NEAR(d(row, "log10_K"), -2.0, 1e-6);
    if (row.at("range") == "all") {
      EXPECT_NEAR(d(row, "paper_d"), ex->paper_d, 1e-12);
      EXPECT_EQ(row.at("n_points"), "33");  // 11 usable points x 3 states
    }
  }

  // Per-point values: the realization mean of the synthetic values.
  const Csv points = read_csv(o.out / "points.csv");
  EXPECT_EQ(points.rows.size(), 3u * 12u);
  for (const auto& row : points.rows) {
    const auto& t = truth_of(d(row, "P"));
    const double I = d(row, "I_paper");
    EXPECT_NEAR(d(row, "I"), 4 * I, 1e-11 * I);
    EXPECT_EQ(row.at("I_fit"), row.at("I_paper"));  // the paper convention by default
    if (row.at("usable") == "0") continue;          // one realization done: offset by -eps
    EXPECT_NEAR(d(row, "mu"), t.mu_c + t.A_mu * std::pow(I, t.alpha_mu), 1e-10);
    EXPECT_NEAR(d(row, "mu_err"), 2e-3 / std::sqrt(3.0), 1e-10);  // realization scatter
  }
  const Csv jobs = read_csv(o.out / "jobs.csv");
  EXPECT_EQ(jobs.rows.size(), 3u * (11u * 3u + 3u) + 2u * 4u);  // + isotropic jobs of A and C
  EXPECT_EQ(jobs.rows[0].at("analysis_version"), "1");
}

TEST_F(ReportTest, JammingReferenceAndZhatFitsCarryTheKnownValues) {
  ReportOptions o;
  o.db = db_;
  o.out = dir_ / "report";
  (void)write_report(o);
  // Z_J: the mean of the three jammed realizations; its error their spread / sqrt(3). The
  // failed isotropic job is counted, not averaged. The isotropic jobs are no points.
  const Csv jam = read_csv(o.out / "jamming.csv");
  ASSERT_EQ(jam.rows.size(), 2u);
  for (const auto& row : jam.rows) {
    const auto& truth = d(row, "P") < 1e-3 ? kJamA : kJamC;
    EXPECT_NEAR(d(row, "Z_J"), truth.Z_J, 1e-12);
    EXPECT_NEAR(d(row, "Z_J_err"), truth.dZ_J / std::sqrt(3.0), 1e-12);
    EXPECT_NEAR(d(row, "phi_J"), truth.phi_J, 1e-12);
    EXPECT_NEAR(d(row, "phi_J_err"), truth.dphi_J / std::sqrt(3.0), 1e-12);
    EXPECT_EQ(row.at("n_realizations"), "4");
    EXPECT_EQ(row.at("n_jammed"), "3");
    EXPECT_EQ(row.at("n_failed"), "1");
  }
  EXPECT_EQ(read_csv(o.out / "points.csv").rows.size(), 3u * 12u);
  // Z - Z_J = A_Z (P^-1/2 I)^alpha_Z is recovered per state with a reference; B has none.
  const Csv zhat = read_csv(o.out / "zhat_fits.csv");
  ASSERT_EQ(zhat.rows.size(), 3u);
  int fitted = 0;
  for (const auto& row : zhat.rows) {
    if (std::abs(d(row, "P") - kB.P) < 1e-10) {
      EXPECT_TRUE(row.at("A_Z").empty());
      EXPECT_NE(row.at("message").find("no jamming reference"), std::string::npos);
      continue;
    }
    ++fitted;
    const auto& truth = d(row, "P") < 1e-3 ? kJamA : kJamC;
    EXPECT_NEAR(d(row, "A_Z"), truth.A_Z, 1e-6);
    EXPECT_NEAR(d(row, "alpha_Z"), truth.alpha_Z, 1e-6);
    EXPECT_EQ(row.at("n_points"), "11");
    EXPECT_GT(d(row, "A_Z_err"), 0);  // includes the shift for Z_J +- Z_J_err
    EXPECT_GT(d(row, "R2"), 0.999999);
    const double P = d(row, "P");
    EXPECT_NEAR(d(row, "x_min"), 5e-4 / std::sqrt(P), 1e-9 / std::sqrt(P));
  }
  EXPECT_EQ(fitted, 2);
  for (const char* name : {"Zhat", "Z_I"}) {
    EXPECT_TRUE(fs::exists(o.out / (std::string(name) + ".gp"))) << name;
    EXPECT_GT(fs::file_size(o.out / (std::string(name) + ".dat")), 100u) << name;
  }
  std::ifstream html(o.out / "index.html");
  std::stringstream page;
  page << html.rdbuf();
  EXPECT_NE(page.str().find("id=\"data-jamming\""), std::string::npos);
  EXPECT_NE(page.str().find("id=\"fig-Zhat\""), std::string::npos);
  // Stored: the zhat_fits view, beside the other fits.
  {
    auto ro = Store::open(db_, Store::Mode::read_only);
    const auto a = analyse_campaign(*ro, "synthetic", AnalysisOptions{});
    auto rw = Store::open(db_, Store::Mode::read_write);
    store_analysis(*rw, a, "2026-01-01T00:00:00.000Z");
  }
  auto ro = Store::open(db_, Store::Mode::read_only);
  const auto rows =
      ro->query("SELECT P, Z_J, A_Z, alpha_Z, ok FROM zhat_fits WHERE ok = 1 ORDER BY P");
  ASSERT_EQ(rows.rows.size(), 2u);
  EXPECT_NEAR(rows.rows[0][2].get<double>(), kJamA.A_Z, 1e-6);
  EXPECT_NEAR(rows.rows[1][3].get<double>(), kJamC.alpha_Z, 1e-6);
  EXPECT_EQ(ro->query("SELECT count(*) FROM points WHERE mu_ext = 0").rows[0][0].get<int>(), 0);
}

TEST_F(ReportTest, StandardConventionMovesTheWindowAndA) {
  AnalysisOptions o;
  o.convention = IConvention::standard;  // I = 4 I_paper: 4 points in 6e-3 < I < 6e-2
  auto store = Store::open(db_, Store::Mode::read_only);
  const auto a = analyse_campaign(*store, "synthetic", o);
  ASSERT_EQ(a.free_fits.size(), 4u);
  for (const auto& f : a.free_fits) {
    if (f.pooled) continue;
    const auto& t = truth_of(f.P);
    EXPECT_EQ(f.n_points, 4);
    ASSERT_TRUE(f.mu.ok) << f.mu.message;
    // mu_c and alpha do not depend on the convention; A_standard = A_paper / 4^alpha.
    EXPECT_NEAR(f.mu.c, t.mu_c, 1e-6);
    EXPECT_NEAR(f.mu.alpha, t.alpha_mu, 1e-5);
    EXPECT_NEAR(f.mu.A, t.A_mu / std::pow(4.0, t.alpha_mu), 1e-5);
  }
}

TEST_F(ReportTest, StoredFitsAreInTheFitsView) {
  {
    auto ro = Store::open(db_, Store::Mode::read_only);
    const auto a = analyse_campaign(*ro, "synthetic", AnalysisOptions{});
    auto rw = Store::open(db_, Store::Mode::read_write);
    store_analysis(*rw, a, "2026-01-01T00:00:00.000Z");
    store_analysis(*rw, a, "2026-01-02T00:00:00.000Z");  // replaces, does not add
  }
  auto ro = Store::open(db_, Store::Mode::read_only);
  const auto rows = ro->query(
      "SELECT P, N, mu_c, A_mu, alpha_mu, I_convention, fitted_at FROM fits WHERE variant = "
      "'free' AND pooled = 0 ORDER BY P");
  ASSERT_EQ(rows.rows.size(), 3u);
  for (const auto& r : rows.rows) {
    const auto& t = truth_of(r[0].get<double>());
    EXPECT_NEAR(r[2].get<double>(), t.mu_c, 1e-6);
    EXPECT_NEAR(r[3].get<double>(), t.A_mu, 1e-5);
    EXPECT_NEAR(r[4].get<double>(), t.alpha_mu, 1e-5);
    EXPECT_EQ(r[5].get<std::string>(), "paper");
    EXPECT_EQ(r[6].get<std::string>(), "2026-01-02T00:00:00.000Z");
  }
  EXPECT_EQ(ro->query("SELECT count(*) FROM fits").rows[0][0].get<int>(), 8);  // 2 x (3 + pooled)
  EXPECT_EQ(ro->query("SELECT count(*) FROM fluctuation_fits WHERE ok = 1").rows[0][0].get<int>(),
            8);
  const auto agree = ro->query(
      "SELECT agree, n_states FROM fit_agreement WHERE variant = 'free' AND parameter = 'mu_c'");
  ASSERT_EQ(agree.rows.size(), 1u);
  EXPECT_EQ(agree.rows[0][0].get<int>(), 1);
  EXPECT_EQ(agree.rows[0][1].get<int>(), 2);
  // A read-only store cannot write them.
  const auto a = analyse_campaign(*ro, "synthetic", AnalysisOptions{});
  EXPECT_THROW(store_analysis(*ro, a, "x"), StoreError);
}

TEST_F(ReportTest, UnknownCampaignAndSeriesAreBadInput) {
  ReportOptions o;
  o.db = db_;
  o.out = dir_ / "r";
  o.campaign = "nope";
  EXPECT_THROW(write_report(o), std::invalid_argument);
  o.campaign.reset();
  o.series_jobs = {"no-such-job"};
  EXPECT_THROW(write_report(o), std::invalid_argument);
  o.db = dir_ / "missing.db";
  EXPECT_THROW(write_report(o), StoreError);
}

}  // namespace
}  // namespace rheo

namespace rheo {
namespace {

TEST_F(ReportTest, CampaignWithNothingRunYetStillGivesAPage) {
  {
    auto store = Store::open(db_, Store::Mode::read_write);
    test::exec_sql(store->handle(),
                   "INSERT INTO campaigns (name, source, hash, created_at, updated_at) VALUES "
                   "('fresh', '{}', '1', 'then', 'then');"
                   "INSERT INTO jobs (job_id, N, P, mu_ext, realization, seed, spec, job_dir, "
                   "created_at) VALUES ('new1', 300, 1e-3, 0.2, 0, 1, '{}', '/tmp/new1', 'then');"
                   "INSERT INTO campaign_jobs (campaign_id, job_id, state_index) VALUES ((SELECT "
                   "campaign_id FROM campaigns WHERE name = 'fresh'), 'new1', 0);");
  }
  ReportOptions o;
  o.db = db_;
  o.out = dir_ / "fresh";
  EXPECT_THROW(write_report(o), std::invalid_argument);  // two campaigns: which one?
  o.campaign = "fresh";
  const ReportSummary s = write_report(o);
  EXPECT_EQ(s.open_jobs, 1);
  const std::string html = [&] {
    std::ifstream in(s.index);
    std::stringstream b;
    b << in.rdbuf();
    return b.str();
  }();
  EXPECT_NE(html.find("1 of 1 jobs are open"), std::string::npos);
  EXPECT_NE(html.find("1 (no results yet)"), std::string::npos);
  EXPECT_EQ(read_csv(o.out / "points.csv").rows.size(), 1u);  // the point, no values yet
  EXPECT_TRUE(fs::exists(o.out / "status_P0.svg"));
}

}  // namespace
}  // namespace rheo
