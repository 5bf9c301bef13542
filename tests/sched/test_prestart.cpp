// Prestart (rheo/scheduler.hpp, "Prestart"): workers launched held at a start gate while every
// core is busy, released when one frees. Simulated executor and clock: no processes, no sleeps.
#include <gtest/gtest.h>

#include <algorithm>

#include "fake_executor.hpp"
#include "rheo/scheduler.hpp"
#include "rheo/start_gate.hpp"

using namespace rheo;
using namespace rheo::testing;
using namespace std::chrono_literals;

namespace {

ScheduledJob job(const std::string& id, double cost, int cores = 1) {
  return ScheduledJob{id, "/jobs/" + id, cores, cost, false, {}};
}

SchedulerOptions options() {
  SchedulerOptions o;
  o.worker_command = {"/bin/worker"};
  o.backoff_initial = 1000ms;
  o.kill_grace = 5000ms;
  return o;
}

/// A worker that says hello (taking --start-gate or not) and reports a result after D, LEAD
/// before its exit (0: in the same poll as the exit).
Script gate_worker(const LaunchRequest& r, std::chrono::milliseconds d = 1000ms,
                   bool takes_gate = true, std::chrono::milliseconds lead = 0ms) {
  Script s;
  s.duration = d;
  s.lines = {hello_line(takes_gate)};
  s.closing_lines = {result_line(r.job_id)};
  s.closing_lead = lead;
  return s;
}

/// A worker that says hello (taking --start-gate) and never finishes by itself.
Script hanging_worker() {
  Script s;
  s.hang = true;
  s.lines = {hello_line()};
  return s;
}

struct Harness {
  ManualClock clock;
  RecordingSink sink;
  FakeExecutor executor;
  Scheduler scheduler;
  Harness(int capacity, FakeExecutor::Behaviour b, SchedulerOptions o = options())
      : executor(clock, capacity, std::move(b)), scheduler(executor, sink, clock, std::move(o)) {
    executor.gated_launches = true;
  }
  /// Steps until the first hello (at the first launch) has been seen.
  void start() {
    scheduler.step();
    scheduler.step();
  }
};

bool gated(const FakeExecutor::Launch& l) {
  const auto& a = l.request.argv;
  return l.request.gated && a.size() >= 2 && a[a.size() - 2] == "--start-gate" &&
         a.back() == std::to_string(kStartGateFd);
}

std::size_t gated_launches(const FakeExecutor& e) {
  return static_cast<std::size_t>(std::count_if(e.launches.begin(), e.launches.end(), gated));
}

std::size_t count(const std::vector<std::string>& v, const std::string& x) {
  return static_cast<std::size_t>(std::count(v.begin(), v.end(), x));
}

}  // namespace

TEST(Prestart, OnlyWhenEveryCoreIsBusy) {
  Harness h(3, [](const LaunchRequest& r, int) { return gate_worker(r); });
  h.scheduler.add(job("a", 2));
  h.scheduler.add(job("b", 1));
  h.scheduler.run_to_completion();
  EXPECT_EQ(gated_launches(h.executor), 0u);  // a core was always free
  EXPECT_EQ(h.scheduler.counts().finished, 2u);
}

TEST(Prestart, NextJobsAreLaunchedGatedOneAtMostPerRunningJob) {
  Harness h(2, [](const LaunchRequest& r, int) { return gate_worker(r); });
  for (int i = 0; i < 6; ++i) h.scheduler.add(job("j" + std::to_string(i), 10.0 - i));
  h.start();
  ASSERT_EQ(h.executor.launches.size(), 4u);
  EXPECT_FALSE(gated(h.executor.launches[0]));
  EXPECT_FALSE(gated(h.executor.launches[1]));
  EXPECT_TRUE(gated(h.executor.launches[2]));
  EXPECT_TRUE(gated(h.executor.launches[3]));
  // In cost order; their JOB.json is written now, their attempts are not recorded yet.
  EXPECT_EQ(h.executor.launches[2].request.job_id, "j2");
  EXPECT_EQ(h.executor.launches[3].request.job_id, "j3");
  EXPECT_EQ(count(h.sink.prepared, "j2"), 1u);
  EXPECT_EQ(h.sink.launching.size(), 2u);
  const auto c = h.scheduler.counts();
  EXPECT_EQ(c.running, 2u);
  EXPECT_EQ(c.prestarted, 2u);
  EXPECT_EQ(c.queued, 4u);
  EXPECT_EQ(c.cores_busy, 2);
}

