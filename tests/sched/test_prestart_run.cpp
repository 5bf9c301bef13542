// `rheosweep run` with prestarted workers (rheo/scheduler.hpp, "Prestart"): the real
// executable, Store and LocalExecutor, the fake worker (which takes --start-gate).
#include <gtest/gtest.h>

#include <regex>

#include "support/cli_harness.hpp"

using namespace rheo;
using namespace rheo::testing;
using namespace std::chrono_literals;

namespace {

/// Pids of the processes whose command line holds NEEDLE and "--start-gate" (gated workers).
std::vector<pid_t> gated_workers_under(const std::string& needle) {
  std::vector<pid_t> pids;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/proc", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmdline = read_file(entry.path() / "cmdline");
    std::replace(cmdline.begin(), cmdline.end(), '\0', ' ');
    if (cmdline.find(needle) != std::string::npos &&
        cmdline.find("--start-gate") != std::string::npos) {
      const std::string stat = read_file(entry.path() / "stat");
      const auto close = stat.rfind(')');
      if (close != std::string::npos && close + 2 < stat.size() && stat[close + 2] != 'Z') {
        pids.push_back(static_cast<pid_t>(std::stol(name)));
      }
    }
  }
  return pids;
}

}  // namespace

TEST(PrestartRun, EveryJobRunsOnceAndEachAttemptNamesTheWorkerThatRanIt) {
  Sweep s;
  std::vector<double> mus;
  for (int i = 1; i <= 10; ++i) mus.push_back(0.05 * i);
  s.write_campaign(mus, 2);  // 20 jobs
  s.env["RHEO_FAKE_SECONDS"] = "0.05";
  auto run = s.start_run({"-j", "2"});
  const auto rc = run->wait(60s);
  ASSERT_TRUE(rc);
  ASSERT_EQ(*rc, 0) << run->err();
  expect_each_job_done_once(s, 20);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts"), 20);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts WHERE outcome <> 'result'"), 0);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM jobs WHERE attempts <> 1"), 0);
  // The pid recorded for each attempt (with the release, for a prestarted worker) is the one
  // that completed the job.
  const std::regex completed("completed pid=([0-9]+) ");
  for (const auto& row : s.rows("SELECT j.job_dir, a.pid, a.host FROM attempts a JOIN jobs j "
                                "USING (job_id)")) {
    const std::string log = read_file(fs::path(row[0].get<std::string>()) / "completions.log");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(log, m, completed)) << log;
    EXPECT_EQ(std::stoll(m[1]), row[1].get<std::int64_t>()) << row[0];
    EXPECT_FALSE(row[2].get<std::string>().empty());
  }
}

TEST(PrestartRun, GatedWorkersOfASigkilledRunExitAndTheNextRunFinishesEachJobOnce) {
  Sweep s;
  s.write_campaign({0.1, 0.2, 0.3, 0.4, 0.5});
  s.env["RHEO_FAKE_SECONDS"] = "1";
  auto run = s.start_run({"-j", "1"});
  // One job runs, the next waits at its gate.
  const auto end = std::chrono::steady_clock::now() + 20s;
  while (gated_workers_under(s.dir.path().string()).empty() &&
         std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_FALSE(gated_workers_under(s.dir.path().string()).empty());
  run->signal(SIGKILL);
  ASSERT_EQ(run->wait(10s), 128 + SIGKILL);
  // Its gate closed with the orchestrator: the gated worker exits 76 by itself, at once.
  const auto gone_by = std::chrono::steady_clock::now() + 5s;
  while (!gated_workers_under(s.dir.path().string()).empty() &&
         std::chrono::steady_clock::now() < gone_by) {
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(gated_workers_under(s.dir.path().string()).empty());
  // No attempt was recorded for it: one open attempt at most (the job that ran).
  EXPECT_LE(s.scalar("SELECT count(*) FROM attempts"), 1);

  auto again = s.start_run({"-j", "1"});
  const auto rc = again->wait(60s);
  ASSERT_TRUE(rc);
  EXPECT_EQ(*rc, 0) << again->err();
  expect_each_job_done_once(s, 5);
}
