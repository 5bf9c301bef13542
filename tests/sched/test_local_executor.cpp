// LocalExecutor and Scheduler with real processes: /bin/sh one-liners and the fake worker.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "rheo/job_spec.hpp"
#include "rheo/local_executor.hpp"
#include "rheo/scheduler.hpp"
#include "rheo/start_gate.hpp"
#include "support/file_text.hpp"
#include "support/temp_dir.hpp"

using namespace rheo;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

using rheo::test::read_file;
using rheo::test::TempDir;

namespace {

struct Collected {
  std::vector<std::string> lines;
  std::optional<ExecutorEvent> started, exited;
};

Collected run_until_exit(LocalExecutor& ex, LaunchId id, std::chrono::seconds limit = 20s) {
  Collected c;
  const auto end = std::chrono::steady_clock::now() + limit;
  while (!c.exited && std::chrono::steady_clock::now() < end) {
    for (auto& e : ex.poll(100ms)) {
      if (e.id != id) continue;
      if (e.kind == ExecutorEvent::Kind::started) c.started = e;
      if (e.kind == ExecutorEvent::Kind::line) c.lines.push_back(e.text);
      if (e.kind == ExecutorEvent::Kind::exited) c.exited = e;
    }
  }
  return c;
}

LaunchRequest sh(const fs::path& dir, const std::string& script) {
  LaunchRequest r;
  r.job_id = "sh";
  r.job_dir = dir;
  r.argv = {"/bin/sh", "-c", script};
  return r;
}

/// Running (a zombie waiting for a reaper that never comes, as in some containers, is dead).
bool alive(pid_t pid) {
  if (::kill(pid, 0) != 0) return false;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  std::getline(stat, line);
  const auto close = line.rfind(')');
  return close != std::string::npos && close + 2 < line.size() && line[close + 2] != 'Z';
}

}  // namespace

TEST(LocalExecutor, NeedsTheSchedulerToTimeJobsAndMpirunToStartRanks) {
  const LocalExecutor executor(2);
  EXPECT_FALSE(executor.capabilities().enforces_time_limit);
  EXPECT_FALSE(executor.capabilities().launches_mpi_ranks);
  EXPECT_EQ(executor.cores_for(1000, 1), 1);
  EXPECT_EQ(executor.cores_for(1000, 0), 1);
  EXPECT_EQ(executor.cores_for(100000, 4), 4);
}

TEST(LocalExecutor, ReadsStdoutLinesKeepsStderrAndReportsExitCode) {
  TempDir dir;
  LocalExecutor ex(2);
  auto id = ex.launch(sh(dir.path(), "echo one; echo two >&2; printf 'three'; exit 3"));
  EXPECT_EQ(ex.active(), 1u);
  auto c = run_until_exit(ex, id);
  ASSERT_TRUE(c.started);
  EXPECT_GT(c.started->pid, 0);
  EXPECT_FALSE(c.started->host.empty());
  EXPECT_EQ(c.lines, (std::vector<std::string>{"one", "three"}));
  ASSERT_TRUE(c.exited);
  EXPECT_EQ(c.exited->exit_code, 3);
  EXPECT_FALSE(c.exited->signal);
  EXPECT_EQ(read_file(dir.path() / "worker.stderr"), "two\n");
  EXPECT_EQ(ex.active(), 0u);

  auto again = ex.launch(sh(dir.path(), "echo second >&2"));
  run_until_exit(ex, again);
  EXPECT_EQ(read_file(dir.path() / "worker.stderr"), "two\nsecond\n");  // appended per attempt
}

TEST(LocalExecutor, RunsInTheJobDirectoryWithoutAShell) {
  TempDir dir;
  LocalExecutor ex(1);
  LaunchRequest r;
  r.job_id = "echo";
  r.job_dir = dir.path();
  r.argv = {"/bin/echo", "$HOME", "a;b", "*"};
  auto c = run_until_exit(ex, ex.launch(r));
  EXPECT_EQ(c.lines, (std::vector<std::string>{"$HOME a;b *"}));
  auto pwd = run_until_exit(ex, ex.launch(sh(dir.path(), "pwd")));
  EXPECT_EQ(pwd.lines, (std::vector<std::string>{fs::canonical(dir.path()).string()}));
}

TEST(LocalExecutor, ReportsTheSignal) {
  TempDir dir;
  LocalExecutor ex(1);
  auto c = run_until_exit(ex, ex.launch(sh(dir.path(), "kill -SEGV $$")));
  ASSERT_TRUE(c.exited);
  EXPECT_EQ(c.exited->signal, SIGSEGV);
  EXPECT_FALSE(c.exited->exit_code);
}