TEST(Prestart, NotBeforeAWorkerSaidItTakesTheGate) {
  Harness h(1, [](const LaunchRequest& r, int) { return gate_worker(r, 1000ms, false); });
  for (int i = 0; i < 4; ++i) h.scheduler.add(job("j" + std::to_string(i), 1));
  h.scheduler.run_to_completion();
  EXPECT_EQ(gated_launches(h.executor), 0u);
  EXPECT_EQ(h.scheduler.counts().finished, 4u);
}

TEST(Prestart, ReleasedWhenTheSlotFreesWithNoIdleTimeAndOneAttemptEach) {
  Harness h(2, [](const LaunchRequest& r, int) { return gate_worker(r, 200ms); });
  for (int i = 0; i < 10; ++i) h.scheduler.add(job("j" + std::to_string(i), 1));
  const auto t0 = h.clock.now();
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.clock.now() - t0, 1000ms);
  EXPECT_EQ(h.scheduler.counts().finished, 10u);
  EXPECT_EQ(h.executor.max_in_use, 2);
  EXPECT_EQ(gated_launches(h.executor), 8u);
  EXPECT_EQ(h.executor.released.size(), 8u);
  EXPECT_TRUE(h.executor.cancelled.empty());
  for (int i = 0; i < 10; ++i) {
    const std::string id = "j" + std::to_string(i);
    EXPECT_EQ(h.executor.launch_counts[id], 1) << id;
    ASSERT_EQ(h.sink.ends_of(id).size(), 1u) << id;
    EXPECT_EQ(h.sink.ends_of(id)[0].attempt, 1) << id;
    EXPECT_EQ(count(h.sink.started, id), 1u) << id;  // pid and host recorded once
  }
}

TEST(Prestart, AttemptIsRecordedAtReleaseBeforeTheFreedJobsEnd) {
  Harness h(1, [](const LaunchRequest& r, int) { return gate_worker(r); });
  h.scheduler.add(job("a", 2));
  h.scheduler.add(job("b", 1));
  h.start();
  EXPECT_EQ(h.sink.log, (std::vector<std::string>{"launching a"}));
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.sink.log, (std::vector<std::string>{"launching a", "launching b", "end a", "end b"}));
}

TEST(Prestart, TimeoutCountsFromTheRelease) {
  auto o = options();
  o.timeout = std::chrono::seconds(2);
  Harness h(
      1, [](const LaunchRequest& r, int) { return gate_worker(r, 1500ms); }, o);
  h.scheduler.add(job("a", 2));
  h.scheduler.add(job("b", 1));  // prestarted at 0 s, released at 1.5 s, done at 3 s
  h.scheduler.run_to_completion();
  EXPECT_EQ(gated_launches(h.executor), 1u);
  EXPECT_TRUE(h.executor.terminated.empty());
  EXPECT_EQ(h.scheduler.counts().finished, 2u);
}

TEST(Prestart, NoneForMultiCoreOrMpiJobsNorPastThem) {
  Harness h(2, [](const LaunchRequest& r, int) { return gate_worker(r); });
  h.scheduler.add(job("a", 100));
  h.scheduler.add(job("b", 90));
  h.scheduler.add(job("wide", 50, 2));
  h.scheduler.add(job("c", 1));
  ScheduledJob mpi = job("mpi", 0.5);
  mpi.launcher = {"/usr/bin/mpirun", "-np", "1"};
  h.scheduler.add(mpi);
  h.start();
  EXPECT_EQ(h.executor.launches.size(), 2u);  // "wide" is next: no prestart, "c" waits behind it
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.scheduler.counts().finished, 5u);
  // While "wide" runs, "c" is next and is prestarted; "mpi" never is.
  std::vector<std::string> gated_ids;
  for (const auto& l : h.executor.launches) {
    if (gated(l)) gated_ids.push_back(l.request.job_id);
  }
  EXPECT_EQ(gated_ids, (std::vector<std::string>{"c"}));
}

TEST(Prestart, StopCancelsTheGatesAndLeavesTheJobsPendingWithoutAttempts) {
  Harness h(1, [](const LaunchRequest&, int) { return hanging_worker(); });
  h.scheduler.add(job("a", 2));
  h.scheduler.add(job("b", 1));
  h.start();
  ASSERT_EQ(gated_launches(h.executor), 1u);
  const LaunchId b = h.executor.launches[1].id;
  h.scheduler.stop();
  EXPECT_EQ(h.executor.cancelled, (std::vector<LaunchId>{b}));
  h.scheduler.run_to_completion();
  EXPECT_TRUE(h.executor.released.empty());
  EXPECT_EQ(h.scheduler.counts().stopped, 2u);
  EXPECT_EQ(h.sink.log, (std::vector<std::string>{"launching a", "end a"}));
  EXPECT_EQ(h.executor.active(), 0u);
}

