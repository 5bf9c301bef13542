// Integration tests: the real `rheosweep` executable, the real Store, the fake worker.
#include <gtest/gtest.h>

#include "support/cli_harness.hpp"

using namespace rheo;
using namespace rheo::testing;
using namespace std::chrono_literals;

namespace {

bool contains(const std::string& text, const std::string& needle) {
  return text.find(needle) != std::string::npos;
}

std::size_t count_lines(const fs::path& p) {
  std::ifstream in(p);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

/// Waits until some job directory under ROOT has a worker.stderr (a worker was launched).
bool wait_for_a_worker(const fs::path& root, std::chrono::milliseconds limit = 10000ms) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    std::error_code ec;
    if (fs::exists(root, ec)) {
      for (const auto& d : fs::directory_iterator(root, ec)) {
        if (fs::exists(d.path() / "worker.stderr")) return true;
      }
    }
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

std::string status_of(const Sweep& s, double mu) {
  auto r = s.rows("SELECT status FROM runs WHERE abs(mu_ext - " + std::to_string(mu) + ") < 1e-9");
  return r.empty() ? "" : r[0][0].get<std::string>();
}
std::string message_of(const Sweep& s, double mu) {
  auto r = s.rows("SELECT message FROM jobs WHERE abs(mu_ext - " + std::to_string(mu) + ") < 1e-9");
  return r.empty() || r[0][0].is_null() ? "" : r[0][0].get<std::string>();
}

}  // namespace

TEST(Run, RecordsEveryOutcomeAndRerunsOnlyWhatFailed) {
  Sweep s;
  s.write_campaign({0.1, 0.2, 0.3, 0.4, 0.5, 0.6});
  s.env["RHEO_FAKE_SECONDS"] = "0.2";
  s.env["RHEO_FAKE_MODES"] =
      R"({"0.1":"succeed","0.2":"arrest","0.3":"garbage","0.4":"crash","0.5":"fail","0.6":"hang"})";
  auto run = s.start_run({"-j", "2", "--max-attempts", "2", "--timeout", "1", "--kill-grace", "1"});
  auto rc = run->wait(60s);
  ASSERT_TRUE(rc);
  EXPECT_EQ(*rc, 1) << run->err();  // some jobs failed

  EXPECT_EQ(status_of(s, 0.1), "done");
  EXPECT_EQ(status_of(s, 0.2), "arrested");
  EXPECT_EQ(status_of(s, 0.3), "done");
  EXPECT_EQ(status_of(s, 0.4), "failed");
  EXPECT_TRUE(contains(message_of(s, 0.4), "SIGABRT")) << message_of(s, 0.4);
  EXPECT_TRUE(contains(message_of(s, 0.4), "gave up after 2 failed attempts"))
      << message_of(s, 0.4);
  EXPECT_EQ(status_of(s, 0.5), "failed");
  EXPECT_TRUE(contains(message_of(s, 0.5), "Lost atoms")) << message_of(s, 0.5);
  EXPECT_EQ(status_of(s, 0.6), "failed");
  EXPECT_TRUE(contains(message_of(s, 0.6), "timeout")) << message_of(s, 0.6);

  EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), 3);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts WHERE ended_at IS NULL"), 0);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts a JOIN jobs j USING (job_id) "
                     "WHERE abs(j.mu_ext - 0.4) < 1e-9"),
            2);  // retried once
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts a JOIN jobs j USING (job_id) "
                     "WHERE abs(j.mu_ext - 0.5) < 1e-9"),
            1);  // deterministic: never retried
  EXPECT_GT(s.scalar("SELECT count(*) FROM samples"), 0);
  EXPECT_TRUE(fs::exists(s.job_dir_of_mu(0.3) / "protocol-garbage.log"));
  EXPECT_TRUE(
      contains(read_file(s.job_dir_of_mu(0.3) / "protocol-garbage.log"), "this is not JSON"));
  EXPECT_TRUE(contains(read_file(s.job_dir_of_mu(0.1) / "worker.stderr"), "fake worker pid"));
  EXPECT_TRUE(fs::exists(s.job_dir_of_mu(0.1) / "JOB.json"));
  EXPECT_EQ(s.job_dir_of_mu(0.1).parent_path(), fs::path(s.db.string() + ".jobs"));

  std::string out;
  ASSERT_EQ(s.run({"plan", s.campaign.string(), "--db", s.db.string()}, &out), 0);
  EXPECT_TRUE(contains(out, "3 finished, 3 to re-run")) << out;
  // `status` lists each failure with its reason (it printed them empty).
  ASSERT_EQ(s.run({"status", "--db", s.db.string()}, &out), 0);
  EXPECT_TRUE(contains(out, "Lost atoms")) << out;
  EXPECT_TRUE(contains(out, "SIGABRT")) << out;

  // Fixed: the failed jobs run again, the finished ones do not.
  s.env["RHEO_FAKE_MODES"] = "{}";
  auto again = s.start_run({"-j", "2"});
  ASSERT_EQ(again->wait(60s), 0) << again->err();
  EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), 6);
  EXPECT_EQ(count_lines(s.job_dir_of_mu(0.1) / "completions.log"), 1u);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts a JOIN jobs j USING (job_id) "
                     "WHERE abs(j.mu_ext - 0.1) < 1e-9"),
            1);

  // Nothing left: a third run starts no worker.
  auto third = s.start_run();
  ASSERT_EQ(third->wait(30s), 0) << third->err();
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts"), 7 + 3);  // 7 in the first run, 3 re-runs
}