TEST(LocalExecutor, KillReachesTheWholeProcessGroup) {
  TempDir dir;
  LocalExecutor ex(1);
  auto id = ex.launch(sh(dir.path(), "sleep 300 & echo $!; wait"));
  pid_t grandchild = 0;
  const auto end = std::chrono::steady_clock::now() + 10s;
  while (!grandchild && std::chrono::steady_clock::now() < end) {
    for (auto& e : ex.poll(100ms)) {
      if (e.kind == ExecutorEvent::Kind::line) grandchild = std::stoi(e.text);
    }
  }
  ASSERT_GT(grandchild, 0);
  EXPECT_TRUE(alive(grandchild));
  ex.kill(id);
  auto c = run_until_exit(ex, id);
  ASSERT_TRUE(c.exited);
  EXPECT_EQ(c.exited->signal, SIGKILL);
  // The grandchild is reparented and reaped by init; give it a moment.
  for (int i = 0; i < 100 && alive(grandchild); ++i) std::this_thread::sleep_for(10ms);
  EXPECT_FALSE(alive(grandchild));
}

// Local workers die with (or are killed by the runner after) the orchestrator: the Executor
// interface's default answers that it cannot re-attach them.
TEST(LocalExecutor, CannotReattach) {
  LocalExecutor executor(1);
  Executor& as_executor = executor;
  EXPECT_EQ(as_executor.reattach({"job", "/tmp", "", 0}).kind, Reattachment::Kind::not_supported);
  EXPECT_EQ(executor.active(), 0u);
}