TEST(Prestart, SecondStopKillsAGatedWorkerThatDoesNotExit) {
  Harness h(1, [](const LaunchRequest&, int) { return hanging_worker(); });
  h.scheduler.add(job("a", 2));
  h.scheduler.add(job("b", 1));
  h.start();
  const LaunchId b = h.executor.launches[1].id;
  h.scheduler.stop();
  h.scheduler.stop();  // before the exit of its closed gate was seen
  EXPECT_NE(std::find(h.executor.killed.begin(), h.executor.killed.end(), b),
            h.executor.killed.end());
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.scheduler.counts().stopped, 2u);
}

TEST(Prestart, AWorkerThatDiesAtItsGateLeavesNoAttemptAndItsJobRunsUngated) {
  Harness h(1, [](const LaunchRequest& r, int) { return gate_worker(r); });
  h.executor.die_at_gate["b"] = 1;
  h.scheduler.add(job("a", 2));
  h.scheduler.add(job("b", 1));
  h.scheduler.add(job("c", 0.5));
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.scheduler.counts().finished, 3u);
  EXPECT_EQ(h.executor.launch_counts["b"], 2);
  ASSERT_EQ(h.sink.ends_of("b").size(), 1u);
  EXPECT_EQ(h.sink.ends_of("b")[0].attempt, 1);
  EXPECT_EQ(h.sink.ends_of("b")[0].outcome, AttemptOutcome::result);
  std::vector<bool> b_gated;
  for (const auto& l : h.executor.launches) {
    if (l.request.job_id == "b") b_gated.push_back(gated(l));
  }
  EXPECT_EQ(b_gated, (std::vector<bool>{true, false}));
}

TEST(Prestart, AFailureOfTheUngatedRelaunchIsAnAttempt) {
  Harness h(1, [](const LaunchRequest& r, int n) {
    if (r.job_id == "b" && n == 2) {
      Script s;
      s.duration = 100ms;
      s.signal = SIGSEGV;
      return s;
    }
    return gate_worker(r);
  });
  h.executor.die_at_gate["b"] = 1;
  h.scheduler.add(job("a", 2));
  h.scheduler.add(job("b", 1));
  h.scheduler.run_to_completion();
  const auto ends = h.sink.ends_of("b");
  ASSERT_EQ(ends.size(), 2u);
  EXPECT_EQ(ends[0].outcome, AttemptOutcome::crashed);
  EXPECT_EQ(ends[0].disposition, JobDisposition::retry);
  EXPECT_EQ(ends[1].outcome, AttemptOutcome::result);
}

TEST(Prestart, AGateClosedBeforeTheSlotFreesIsADeathAtTheGate) {
  Harness h(1, [](const LaunchRequest& r, int) { return gate_worker(r); });
  h.scheduler.add(job("a", 2));
  h.scheduler.add(job("b", 1));
  h.start();
  h.executor.cancel(h.executor.launches[1].id);  // behind the scheduler's back: exits 76
  h.scheduler.run_to_completion();
  ASSERT_EQ(h.sink.ends_of("b").size(), 1u);
  EXPECT_EQ(h.sink.ends_of("b")[0].outcome, AttemptOutcome::result);
  EXPECT_EQ(h.executor.launch_counts["b"], 2);
}

TEST(Prestart, AGateThatCannotBeOpenedEndsAsACrashedAttempt) {
  Harness h(1, [](const LaunchRequest& r, int) { return gate_worker(r); });
  h.executor.fail_release_for["b"] = 1;  // gone between the last poll and the release
  h.scheduler.add(job("a", 2));
  h.scheduler.add(job("b", 1));
  h.scheduler.run_to_completion();
  const auto ends = h.sink.ends_of("b");
  ASSERT_EQ(ends.size(), 2u);
  EXPECT_EQ(ends[0].outcome, AttemptOutcome::crashed);
  EXPECT_EQ(ends[0].exit_code, kExitNotStarted);
  EXPECT_NE(ends[0].message.find("start gate could not be opened"), std::string::npos)
      << ends[0].message;
  EXPECT_EQ(ends[0].disposition, JobDisposition::retry);
  EXPECT_EQ(ends[1].outcome, AttemptOutcome::result);
}