TEST(Run, SecondRunOnABusyDatabaseExitsAtOnceAndSigintStopsCleanly) {
  Sweep s;
  s.write_campaign({0.1, 0.2, 0.3});
  s.env["RHEO_FAKE_MODE"] = "hang";
  auto first = s.start_run({"-j", "2"});
  ASSERT_TRUE(wait_for_a_worker(fs::path(s.db.string() + ".jobs")));

  const auto t0 = std::chrono::steady_clock::now();
  std::string err;
  const int rc =
      s.run({"run", s.campaign.string(), "--db", s.db.string(), "--worker", RHEO_FAKE_WORKER},
            nullptr, &err, 10s);
  EXPECT_EQ(rc, 1);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 3s);
  EXPECT_TRUE(contains(
      err, "is in use by another `rheosweep run` (pid " + std::to_string(first->pid()) + ")"))
      << err;

  // Wait until both slots run, then SIGINT: workers checkpoint, exit 130, DB consistent.
  s.wait_for("SELECT count(*) FROM attempts WHERE pid > 0 AND ended_at IS NULL", 2, 10s);
  first->signal(SIGINT);
  auto stopped = first->wait(20s);
  ASSERT_TRUE(stopped);
  EXPECT_EQ(*stopped, 130) << first->err();
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts WHERE ended_at IS NULL"), 0);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts WHERE outcome = 'checkpointed' AND "
                     "exit_code = 75"),
            2);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM jobs WHERE status = 'pending'"), 3);
  EXPECT_EQ(s.store()->integrity_check(), "ok");
}