TEST(LocalExecutor, MissingExecutableThrowsWithContext) {
  TempDir dir;
  LocalExecutor ex(1);
  LaunchRequest r;
  r.job_id = "j1";
  r.job_dir = dir.path();
  r.argv = {"/nonexistent/rheosweep-worker"};
  try {
    ex.launch(r);
    FAIL() << "launch did not throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("job j1: cannot start /nonexistent/rheosweep-worker"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(ex.active(), 0u);
}

TEST(LocalExecutor, DestructorKillsWhatIsStillRunning) {
  TempDir dir;
  pid_t pid = 0;
  {
    LocalExecutor ex(1);
    ex.launch(sh(dir.path(), "exec sleep 300"));
    for (auto& e : ex.poll(1000ms)) {
      if (e.kind == ExecutorEvent::Kind::started) pid = static_cast<pid_t>(e.pid);
    }
    ASSERT_GT(pid, 0);
  }
  EXPECT_FALSE(alive(pid));
}

// --- Scheduler + LocalExecutor + fake worker ---------------------------------------------

namespace {

class CollectingSink final : public SchedulerSink {
 public:
  void on_launching(const ScheduledJob&, int, bool) override {}
  void on_started(const ScheduledJob&, const ExecutorEvent&) override {}
  void on_event(const ScheduledJob& job, const ParsedEvent& e) override {
    events[job.job_id].push_back(std::string(to_string(e.type)));
  }
  void on_garbage(const ScheduledJob& job, const std::string& line, const std::string&) override {
    garbage[job.job_id].push_back(line);
  }
  void on_attempt_end(const ScheduledJob& job, const AttemptEnd& end) override {
    ends[job.job_id].push_back(end);
  }
  std::map<std::string, std::vector<std::string>> events, garbage;
  std::map<std::string, std::vector<AttemptEnd>> ends;
};

ScheduledJob fake_job(const fs::path& root, const std::string& id, const std::string& mode,
                      double seconds = 0) {
  const fs::path dir = root / id;
  fs::create_directories(dir);
  JobSpec spec;
  spec.job_id = id;
  spec.N = 100;
  spec.P = 1e-4;
  spec.mu_ext = 0.2;
  spec.job_dir = dir;
  std::ofstream(dir / "JOB.json") << to_json(spec).dump(2);
  std::ofstream(dir / "fake.json") << nlohmann::json{{"mode", mode}, {"seconds", seconds}}.dump();
  return ScheduledJob{id, dir, 1, 1.0, false, {}};
}

}  // namespace

TEST(SchedulerWithFakeWorker, SucceedCrashHangGarbageArrest) {
  TempDir dir;
  LocalExecutor ex(2);
  CollectingSink sink;
  SteadyClock clock;
  SchedulerOptions o;
  o.worker_command = {RHEO_FAKE_WORKER};
  o.max_attempts = 2;
  o.backoff_initial = 10ms;
  o.timeout = std::chrono::seconds(2);
  o.kill_grace = 1000ms;
  Scheduler s(ex, sink, clock, o);
  for (const char* mode : {"succeed", "crash", "hang", "hang-hard", "garbage", "arrest", "fail",
                           "crash-once", "exit0"}) {
    s.add(fake_job(dir.path(), mode, mode));
  }
  s.run_to_completion();

  ASSERT_EQ(sink.ends["succeed"].size(), 1u);
  EXPECT_EQ(sink.ends["succeed"][0].outcome, AttemptOutcome::result);
  EXPECT_EQ(sink.ends["succeed"][0].result->status, Classification::done);
  EXPECT_TRUE(fs::exists(dir.path() / "succeed" / "series.csv"));
  EXPECT_TRUE(fs::exists(dir.path() / "succeed" / "result.json"));

  ASSERT_EQ(sink.ends["crash"].size(), 2u);  // retried once, then given up
  EXPECT_EQ(sink.ends["crash"][0].signal, SIGABRT);
  EXPECT_EQ(sink.ends["crash"][1].disposition, JobDisposition::failed);

  ASSERT_EQ(sink.ends["hang"].size(), 1u);
  EXPECT_EQ(sink.ends["hang"][0].outcome, AttemptOutcome::timeout);
  EXPECT_EQ(sink.ends["hang"][0].exit_code, kExitCheckpointed);
  ASSERT_EQ(sink.ends["hang-hard"].size(), 1u);
  EXPECT_EQ(sink.ends["hang-hard"][0].outcome, AttemptOutcome::timeout);
  EXPECT_EQ(sink.ends["hang-hard"][0].signal, SIGKILL);

  EXPECT_EQ(sink.garbage["garbage"].size(), 3u);
  EXPECT_EQ(sink.ends["garbage"][0].outcome, AttemptOutcome::result);

  EXPECT_EQ(sink.ends["arrest"][0].result->status, Classification::arrested);
  ASSERT_EQ(sink.ends["fail"].size(), 1u);
  EXPECT_EQ(sink.ends["fail"][0].outcome, AttemptOutcome::failed);
  EXPECT_NE(sink.ends["fail"][0].message.find("Lost atoms"), std::string::npos);

  ASSERT_EQ(sink.ends["crash-once"].size(), 2u);
  EXPECT_EQ(sink.ends["crash-once"][1].outcome, AttemptOutcome::result);
  ASSERT_EQ(sink.ends["exit0"].size(), 2u);
  EXPECT_EQ(sink.ends["exit0"][1].disposition, JobDisposition::failed);
}

TEST(SchedulerWithFakeWorker, StopCheckpointsAndResumeFinishes) {
  TempDir dir;
  SteadyClock clock;
  SchedulerOptions o;
  o.worker_command = {RHEO_FAKE_WORKER};
  auto j = fake_job(dir.path(), "slow", "slow", 3.0);
  {
    LocalExecutor ex(1);
    CollectingSink sink;
    Scheduler s(ex, sink, clock, o);
    s.add(j);
    // Wait for the first interval checkpoint, then stop.
    while (sink.events["slow"].size() < 2) s.step();
    s.stop();
    s.run_to_completion();
    ASSERT_EQ(sink.ends["slow"].size(), 1u);
    EXPECT_EQ(sink.ends["slow"][0].outcome, AttemptOutcome::checkpointed);
    EXPECT_EQ(sink.ends["slow"][0].disposition, JobDisposition::stopped);
  }
  LocalExecutor ex(1);
  CollectingSink sink;
  Scheduler s(ex, sink, clock, o);
  j.resume = true;
  s.add(j);
  s.run_to_completion();
  ASSERT_EQ(sink.ends["slow"].size(), 1u);
  EXPECT_EQ(sink.ends["slow"][0].outcome, AttemptOutcome::result);
  // The resumed series continues without duplicate steps.
  std::ifstream in(dir.path() / "slow" / "series.csv");
  std::string line;
  std::getline(in, line);
  std::int64_t last = 0, rows = 0;
  while (std::getline(in, line)) {
    const auto step = std::stoll(line);
    EXPECT_GT(step, last);
    last = step;
    ++rows;
  }
  EXPECT_EQ(rows, 20);
  EXPECT_EQ(last, 2000);
}

// --- Start gates (LaunchRequest::gated) ---------------------------------------------------

namespace {

/// A worker in sh that waits at its gate: prints "released" once it opens, exits 76 at EOF.
LaunchRequest gated_sh(const fs::path& dir, const std::string& after = "echo released") {
  LaunchRequest r = sh(dir, "b=$(head -c 1 <&3); [ -n \"$b\" ] || exit 76; " + after);
  r.gated = true;
  return r;
}

/// The events of ID that come within LIMIT (no exit expected).
Collected collect_for(LocalExecutor& ex, LaunchId id, std::chrono::milliseconds limit) {
  Collected c;
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    for (auto& e : ex.poll(20ms)) {
      if (e.id != id) continue;
      if (e.kind == ExecutorEvent::Kind::started) c.started = e;
      if (e.kind == ExecutorEvent::Kind::line) c.lines.push_back(e.text);
      if (e.kind == ExecutorEvent::Kind::exited) c.exited = e;
    }
  }
  return c;
}

}  // namespace