TEST(Prestart, MixedJobsNeverExceedTheCoresAndEachFinishesOnce) {
  Harness h(4, [](const LaunchRequest& r, int) {
    return gate_worker(r, std::chrono::milliseconds(100 + 37 * (r.job_id.size() % 5)));
  });
  for (int i = 0; i < 30; ++i) h.scheduler.add(job("one" + std::to_string(i), i % 7));
  for (int i = 0; i < 5; ++i) h.scheduler.add(job("two" + std::to_string(i), 3.5, 2));
  h.scheduler.run_to_completion();
  EXPECT_LE(h.executor.max_in_use, 4);
  EXPECT_EQ(h.scheduler.counts().finished, 35u);
  EXPECT_GT(gated_launches(h.executor), 0u);
  EXPECT_EQ(h.sink.ends.size(), 35u);
}

TEST(Prestart, NotInTheStepThatReleasedOne) {
  Harness h(1, [](const LaunchRequest& r, int) { return gate_worker(r); });
  h.scheduler.add(job("a", 3));
  h.scheduler.add(job("b", 2));
  h.scheduler.add(job("c", 1));
  h.start();
  ASSERT_EQ(h.executor.launches.size(), 2u);  // a runs, b waits at its gate
  while (h.executor.released.empty()) h.scheduler.step();
  // c's exec and loading would compete with b's start: not now, at b's first event.
  EXPECT_EQ(h.executor.launches.size(), 2u);
  h.scheduler.step();
  ASSERT_EQ(h.executor.launches.size(), 3u);
  EXPECT_TRUE(gated(h.executor.launches[2]));
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.scheduler.counts().finished, 3u);
}

TEST(Prestart, AResultLendsItsCoreToTheNextWorkerBeforeTheExit) {
  // 1 core, jobs of 100 ms whose result comes 2 ms before their exit: each next worker starts
  // at its predecessor's result, not at its exit.
  Harness h(1, [](const LaunchRequest& r, int) { return gate_worker(r, 100ms, true, 2ms); });
  for (int i = 0; i < 4; ++i) h.scheduler.add(job("j" + std::to_string(i), 1));
  const auto t0 = h.clock.now();
  std::size_t most_running = 0;  // what the progress line shows: never the finishing worker
  while (h.scheduler.step()) most_running = std::max(most_running, h.scheduler.counts().running);
  EXPECT_EQ(most_running, 1u);
  EXPECT_EQ(h.scheduler.counts().finished, 4u);
  EXPECT_EQ(h.sink.launching.size(), 4u);  // one attempt each
  EXPECT_EQ(h.sink.ends.size(), 4u);
  for (const auto& [id, end] : h.sink.ends) EXPECT_EQ(end.outcome, AttemptOutcome::result) << id;
  // Four runs of 100 ms, three of them started 2 ms early.
  EXPECT_EQ(h.clock.now() - t0, 4 * 100ms - 3 * 2ms);
  EXPECT_EQ(h.executor.max_in_use, 2);  // the finishing worker and the next, for 2 ms
  EXPECT_EQ(h.scheduler.counts().cores_busy, 0);
}

TEST(Prestart, ALentCoreIsNotGivenOutAgainAtTheExitButAnotherExitsCoreIs) {
  // 2 cores. j0 lends its core at its result; when j0 and j1 then exit in the same poll, only
  // j1's core is free for the next prestarted worker.
  Harness h(2, [](const LaunchRequest& r, int) {
    if (r.job_id == "j0") return gate_worker(r, 100ms, true, 10ms);
    if (r.job_id == "j1") return gate_worker(r, 100ms);
    return gate_worker(r, 50ms);
  });
  for (int i = 0; i < 6; ++i) h.scheduler.add(job("j" + std::to_string(i), 10.0 - i));
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.scheduler.counts().finished, 6u);
  EXPECT_EQ(h.sink.launching.size(), 6u);
  EXPECT_LE(h.executor.max_in_use, 3);  // never more than one lent core at a time here
  EXPECT_EQ(h.scheduler.counts().cores_busy, 0);
}

TEST(Prestart, NoCoreIsLentOnceTheRunIsStopping) {
  Harness h(1, [](const LaunchRequest& r, int) { return gate_worker(r, 100ms, true, 50ms); });
  for (int i = 0; i < 3; ++i) h.scheduler.add(job("j" + std::to_string(i), 1));
  h.start();  // j0 runs, j1 is prestarted
  ASSERT_EQ(gated_launches(h.executor), 1u);
  h.scheduler.stop();
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.executor.released.size(), 0u);  // j1's gate was closed, never opened
  EXPECT_EQ(h.sink.launching.size(), 1u);
}