TEST(Run, SigtermStopsAndTheSameCommandResumesFromCheckpoints) {
  Sweep s;
  s.write_campaign({0.1, 0.2});
  s.env["RHEO_FAKE_MODE"] = "slow";
  s.env["RHEO_FAKE_SECONDS"] = "3";
  auto first = s.start_run({"-j", "2"});
  // Until each job wrote its first interval checkpoint (a quarter of 3 s).
  s.wait_for("SELECT count(*) FROM jobs WHERE last_checkpoint_step IS NOT NULL", 2, 15s);
  first->signal(SIGTERM);
  ASSERT_EQ(first->wait(20s), 143) << first->err();
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts WHERE ended_at IS NULL"), 0);

  auto second = s.start_run({"-j", "2"});
  ASSERT_EQ(second->wait(30s), 0) << second->err();
  EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), 2);
  for (double mu : {0.1, 0.2}) {
    const auto log = read_file(s.job_dir_of_mu(mu) / "completions.log");
    EXPECT_EQ(count_lines(s.job_dir_of_mu(mu) / "completions.log"), 1u);
    EXPECT_TRUE(contains(log, "resume=1")) << log;
    // The imported series has every step once.
    EXPECT_EQ(s.scalar("SELECT count(*) FROM samples s JOIN jobs j USING (job_id) WHERE "
                       "abs(j.mu_ext - " +
                       std::to_string(mu) + ") < 1e-9"),
              20);
  }
}

// The fault test: SIGKILL the orchestrator at several moments of a sweep, restart it each
// time, until a run finishes by itself. Every job must end with exactly one result, none may
// have run to completion twice, and the database must be sound.
TEST(Run, SurvivesSigkillAtAnyMomentWithoutLosingOrRepeatingWork) {
  Sweep s;
  std::vector<double> mus;
  for (int i = 1; i <= 10; ++i) mus.push_back(0.05 * i);
  s.write_campaign(mus, 2);  // 20 jobs
  s.env["RHEO_FAKE_SECONDS"] = "0.4";
  const std::vector<int> kill_after_ms = {30, 150, 420, 700, 260, 900, 330, 1200, 80, 610};
  int kills = 0;
  std::optional<int> final_rc;
  for (int round = 0; round < 40 && !final_rc; ++round) {
    auto run = s.start_run({"-j", "2"});
    if (round < static_cast<int>(kill_after_ms.size())) {
      auto rc = run->wait(std::chrono::milliseconds(kill_after_ms[round]));
      if (rc) {
        final_rc = rc;
        break;
      }
      run->signal(SIGKILL);
      ASSERT_EQ(run->wait(10s), 128 + SIGKILL);
      ++kills;
    } else {
      final_rc = run->wait(60s);
      ASSERT_TRUE(final_rc) << "run did not finish";
      EXPECT_EQ(*final_rc, 0) << run->err();
    }
  }
  ASSERT_TRUE(final_rc);
  EXPECT_EQ(*final_rc, 0);
  EXPECT_GE(kills, 5);

  expect_each_job_done_once(s, 20);
  EXPECT_GT(s.scalar("SELECT count(*) FROM attempts WHERE outcome = 'lost'"), 0);
  std::size_t completions = 0;
  for (const auto& row : s.rows("SELECT job_dir FROM jobs")) {
    const fs::path dir = row[0].get<std::string>();
    const auto n = count_lines(dir / "completions.log");
    // A worker killed between writing result.json and logging its completion logs nothing;
    // its result is still recorded (from result.json) and it never runs again.
    EXPECT_LE(n, 1u) << dir;
    completions += n;
  }
  EXPECT_GE(completions, 18u);
  // No worker outlives the sweep.
  for (const auto& row : s.rows("SELECT pid FROM attempts WHERE pid > 0")) {
    const auto pid = static_cast<pid_t>(row[0].get<std::int64_t>());
    const std::string text = read_file("/proc/" + std::to_string(pid) + "/cmdline");
    EXPECT_FALSE(contains(text, s.dir.path().string())) << "worker " << pid << " still runs";
  }
}