TEST(LocalExecutor, AGatedWorkerWaitsUntilReleased) {
  TempDir dir;
  LocalExecutor ex(1);
  ASSERT_TRUE(ex.supports_gated_launch());
  const LaunchId id = ex.launch(gated_sh(dir.path()));
  const Collected before = collect_for(ex, id, 300ms);
  ASSERT_TRUE(before.started);
  EXPECT_TRUE(before.lines.empty());
  EXPECT_FALSE(before.exited);
  EXPECT_TRUE(alive(static_cast<pid_t>(before.started->pid)));
  EXPECT_EQ(ex.active(), 1u);
  EXPECT_TRUE(ex.release(id));
  EXPECT_FALSE(ex.release(id));  // once
  const Collected after = run_until_exit(ex, id);
  EXPECT_EQ(after.lines, (std::vector<std::string>{"released"}));
  ASSERT_TRUE(after.exited);
  EXPECT_EQ(after.exited->exit_code, 0);
}

TEST(LocalExecutor, CancelledGateExits76) {
  TempDir dir;
  LocalExecutor ex(1);
  const LaunchId id = ex.launch(gated_sh(dir.path()));
  ex.cancel(id);
  const Collected c = run_until_exit(ex, id, 10s);
  EXPECT_TRUE(c.lines.empty());
  ASSERT_TRUE(c.exited);
  EXPECT_EQ(c.exited->exit_code, kExitNotStarted);
  EXPECT_FALSE(ex.release(id));
}

TEST(LocalExecutor, KillReachesAGatedWorker) {
  TempDir dir;
  LocalExecutor ex(1);
  const LaunchId id = ex.launch(gated_sh(dir.path()));
  ASSERT_TRUE(collect_for(ex, id, 100ms).started);
  ex.kill(id);
  const Collected c = run_until_exit(ex, id, 10s);
  ASSERT_TRUE(c.exited);
  EXPECT_EQ(c.exited->signal, SIGKILL);
}

TEST(LocalExecutor, NoOtherWorkerHoldsAGateOpen) {
  // A worker launched after a gated one must not inherit the orchestrator's end of its gate:
  // cancelling (or the orchestrator dying) must reach the gated worker while the other runs.
  TempDir dir;
  LocalExecutor ex(2);
  const LaunchId gated = ex.launch(gated_sh(dir.path()));
  LaunchRequest other = sh(dir.path(), "exec sleep 30");
  other.job_id = "other";
  const LaunchId sleeper = ex.launch(other);
  ex.cancel(gated);
  const Collected c = run_until_exit(ex, gated, 10s);
  ASSERT_TRUE(c.exited);
  EXPECT_EQ(c.exited->exit_code, kExitNotStarted);
  ex.kill(sleeper);
}

TEST(LocalExecutor, ReleasingAWorkerThatClosedItsGateFailsWithoutSigpipe) {
  TempDir dir;
  LocalExecutor ex(1);
  LaunchRequest r = sh(dir.path(), "exec 3<&-; sleep 1; exit 5");
  r.gated = true;
  const LaunchId id = ex.launch(r);
  collect_for(ex, id, 200ms);
  EXPECT_FALSE(ex.release(id));  // EPIPE; a SIGPIPE would end this test program
  const Collected c = run_until_exit(ex, id, 10s);
  ASSERT_TRUE(c.exited);
  EXPECT_EQ(c.exited->exit_code, 5);
}

