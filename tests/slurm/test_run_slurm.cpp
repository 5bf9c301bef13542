// `rheosweep run --backend slurm` end to end: the real rheosweep executable, the real Store, the
// fake worker (tests/fakes) as the Slurm jobs' worker, and a real one-node Slurm (started by
// scripts/slurm-up.sh when this process runs as root and no Slurm answers). Without root and
// without Slurm these tests skip, unless CI=true or RHEO_REQUIRE_SLURM=1, where they fail.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "slurm_cluster.hpp"
#include "support/cli_harness.hpp"

namespace rheo {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using testing::Child;
using testing::read_file;
using testing::Sweep;

std::size_t count_lines(const fs::path& file) {
  std::ifstream in(file);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

bool contains(const std::string& text, const std::string& needle) {
  return text.find(needle) != std::string::npos;
}

/// What a shell command printed on stdout.
std::string output_of(const std::string& command) {
  std::string text;
  if (FILE* pipe = ::popen(command.c_str(), "r")) {
    char buffer[4096];
    for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;)
      text.append(buffer, n);
    ::pclose(pipe);
  }
  return text;
}

/// The file of Slurm's job completion log (one line per finished job), or empty when the
/// cluster writes none (JobCompType other than jobcomp/filetxt).
fs::path job_completion_log() {
  const std::string config = output_of("scontrol show config 2>/dev/null");
  if (!contains(config, "jobcomp/filetxt")) return {};
  const auto at = config.find("JobCompLoc");
  if (at == std::string::npos) return {};
  const auto eq = config.find('=', at);
  const auto end = config.find('\n', eq);
  std::string location = config.substr(eq + 1, end - eq - 1);
  while (!location.empty() && location.front() == ' ') location.erase(0, 1);
  while (!location.empty() && location.back() == ' ') location.pop_back();
  return location;
}

/// The Slurm jobs of the completion log that ran in DIR (their "JobId=... JobState=..." lines).
std::vector<std::string> slurm_jobs_in(const fs::path& log, const fs::path& dir) {
  std::vector<std::string> jobs;
  std::ifstream in(log);
  for (std::string line; std::getline(in, line);)
    if (contains(line + " ", " WorkDir=" + dir.string() + " ")) jobs.push_back(line);
  return jobs;
}

/// A campaign of MU_EXT values (one job each) whose backend is the test Slurm: short polls and
/// a generous time limit (no job of these tests comes near it).
class SlurmRunTest : public ::testing::Test {
 protected:
  void SetUp() override { REQUIRE_SLURM(); }

  void TearDown() override {
    // Cancel whatever this test left in Slurm's queue (and nothing else).
    std::error_code error;
    const fs::path jobs = sweep_.db.string() + ".jobs";
    for (const auto& entry : fs::directory_iterator(jobs, error)) {
      std::ifstream in(entry.path() / "slurm.job_id");
      std::string slurm_id;
      if (in >> slurm_id && std::isdigit(static_cast<unsigned char>(slurm_id[0])))
        std::system(("scancel " + slurm_id + " >/dev/null 2>&1").c_str());
    }
  }

  void write_campaign(const std::vector<double>& mu_ext, const nlohmann::json& slurm_extra) {
    sweep_.write_campaign(mu_ext);
    nlohmann::json doc = nlohmann::json::parse(read_file(sweep_.campaign));
    nlohmann::json slurm = {{"poll_interval_s", 0.5},
                            {"exit_file_grace_s", 1},
                            {"pack_wait_s", 0.5},
                            {"checkpoint_signal_lead_s", 30},
                            {"size_classes", {{{"max_N", 1000000}, {"time_limit", "00:05:00"}}}}};
    slurm.update(slurm_extra);
    doc["backend"] = {{"slurm", slurm}};
    std::ofstream(sweep_.campaign) << doc.dump(2);
  }

  std::unique_ptr<Child> start_run() { return sweep_.start_run({"--backend", "slurm", "-j", "8"}); }

  /// Polls SQL (a count) until it is at least AT_LEAST; false after LIMIT.
  bool wait_for(const std::string& sql, std::int64_t at_least, std::chrono::seconds limit) {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (std::chrono::steady_clock::now() < end) {
      if (sweep_.poll_scalar(sql) >= at_least) return true;
      std::this_thread::sleep_for(50ms);
    }
    return false;
  }

  std::vector<fs::path> job_dirs() const {
    std::vector<fs::path> dirs;
    for (const auto& row : sweep_.rows("SELECT job_dir FROM jobs ORDER BY job_id"))
      dirs.emplace_back(row[0].get<std::string>());
    return dirs;
  }

