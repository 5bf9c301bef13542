// Placement end to end: the real `rheosweep run`, the real Store, the fake worker in mode
// "rheology" (a known I(mu_ext) with noise and an arrest threshold).
#include <gtest/gtest.h>

#include <set>

#include "support/cli_harness.hpp"

using namespace rheo;
using namespace rheo::testing;
using namespace std::chrono_literals;

namespace {

void write(const Sweep& s, const nlohmann::json& state, int realizations = 3) {
  const nlohmann::json doc = {{"name", "place"},
                              {"seed", 5},
                              {"realizations", realizations},
                              {"run", {{"min_steps", 1000}, {"max_steps", 2000}}},
                              {"states", {state}}};
  std::ofstream(s.campaign) << doc.dump(2);
}

std::vector<std::string> lines_of(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

}  // namespace

// Three targets over a decade and a half of I, each needs a few probes; the orchestrator is
// SIGKILLed three times in the middle of the search and must neither repeat a finished probe
// nor lose one.
TEST(PlacementRun, ReachesTargetsAndResumesAfterSigkillWithoutRepeatingAProbe) {
  Sweep s;
  write(s,
        {{"P", 1e-3}, {"N", 300}, {"I_target", {0.005, 0.02, 0.08}}, {"I_convention", "standard"}});
  s.env["RHEO_FAKE_MODE"] = "rheology";
  s.env["RHEO_FAKE_RHEOLOGY"] = R"({"mu_c": 0.08, "A": 0.6, "alpha": 0.6, "noise": 0.03})";
  s.env["RHEO_FAKE_SECONDS"] = "0.3";
  const fs::path probe_log = s.dir.path() / "probes.log";
  s.env["RHEO_FAKE_PROBE_LOG"] = probe_log.string();
  int kills = 0;
  for (int after_ms : {500, 1100, 1700}) {
    auto run = s.start_run({"-j", "2"});
    if (run->wait(std::chrono::milliseconds(after_ms))) break;
    run->signal(SIGKILL);
    ASSERT_EQ(run->wait(10s), 128 + SIGKILL);
    ++kills;
  }
  EXPECT_GE(kills, 2);
  auto run = s.start_run({"-j", "2"});
  ASSERT_EQ(run->wait(120s), 0) << run->err();

  const auto targets = s.rows(
      "SELECT target, status, mu_ext, \"I\", probes, reason FROM targets "
      "ORDER BY target");
  ASSERT_EQ(targets.size(), 3u);
  for (const auto& row : targets) {
    const double target = row[0].get<double>();
    EXPECT_EQ(row[1].get<std::string>(), "reached") << target << ": " << row[5];
    EXPECT_NEAR(row[3].get<double>(), target, 0.2 * target);
    EXPECT_LE(row[4].get<std::int64_t>(), 6);
  }
  // Every finished job ran to completion once; the other realizations run at the found mu_ext.
  const auto done = lines_of(probe_log);
  const std::set<std::string> unique(done.begin(), done.end());
  EXPECT_EQ(unique.size(), done.size()) << "a probe ran twice";
  EXPECT_EQ(static_cast<std::int64_t>(done.size()), s.scalar("SELECT count(*) FROM results"));
  EXPECT_EQ(s.scalar("SELECT count(*) FROM runs WHERE placement = 'realization'"), 6);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM runs WHERE I_target IS NULL"), 0);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM runs WHERE status NOT IN ('done', 'arrested')"), 0);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM (SELECT t.mu_ext FROM targets t JOIN runs r ON "
                     "r.mu_ext = t.mu_ext GROUP BY t.target HAVING count(*) = 3)"),
            3);
  // A second run has nothing left to do.
  std::string out, err;
  ASSERT_EQ(s.run({"run", s.campaign.string(), "--db", s.db.string(), "--worker", RHEO_FAKE_WORKER},
                  &out, &err),
            0)
      << err;
  EXPECT_EQ(lines_of(probe_log).size(), done.size());
}

TEST(PlacementRun, BisectsTheArrestBoundaryAndReportsAnUnreachableTarget) {
  Sweep s;
  write(s, {{"P", 1e-3},
            {"N", 300},
            {"I_target", {1e-4}},
            {"I_convention", "standard"},
            {"arrest_boundary", {{"tolerance", 0.01}, {"realizations", 2}}}});
  s.env["RHEO_FAKE_MODE"] = "rheology";
  // Arrest at 0.21: I just above it is about 0.08, so I = 1e-4 cannot be reached.
  s.env["RHEO_FAKE_RHEOLOGY"] = R"({"mu_c": 0.08, "A": 0.6, "alpha": 0.6, "mu_arrest": 0.21})";
  auto run = s.start_run({"-j", "2"});
  ASSERT_EQ(run->wait(120s), 0) << run->err();
  const auto boundary = s.rows(
      "SELECT status, lo, hi, mu_ext FROM targets WHERE kind = "
      "'arrest_boundary'");
  ASSERT_EQ(boundary.size(), 1u);
  EXPECT_EQ(boundary[0][0].get<std::string>(), "reached");
  EXPECT_LE(boundary[0][1].get<double>(), 0.21);
  EXPECT_GE(boundary[0][2].get<double>(), 0.21);
  EXPECT_LE(boundary[0][2].get<double>() - boundary[0][1].get<double>(), 0.01 + 1e-9);
  const auto target = s.rows("SELECT status, reason FROM targets WHERE kind = 'I_target'");
  ASSERT_EQ(target.size(), 1u);
  EXPECT_EQ(target[0][0].get<std::string>(), "unreachable");
  EXPECT_FALSE(target[0][1].get<std::string>().empty());
  EXPECT_NE(run->err().find("unreachable"), std::string::npos) << run->err();

  // status lists the targets; the report plots the boundary and tables the targets.
  std::string out, err;
  ASSERT_EQ(s.run({"status", "--db", s.db.string()}, &out, &err), 0) << err;
  EXPECT_NE(out.find("targets:"), std::string::npos) << out;
  EXPECT_NE(out.find("unreachable"), std::string::npos) << out;
  EXPECT_NE(out.find("remaining: 0 jobs"), std::string::npos) << out;
  const fs::path report = s.dir.path() / "report";
  ASSERT_EQ(s.run({"report", "--db", s.db.string(), "--out", report.string()}, &out, &err), 0)
      << err;
  const auto table = lines_of(report / "targets.csv");
  ASSERT_EQ(table.size(), 3u);
  EXPECT_EQ(table[0].rfind("P,N,kind,target", 0), 0u) << table[0];
  EXPECT_TRUE(fs::exists(report / "arrest_boundary.gp"));
  const std::string html = read_file(report / "index.html");
  EXPECT_NE(html.find("arrest_boundary"), std::string::npos);
  EXPECT_NE(html.find("table-targets"), std::string::npos);
}