TEST(LocalExecutor, FakeWorkerAtItsGateWritesNothingAndExits76WhenCancelled) {
  TempDir dir;
  const fs::path job_dir = dir.path() / "j";
  fs::create_directories(job_dir);
  JobSpec spec;
  spec.job_id = "j";
  spec.N = 100;
  spec.P = 1e-4;
  spec.mu_ext = 0.2;
  spec.job_dir = job_dir;
  std::ofstream(job_dir / "JOB.json") << to_json(spec).dump(2);
  auto listing = [&] {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(job_dir)) names.push_back(e.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  };
  LocalExecutor ex(1);
  LaunchRequest r;
  r.job_id = "j";
  r.job_dir = job_dir;
  r.argv = {RHEO_FAKE_WORKER, "--job", (job_dir / "JOB.json").string(), "--start-gate",
            std::to_string(kStartGateFd)};
  r.gated = true;
  // Cancelled: nothing printed, nothing written (worker.stderr is the executor's, empty).
  LaunchId id = ex.launch(r);
  EXPECT_FALSE(collect_for(ex, id, 300ms).exited);
  ex.cancel(id);
  Collected c = run_until_exit(ex, id, 10s);
  ASSERT_TRUE(c.exited);
  EXPECT_EQ(c.exited->exit_code, kExitNotStarted);
  EXPECT_TRUE(c.lines.empty());
  EXPECT_EQ(listing(), (std::vector<std::string>{"JOB.json", "worker.stderr"}));
  EXPECT_EQ(read_file(job_dir / "worker.stderr"), "");
  // Released: the job runs, its time counts from the release.
  ::setenv("RHEO_FAKE_SECONDS", "0.1", 1);
  id = ex.launch(r);
  std::this_thread::sleep_for(300ms);
  ASSERT_TRUE(ex.release(id));
  c = run_until_exit(ex, id, 10s);
  ::unsetenv("RHEO_FAKE_SECONDS");
  ASSERT_TRUE(c.exited);
  EXPECT_EQ(c.exited->exit_code, 0);
  ASSERT_FALSE(c.lines.empty());
  const auto hello = nlohmann::json::parse(c.lines.front());
  EXPECT_EQ(hello["event"], "hello");
  EXPECT_EQ(hello["start_gate"], true);
  const auto result = nlohmann::json::parse(c.lines.back());
  EXPECT_EQ(result["event"], "result");
  EXPECT_LT(result["wall_s"].get<double>(), 0.25);  // not the 0.3 s spent at the gate
  EXPECT_GE(result["wall_s"].get<double>(), 0.1);
}

TEST(SchedulerWithFakeWorker, PrestartedWorkersRunEveryJobOnce) {
  TempDir dir;
  LocalExecutor ex(2);
  CollectingSink sink;
  SteadyClock clock;
  SchedulerOptions o;
  o.worker_command = {RHEO_FAKE_WORKER};
  o.backoff_initial = 10ms;
  Scheduler s(ex, sink, clock, o);
  for (int i = 0; i < 12; ++i) {
    const std::string id = "j" + std::to_string(i);
    s.add(fake_job(dir.path(), id, i == 5 ? "crash-at-gate" : "succeed", 0.05));
  }
  std::size_t most_prestarted = 0;
  while (s.step()) most_prestarted = std::max(most_prestarted, s.counts().prestarted);
  EXPECT_GT(most_prestarted, 0u);
  EXPECT_LE(most_prestarted, 2u);
  EXPECT_EQ(s.counts().finished, 12u);
  for (int i = 0; i < 12; ++i) {
    const std::string id = "j" + std::to_string(i);
    ASSERT_EQ(sink.ends[id].size(), 1u) << id;  // the crash at the gate is no attempt
    EXPECT_EQ(sink.ends[id][0].outcome, AttemptOutcome::result) << id;
    std::ifstream log(dir.path() / id / "completions.log");
    std::string line;
    int completions = 0;
    while (std::getline(log, line)) ++completions;
    EXPECT_EQ(completions, 1) << id;
  }
  EXPECT_EQ(ex.active(), 0u);
}

TEST(SchedulerWithFakeWorker, StopCancelsPrestartedWorkers) {
  TempDir dir;
  LocalExecutor ex(1);
  CollectingSink sink;
  SteadyClock clock;
  SchedulerOptions o;
  o.worker_command = {RHEO_FAKE_WORKER};
  Scheduler s(ex, sink, clock, o);
  s.add(fake_job(dir.path(), "a", "slow", 5.0));
  s.add(fake_job(dir.path(), "b", "succeed", 0.0));
  const auto end = std::chrono::steady_clock::now() + 10s;
  while (s.counts().prestarted == 0 && std::chrono::steady_clock::now() < end) s.step();
  ASSERT_EQ(s.counts().prestarted, 1u);
  s.stop();
  s.run_to_completion();
  EXPECT_EQ(s.counts().stopped, 2u);
  EXPECT_TRUE(sink.ends["b"].empty());
  EXPECT_FALSE(fs::exists(dir.path() / "b" / "series.csv"));
  EXPECT_FALSE(fs::exists(dir.path() / "b" / "completions.log"));
  EXPECT_EQ(ex.active(), 0u);
}