  /// Every job done with exactly one result, no attempt open, the database sound, and
  /// `rheosweep status` content.
  void expect_all_done_once(std::size_t jobs) {
    const auto n = static_cast<std::int64_t>(jobs);
    testing::expect_each_job_done_once(sweep_, n);
    EXPECT_EQ(sweep_.scalar("SELECT count(*) FROM attempts WHERE executor <> 'slurm'"), 0);
    std::string out, err;
    EXPECT_EQ(sweep_.run({"status", "--db", sweep_.db.string()}, &out, &err), 0) << err;
    EXPECT_FALSE(out.empty());
  }

  Sweep sweep_;
};

// A small campaign packed into a job array: submitted, run, and recorded through Slurm.
TEST_F(SlurmRunTest, SmallCampaignRunsAndIsRecordedThroughSlurm) {
  const std::vector<double> mus = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
  write_campaign(mus, nlohmann::json::object());
  sweep_.env["RHEO_FAKE_SECONDS"] = "1";
  auto run = start_run();
  const auto rc = run->wait(90s);
  ASSERT_TRUE(rc) << "run did not finish in 90 s:\n" << run->err();
  ASSERT_EQ(*rc, 0) << run->err();

  expect_all_done_once(mus.size());
  // One attempt per job, each with the Slurm id it ran under (an array task "<array>_<task>"),
  // the same id as the job directory's slurm.job_id; all tasks of one array (one sbatch).
  EXPECT_EQ(sweep_.scalar("SELECT count(*) FROM attempts"), 6);
  std::set<std::string> ids, arrays;
  for (const auto& row : sweep_.rows("SELECT a.external_id, j.job_dir, a.outcome, a.exit_code "
                                     "FROM attempts a JOIN jobs j USING (job_id)")) {
    ASSERT_TRUE(row[0].is_string()) << "attempt without a Slurm id";
    const std::string id = row[0].get<std::string>();
    const fs::path dir = row[1].get<std::string>();
    EXPECT_FALSE(id.empty());
    ids.insert(id);
    arrays.insert(id.substr(0, id.find('_')));
    std::string recorded;
    std::ifstream(dir / "slurm.job_id") >> recorded;
    EXPECT_EQ(recorded, id) << dir;
    EXPECT_EQ(read_file(dir / "slurm.exit_code").substr(0, 1), "0") << dir;
    EXPECT_EQ(count_lines(dir / "completions.log"), 1u) << dir;
    EXPECT_TRUE(fs::exists(dir / "slurm.started")) << dir;
  }
  EXPECT_EQ(ids.size(), 6u);
  EXPECT_EQ(arrays.size(), 1u) << "the six short jobs go into one job array";
  EXPECT_TRUE(contains(run->err(), "slurm")) << run->err();
}

// The fault test under Slurm: the orchestrator SIGKILLed while it submits, while the jobs run
// and after some finished, then restarted with the same command until a run ends by itself.
// Slurm's jobs run on meanwhile; every restart re-attaches them: no job is submitted twice, no
// worker runs to completion twice, every job ends with exactly one result.
TEST_F(SlurmRunTest, SigkilledOrchestratorReattachesWithoutDuplicateSubmissions) {
  const std::vector<double> mus = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
  write_campaign(mus, {{"pack_max_seconds", 0}});  // one sbatch per job: six Slurm jobs
  sweep_.env["RHEO_FAKE_SECONDS"] = "2";
  int kills = 0;
  auto kill_when = [&](const std::function<bool()>& moment, const std::string& what) {
    auto run = start_run();
    const auto end = std::chrono::steady_clock::now() + 60s;
    while (!moment() && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(1ms);
    ASSERT_TRUE(moment()) << "never reached: " << what << "\n" << run->err();
    run->signal(SIGKILL);
    ASSERT_EQ(run->wait(10s), 128 + SIGKILL);
    ++kills;
  };
  auto count_at_least = [&](const std::string& sql, std::int64_t n) {
    return [this, sql, n] { return sweep_.poll_scalar(sql) >= n; };
  };
  // 1. while sbatch runs for some job (its slurm.job_id says "submitting <name>"; sbatch goes
  // on and Slurm accepts the job: the next run must find it by name, not submit it again), or,
  // should sbatch be too quick to be seen, once some job was submitted
  const fs::path jobs_root = sweep_.db.string() + ".jobs";
  bool killed_in_sbatch = false;
  kill_when(
      [&] {
        std::error_code error;
        for (const auto& entry : fs::directory_iterator(jobs_root, error)) {
          const std::string mark = read_file(entry.path() / "slurm.job_id");
          if (mark.rfind("submitting", 0) == 0) return killed_in_sbatch = true;
          if (!mark.empty() && sweep_.poll_scalar("SELECT count(*) FROM attempts") >= 4)
            return true;
        }
        return false;
      },
      "a submission");
  if (HasFatalFailure()) return;
  std::cerr << "first SIGKILL " << (killed_in_sbatch ? "while sbatch ran" : "after a submission")
            << '\n';
  // 2. while workers run under Slurm (a started attempt still open)
  kill_when(count_at_least(
                "SELECT count(*) FROM attempts WHERE ended_at IS NULL AND external_id <> ''", 1),
            "a running worker");
  if (HasFatalFailure()) return;
  // 3. after a first result was imported
  kill_when(count_at_least("SELECT count(*) FROM results", 1), "a result");
  if (HasFatalFailure()) return;
  ASSERT_EQ(kills, 3);

  auto last = start_run();
  const auto rc = last->wait(90s);
  ASSERT_TRUE(rc) << "run did not finish in 90 s:\n" << last->err();
  ASSERT_EQ(*rc, 0) << last->err();
  // Killed after the first result, the last run finds the other jobs' attempts open.
  EXPECT_TRUE(contains(last->err(), "re-attached to Slurm job")) << last->err();

  expect_all_done_once(mus.size());
  for (const auto& dir : job_dirs()) {
    // The fake worker logs every run to completion: once per job, never a second time.
    EXPECT_EQ(count_lines(dir / "completions.log"), 1u) << dir;
    // Each job reached Slurm once: the attempts that have a Slurm id all share one.
    std::set<std::string> slurm_ids;
    for (const auto& row :
         sweep_.rows("SELECT external_id FROM attempts a JOIN jobs j USING (job_id) WHERE "
                     "j.job_dir = '" +
                     dir.string() + "' AND external_id <> ''"))
      slurm_ids.insert(row[0].get<std::string>());
    EXPECT_EQ(slurm_ids.size(), 1u) << dir;
    // An attempt abandoned as lost never reached Slurm; only one attempt ran a worker.
    EXPECT_EQ(sweep_.scalar("SELECT count(*) FROM attempts a JOIN jobs j USING (job_id) WHERE "
                            "j.job_dir = '" +
                            dir.string() + "' AND (outcome IS NULL OR outcome <> 'lost')"),
              1)
        << dir;
    // A job launched again after a lost attempt keeps that attempt's files: it never started.
    if (fs::exists(dir / "slurm-previous")) {
      EXPECT_EQ(sweep_.scalar("SELECT count(*) FROM attempts a JOIN jobs j USING (job_id) WHERE "
                              "j.job_dir = '" +
                              dir.string() + "' AND outcome = 'lost'"),
                1)
          << dir << " was submitted again";
      EXPECT_FALSE(fs::exists(dir / "slurm-previous" / "slurm.started")) << dir;
      std::cerr << dir.filename().string() << ": first attempt lost before Slurm accepted it\n";
    }
  }
  // Slurm itself ran six batch jobs of this campaign, no more (names rheo-<job id>.<n>).
  std::set<std::string> submitted;
  for (const auto& dir : job_dirs())
    for (const auto& entry : fs::directory_iterator(dir))
      if (entry.path().filename().string().rfind("slurm-", 0) == 0 &&
          entry.path().extension() == ".log")
        submitted.insert(entry.path().string());
  EXPECT_EQ(submitted.size(), 6u);
  // Nothing of this campaign is left in Slurm's queue (a job submitted twice would still be).
  const std::string queue = output_of("squeue -h -o '%i %Z' 2>/dev/null");
  EXPECT_FALSE(contains(queue, jobs_root.string())) << queue;
  // And Slurm's own record of finished jobs says so: one Slurm job per job directory.
  if (const fs::path log = job_completion_log(); !log.empty()) {
    for (const auto& dir : job_dirs()) {
      std::vector<std::string> ran = slurm_jobs_in(log, dir);
      for (int i = 0; i < 50 && ran.empty(); ++i) {  // slurmctld writes it as the job ends
        std::this_thread::sleep_for(100ms);
        ran = slurm_jobs_in(log, dir);
      }
      EXPECT_EQ(ran.size(), 1u) << dir << " in " << log;
    }
  }
}

// The orchestrator SIGKILLed while sbatch runs (a slow sbatch, as on a busy controller): sbatch
// lives on and Slurm accepts the job after the orchestrator died. The next run must wait for
// that sbatch instead of deciding at once that Slurm never got the job and submitting it again.
TEST_F(SlurmRunTest, SigkillDuringASlowSbatchSubmitsNothingTwice) {
  const fs::path bin = sweep_.dir.path() / "bin";
  fs::create_directories(bin);
  const std::string real_sbatch = output_of("command -v sbatch");
  ASSERT_FALSE(real_sbatch.empty());
  std::ofstream(bin / "sbatch") << "#!/bin/sh\nsleep 1.5\nexec "
                                << real_sbatch.substr(0, real_sbatch.find('\n')) << " \"$@\"\n";
  fs::permissions(bin / "sbatch", fs::perms::owner_all);
  sweep_.env["PATH"] = bin.string() + ":" + std::getenv("PATH");
  write_campaign({0.1, 0.2}, {{"pack_max_seconds", 0}});
  sweep_.env["RHEO_FAKE_SECONDS"] = "1";
  const fs::path jobs_root = sweep_.db.string() + ".jobs";
  {
    auto first = start_run();
    const auto end = std::chrono::steady_clock::now() + 30s;
    bool in_sbatch = false;
    while (!in_sbatch && std::chrono::steady_clock::now() < end) {
      std::error_code error;
      for (const auto& entry : fs::directory_iterator(jobs_root, error))
        if (read_file(entry.path() / "slurm.job_id").rfind("submitting", 0) == 0) in_sbatch = true;
      std::this_thread::sleep_for(5ms);
    }
    ASSERT_TRUE(in_sbatch) << first->err();
    first->signal(SIGKILL);
    ASSERT_EQ(first->wait(10s), 128 + SIGKILL);
  }
  auto second = start_run();
  const auto rc = second->wait(90s);
  ASSERT_TRUE(rc) << "run did not finish in 90 s:\n" << second->err();
  ASSERT_EQ(*rc, 0) << second->err();
  EXPECT_TRUE(contains(second->err(), "still being submitted by an earlier orchestrator's sbatch"))
      << second->err();
  EXPECT_TRUE(contains(second->err(), "re-attached to Slurm job")) << second->err();
  // Until no job of this campaign is left in Slurm (a second submission would still run).
  for (int i = 0;
       i < 100 && contains(output_of("squeue -h -o '%i %Z' 2>/dev/null"), jobs_root.string()); ++i)
    std::this_thread::sleep_for(100ms);
  std::this_thread::sleep_for(2s);  // sbatch calls still sleeping in the wrapper
  EXPECT_FALSE(contains(output_of("squeue -h -o '%i %Z' 2>/dev/null"), jobs_root.string()))
      << "a job was submitted twice";
  expect_all_done_once(2);
  for (const auto& dir : job_dirs())
    EXPECT_EQ(count_lines(dir / "completions.log"), 1u) << dir << ": ran twice";
  if (const fs::path log = job_completion_log(); !log.empty()) {
    for (const auto& dir : job_dirs())
      EXPECT_EQ(slurm_jobs_in(log, dir).size(), 1u) << dir << " in " << log;
  }
}

// `scancel` of a running job: Slurm's CANCELLED is a transient end; the runner submits the job
// again, it resumes from its checkpoint, and the campaign finishes.
TEST_F(SlurmRunTest, ScancelledJobIsRetriedAndFinishes) {
  write_campaign({0.1, 0.2}, {{"pack_max_seconds", 0}});
  sweep_.env["RHEO_FAKE_SECONDS"] = "6";
  auto run = start_run();
  // Until a worker has written its first interval checkpoint (a quarter of its run).
  ASSERT_TRUE(
      wait_for("SELECT count(*) FROM attempts WHERE ended_at IS NULL AND "
               "external_id <> '' AND last_checkpoint_step IS NOT NULL",
               1, 60s))
      << run->err();
  const auto open = sweep_.rows(
      "SELECT a.external_id, a.job_id FROM attempts a WHERE ended_at IS NULL AND external_id <> "
      "'' AND last_checkpoint_step IS NOT NULL LIMIT 1");
  ASSERT_EQ(open.size(), 1u);
  const std::string slurm_id = open[0][0].get<std::string>();
  const std::string job_id = open[0][1].get<std::string>();
  ASSERT_EQ(std::system(("scancel " + slurm_id).c_str()), 0);

  const auto rc = run->wait(90s);
  ASSERT_TRUE(rc) << "run did not finish in 90 s:\n" << run->err();
  ASSERT_EQ(*rc, 0) << run->err();
  expect_all_done_once(2);

  const auto attempts =
      sweep_.rows("SELECT external_id, outcome, message FROM attempts WHERE job_id = '" + job_id +
                  "' ORDER BY attempt_id");
  ASSERT_EQ(attempts.size(), 2u) << "the cancelled job runs once more";
  EXPECT_EQ(attempts[0][0].get<std::string>(), slurm_id);
  EXPECT_EQ(attempts[0][1].get<std::string>(), "checkpointed") << attempts[0][2];
  EXPECT_TRUE(contains(attempts[0][2].get<std::string>(), "exit 75")) << attempts[0][2];
  EXPECT_EQ(attempts[1][1].get<std::string>(), "result") << attempts[1][2];
  EXPECT_NE(attempts[1][0].get<std::string>(), slurm_id) << "a new Slurm job";
  const fs::path dir = sweep_.rows("SELECT job_dir FROM jobs WHERE job_id = '" + job_id + "'")[0][0]
                           .get<std::string>();
  const std::string completions = read_file(dir / "completions.log");
  EXPECT_EQ(count_lines(dir / "completions.log"), 1u);
  EXPECT_TRUE(contains(completions, "resume=1")) << completions;
  EXPECT_TRUE(fs::exists(dir / "slurm-previous")) << "the cancelled attempt's files are kept";
  if (const fs::path log = job_completion_log(); !log.empty()) {
    std::vector<std::string> ran = slurm_jobs_in(log, dir);
    for (int i = 0; i < 50 && ran.size() < 2; ++i) {
      std::this_thread::sleep_for(100ms);
      ran = slurm_jobs_in(log, dir);
    }
    ASSERT_EQ(ran.size(), 2u) << log;
    EXPECT_TRUE(contains(ran[0], "JobId=" + slurm_id + " ")) << ran[0];
    EXPECT_TRUE(contains(ran[0], "JobState=CANCELLED")) << ran[0];
    EXPECT_TRUE(contains(ran[1], "JobState=COMPLETED")) << ran[1];
  }
}

// A job that runs into its class's time limit (Slurm's smallest, one minute): Slurm sends
// SIGTERM checkpoint_signal_lead_s (30 s) before it, or up to a minute earlier, the worker
// checkpoints, and the runner submits it again to continue from the checkpoint. 40 s of work,
// so the first attempt is always cut short; about 45 s in all.
TEST_F(SlurmRunTest, JobOverItsTimeLimitResumesFromItsCheckpoint) {
  write_campaign({0.1}, {{"pack_max_seconds", 0},
                         {"checkpoint_signal_lead_s", 30},
                         {"size_classes", {{{"max_N", 1000000}, {"time_limit", "00:01:00"}}}}});
  sweep_.env["RHEO_FAKE_SECONDS"] = "40";
  const auto t0 = std::chrono::steady_clock::now();
  auto run = start_run();
  const auto rc = run->wait(150s);
  ASSERT_TRUE(rc) << "run did not finish in 150 s:\n" << run->err();
  ASSERT_EQ(*rc, 0) << run->err();
  std::cerr << "time-limit run took "
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
            << " s\n";
  expect_all_done_once(1);
  const auto attempts = sweep_.rows(
      "SELECT external_id, outcome, exit_code, message FROM attempts ORDER BY "
      "attempt_id");
  ASSERT_GE(attempts.size(), 2u) << "the job outlived its one-minute limit";
  EXPECT_EQ(attempts[0][1].get<std::string>(), "checkpointed") << attempts[0][3];
  EXPECT_EQ(attempts[0][2].get<std::int64_t>(), 75);
  EXPECT_EQ(attempts.back()[1].get<std::string>(), "result") << attempts.back()[3];
  const fs::path dir = job_dirs().at(0);
  const std::string completions = read_file(dir / "completions.log");
  EXPECT_EQ(count_lines(dir / "completions.log"), 1u);
  EXPECT_TRUE(contains(completions, "resume=1")) << completions;
  EXPECT_TRUE(fs::exists(dir / "slurm.signal") ||
              fs::exists(dir / "slurm-previous" / "slurm.signal"))
      << "Slurm's time-limit signal reached the worker";
}

}  // namespace
}  // namespace rheo