TEST(Cli, QueryIsReadOnlyAndExportWritesFiles) {
  Sweep s;
  s.write_campaign({0.1, 0.2});
  auto run = s.start_run({"-j", "2"});
  ASSERT_EQ(run->wait(30s), 0) << run->err();

  std::string out, err;
  for (const char* sql :
       {"DELETE FROM jobs", "UPDATE jobs SET status = 'pending'", "DROP TABLE results",
        "INSERT INTO campaigns (name) VALUES ('x')", "PRAGMA user_version = 9"}) {
    EXPECT_EQ(s.run({"query", "--db", s.db.string(), sql}, &out, &err), 1) << sql;
    EXPECT_TRUE(contains(err, "read-only")) << sql << ": " << err;
  }
  EXPECT_EQ(s.scalar("SELECT count(*) FROM jobs"), 2);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM runs WHERE status = 'done'"), 2);
  EXPECT_EQ(s.store()->schema_version(), Store::current_schema_version());

  ASSERT_EQ(
      s.run({"query", "--db", s.db.string(), "SELECT count(*) AS n FROM runs", "--format", "csv"},
            &out),
      0);
  EXPECT_EQ(out, "n\n2\n");
  ASSERT_EQ(s.run({"query", "--db", s.db.string(),
                   "SELECT status, count(*) AS n FROM runs "
                   "GROUP BY status"},
                  &out),
            0);
  EXPECT_TRUE(contains(out, "done")) << out;
  EXPECT_TRUE(contains(out, "(1 row)")) << out;

  const fs::path csv = s.dir.path() / "runs.csv";
  ASSERT_EQ(s.run({"export", "--db", s.db.string(), "--format", "csv", "--out", csv.string()}), 0);
  EXPECT_EQ(count_lines(csv), 3u);
  ASSERT_EQ(s.run({"export", "--db", s.db.string(), "--format", "json", "--view", "points"}, &out),
            0);
  auto points = nlohmann::json::parse(out);
  ASSERT_TRUE(points.is_array());
  EXPECT_EQ(points.size(), 2u);

  ASSERT_EQ(s.run({"status", "--db", s.db.string(), "--json"}, &out), 0);
  EXPECT_TRUE(nlohmann::json::parse(out).is_object());
  ASSERT_EQ(s.run({"status", "--db", s.db.string()}, &out), 0);
  EXPECT_TRUE(contains(out, "2 done")) << out;
}

TEST(Cli, PlanHasNoSideEffectsAndBadInputExitsTwo) {
  Sweep s;
  s.write_campaign({0.1, 0.2, 0.3}, 3);
  std::string out, err;
  ASSERT_EQ(s.run({"plan", s.campaign.string(), "--db", s.db.string()}, &out), 0);
  EXPECT_TRUE(contains(out, "9 simulations")) << out;
  EXPECT_TRUE(contains(out, "9 new")) << out;
  EXPECT_FALSE(fs::exists(s.db));
  ASSERT_EQ(s.run({"plan", s.campaign.string(), "--json"}, &out), 0);
  EXPECT_EQ(nlohmann::json::parse(out)["total_jobs"], 9);
  ASSERT_EQ(s.run({"validate", s.campaign.string()}, &out), 0);

  std::ofstream(s.campaign)
      << R"({"name": "bad", "seed": 1, "states": [{"P": -1, "N": 300, "mu_ext": [0.1]}]})";
  EXPECT_EQ(s.run({"validate", s.campaign.string()}, &out, &err), 2);
  EXPECT_TRUE(contains(err, "/states/0/P")) << err;
  EXPECT_EQ(s.run({"run", s.campaign.string(), "--db", s.db.string(), "--worker", RHEO_FAKE_WORKER},
                  &out, &err),
            2);
  EXPECT_FALSE(fs::exists(s.db));
  EXPECT_EQ(s.run({"run", s.campaign.string()}, &out, &err), 2);  // --db missing
  EXPECT_EQ(s.run({"frobnicate"}, &out, &err), 2);
  EXPECT_EQ(s.run({"--help"}, &out, &err), 0);
  EXPECT_TRUE(contains(out, "Exit codes")) << out;
  EXPECT_EQ(s.run({"status", "--db", (s.dir.path() / "none.db").string()}, &out, &err), 1);
  EXPECT_FALSE(fs::exists(s.dir.path() / "none.db"));
}
