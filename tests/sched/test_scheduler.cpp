// Scheduler unit tests on a simulated executor: no processes, no sleeps.
#include <gtest/gtest.h>

#include "fake_executor.hpp"
#include "rheo/scheduler.hpp"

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
  o.max_attempts = 3;
  o.backoff_initial = 1000ms;
  o.backoff_factor = 2.0;
  o.backoff_max = 60000ms;
  o.kill_grace = 5000ms;
  return o;
}

Script succeed(const LaunchRequest& r, std::chrono::milliseconds d = 1000ms) {
  Script s;
  s.duration = d;
  s.lines = {result_line(r.job_id)};
  return s;
}

struct Harness {
  ManualClock clock;
  RecordingSink sink;
  FakeExecutor executor;
  Scheduler scheduler;
  Harness(int capacity, FakeExecutor::Behaviour b, SchedulerOptions o = options())
      : executor(clock, capacity, std::move(b)), scheduler(executor, sink, clock, std::move(o)) {}
};

std::vector<std::string> launch_order(const FakeExecutor& e) {
  std::vector<std::string> ids;
  for (const auto& l : e.launches) ids.push_back(l.request.job_id);
  return ids;
}

}  // namespace

TEST(Scheduler, LaunchesMostCostlyFirst) {
  Harness h(1, [](const LaunchRequest& r, int) { return succeed(r); });
  h.scheduler.add(job("small", 1));
  h.scheduler.add(job("big", 100));
  h.scheduler.add(job("mid", 10));
  h.scheduler.add(job("mid2", 10));  // equal cost: order of addition
  h.scheduler.run_to_completion();
  EXPECT_EQ(launch_order(h.executor), (std::vector<std::string>{"big", "mid", "mid2", "small"}));
  EXPECT_EQ(h.scheduler.counts().finished, 4u);
  for (const auto& [id, end] : h.sink.ends) {
    EXPECT_EQ(end.outcome, AttemptOutcome::result) << id;
    EXPECT_EQ(end.disposition, JobDisposition::finished) << id;
    ASSERT_TRUE(end.result) << id;
    EXPECT_EQ(end.result->job_id, id);
  }
}

TEST(Scheduler, ArgvCarriesJobFileAndNoShell) {
  Harness h(1, [](const LaunchRequest& r, int) { return succeed(r); });
  h.scheduler.add(job("a", 1));
  h.scheduler.run_to_completion();
  ASSERT_EQ(h.executor.launches.size(), 1u);
  EXPECT_EQ(h.executor.launches[0].request.argv,
            (std::vector<std::string>{"/bin/worker", "--job", "/jobs/a/JOB.json"}));
  EXPECT_FALSE(h.executor.launches[0].request.resume);
}

TEST(Scheduler, NeverExceedsCapacityInCores) {
  Harness h(4, [](const LaunchRequest& r, int) { return succeed(r, 1000ms); });
  for (int i = 0; i < 10; ++i) h.scheduler.add(job("one" + std::to_string(i), 1, 1));
  for (int i = 0; i < 4; ++i) h.scheduler.add(job("two" + std::to_string(i), 5, 2));
  h.scheduler.add(job("three", 50, 3));
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.executor.max_in_use, 4);
  EXPECT_EQ(h.scheduler.counts().finished, 15u);
  EXPECT_EQ(h.executor.launches.front().request.job_id, "three");
  EXPECT_EQ(h.executor.launches.front().request.cores, 3);
}

TEST(Scheduler, CostlyMultiCoreJobIsNotOvertakenByCheaperOnes) {
  Harness h(2, [](const LaunchRequest& r, int) { return succeed(r, 1000ms); });
  h.scheduler.add(job("a", 100, 1));
  h.scheduler.add(job("wide", 50, 2));
  h.scheduler.add(job("c", 1, 1));
  h.scheduler.run_to_completion();
  // "a" takes one core; "wide" needs both and waits; "c" must not slip into the free core.
  EXPECT_EQ(launch_order(h.executor), (std::vector<std::string>{"a", "wide", "c"}));
  EXPECT_EQ(h.executor.launches[1].at - h.executor.launches[0].at, 1000ms);
}

TEST(Scheduler, JobWiderThanExecutorRunsAlone) {
  Harness h(2, [](const LaunchRequest& r, int) { return succeed(r, 1000ms); });
  h.scheduler.add(job("huge", 100, 8));
  h.scheduler.add(job("b", 1, 1));
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.scheduler.counts().finished, 2u);
  EXPECT_EQ(h.executor.launches[1].at - h.executor.launches[0].at, 1000ms);
}

TEST(Scheduler, FillsSlotsAsTheyFree) {
  Harness h(2, [](const LaunchRequest& r, int) { return succeed(r, 200ms); });
  for (int i = 0; i < 10; ++i) h.scheduler.add(job("j" + std::to_string(i), 1));
  const auto t0 = h.clock.now();
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.clock.now() - t0, 1000ms);  // 10 x 0.2 s on 2 slots, no idle time
}

TEST(Scheduler, RetriesCrashWithExponentialBackoffAndResumesFromCheckpoint) {
  Harness h(1, [](const LaunchRequest& r, int n) {
    Script s;
    if (n < 3) {
      s.lines = {checkpoint_line(std::int64_t{100} * n)};
      s.signal = SIGSEGV;
      s.duration = 100ms;
    } else {
      s = succeed(r, 100ms);
    }
    return s;
  });
  h.scheduler.add(job("flaky", 1));
  h.scheduler.run_to_completion();
  auto ends = h.sink.ends_of("flaky");
  ASSERT_EQ(ends.size(), 3u);
  EXPECT_EQ(ends[0].outcome, AttemptOutcome::crashed);
  EXPECT_EQ(ends[0].disposition, JobDisposition::retry);
  EXPECT_EQ(ends[0].retry_delay, 1000ms);
  EXPECT_TRUE(ends[0].resume_next);
  EXPECT_NE(ends[0].message.find("SIGSEGV"), std::string::npos) << ends[0].message;
  EXPECT_EQ(ends[1].retry_delay, 2000ms);
  EXPECT_EQ(ends[2].outcome, AttemptOutcome::result);
  ASSERT_EQ(h.executor.launches.size(), 3u);
  EXPECT_EQ(h.executor.launches[1].at - h.executor.launches[0].at, 1100ms);
  EXPECT_EQ(h.executor.launches[2].at - h.executor.launches[1].at, 2100ms);
  EXPECT_EQ(h.executor.launches[1].request.argv.back(), "--resume");
  EXPECT_TRUE(h.executor.launches[2].request.resume);
  EXPECT_EQ(h.sink.launching[2].attempt, 3);
}

TEST(Scheduler, GivesUpAfterMaxAttempts) {
  Harness h(1, [](const LaunchRequest&, int) {
    Script s;
    s.exit_code = 1;  // no error event: a crash
    return s;
  });
  h.scheduler.add(job("bad", 1));
  h.scheduler.run_to_completion();
  auto ends = h.sink.ends_of("bad");
  ASSERT_EQ(ends.size(), 3u);
  EXPECT_EQ(ends[2].disposition, JobDisposition::failed);
  EXPECT_NE(ends[2].message.find("gave up after 3 failed attempts"), std::string::npos)
      << ends[2].message;
  EXPECT_FALSE(ends[0].resume_next);  // no checkpoint seen: start over
  EXPECT_EQ(h.scheduler.counts().failed, 1u);
}

TEST(Scheduler, BackoffDoesNotBlockOtherJobs) {
  Harness h(1, [](const LaunchRequest& r, int n) {
    if (r.job_id == "flaky" && n == 1) {
      Script s;
      s.signal = SIGKILL;
      s.duration = 10ms;
      return s;
    }
    return succeed(r, 100ms);
  });
  h.scheduler.add(job("flaky", 100));
  h.scheduler.add(job("other", 1));
  h.scheduler.run_to_completion();
  EXPECT_EQ(launch_order(h.executor), (std::vector<std::string>{"flaky", "other", "flaky"}));
}

TEST(Scheduler, NeverRetriesDeterministicOutcomes) {
  Harness h(4, [](const LaunchRequest& r, int) {
    Script s;
    if (r.job_id == "arrested") s.lines = {result_line(r.job_id, "arrested")};
    if (r.job_id == "nss") s.lines = {result_line(r.job_id, "non_simple_shear")};
    if (r.job_id == "failed_result") s.lines = {result_line(r.job_id, "failed")};
    if (r.job_id == "lammps") {
      s.lines = {error_line("lammps", "Lost atoms")};
      s.exit_code = 1;
    }
    if (r.job_id == "spec") s.exit_code = 2;
    if (r.job_id == "crash_after_result") {
      s.lines = {result_line(r.job_id, "done")};
      s.signal = SIGABRT;
    }
    return s;
  });
  for (const char* id :
       {"arrested", "nss", "failed_result", "lammps", "spec", "crash_after_result"}) {
    h.scheduler.add(job(id, 1));
  }
  h.scheduler.run_to_completion();
  for (const auto& [id, n] : h.executor.launch_counts) EXPECT_EQ(n, 1) << id;
  EXPECT_EQ(h.sink.ends_of("arrested")[0].outcome, AttemptOutcome::result);
  EXPECT_EQ(h.sink.ends_of("arrested")[0].result->status, Classification::arrested);
  EXPECT_EQ(h.sink.ends_of("crash_after_result")[0].outcome, AttemptOutcome::result);
  EXPECT_EQ(h.sink.ends_of("lammps")[0].outcome, AttemptOutcome::failed);
  EXPECT_EQ(h.sink.ends_of("lammps")[0].message, "lammps error: Lost atoms");
  EXPECT_EQ(h.sink.ends_of("spec")[0].disposition, JobDisposition::failed);
  EXPECT_EQ(h.scheduler.counts().finished, 4u);
  EXPECT_EQ(h.scheduler.counts().failed, 2u);
}

TEST(Scheduler, AResultThatDoesNotDecodeEndsTheAttemptInvalidAndFinal) {
  Harness h(2, [](const LaunchRequest& r, int) {
    Script s;
    nlohmann::json bad = {{"job_id", r.job_id},
                          {"status", "done"},
                          {"steps", 1000},
                          {"converged", true},
                          {"series_file", "series.csv"},
                          {"stats", {{"mu", {{"mean", "high"}}}}}};
    if (r.job_id == "bad_stat") s.lines = {encode_event(EventType::result, bad)};
    bad["stats"] = nlohmann::json::object();
    bad["status"] = "running";
    if (r.job_id == "bad_status") {
      // The first result counts, even though a good one follows.
      s.lines = {encode_event(EventType::result, bad), result_line(r.job_id)};
    }
    return s;
  });
  h.scheduler.add(job("bad_stat", 1));
  h.scheduler.add(job("bad_status", 1));
  h.scheduler.run_to_completion();
  for (const auto& [id, n] : h.executor.launch_counts) EXPECT_EQ(n, 1) << id;  // not retried
  const AttemptEnd stat = h.sink.ends_of("bad_stat").at(0);
  EXPECT_EQ(stat.outcome, AttemptOutcome::invalid_result);
  EXPECT_EQ(stat.disposition, JobDisposition::failed);
  EXPECT_FALSE(stat.result);
  EXPECT_EQ(stat.message, "invalid result: /stats/mu/mean: expected a number, found \"high\"");
  const AttemptEnd status = h.sink.ends_of("bad_status").at(0);
  EXPECT_EQ(status.outcome, AttemptOutcome::invalid_result);
  EXPECT_NE(status.message.find("invalid result: /status: 'running' is not a result"),
            std::string::npos)
      << status.message;
  EXPECT_EQ(h.sink.garbage.size(), 1u);  // the second result event
  EXPECT_EQ(h.scheduler.counts().failed, 2u);
}

TEST(Scheduler, ErrorKindsDecideWhetherARetryMayHelp) {
  Harness h(3, [](const LaunchRequest& r, int n) {
    if (n > 1) return succeed(r);
    Script s;
    s.exit_code = 1;
    s.lines = {error_line(r.job_id, "it went wrong")};  // the job id names the kind
    return s;
  });
  for (const char* kind : {"numeric", "checkpoint", "nonsense"}) h.scheduler.add(job(kind, 1));
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.sink.ends_of("numeric")[0].outcome, AttemptOutcome::failed);
  EXPECT_EQ(h.sink.ends_of("numeric")[0].message, "numeric error: it went wrong");
  EXPECT_EQ(h.sink.ends_of("checkpoint")[0].outcome, AttemptOutcome::crashed);
  EXPECT_EQ(h.sink.ends_of("checkpoint")[0].message,
            "checkpoint error: it went wrong; the next attempt starts afresh");
  EXPECT_EQ(h.sink.ends_of("checkpoint")[1].outcome, AttemptOutcome::result);
  // A kind this orchestrator does not know is final, named as the worker sent it.
  EXPECT_EQ(h.sink.ends_of("nonsense")[0].outcome, AttemptOutcome::failed);
  EXPECT_EQ(h.sink.ends_of("nonsense")[0].message, "nonsense error: it went wrong");
}

TEST(Scheduler, IoErrorsAndMissingResultsAreTransient) {
  Harness h(2, [](const LaunchRequest& r, int n) {
    if (n > 1) return succeed(r);
    Script s;
    if (r.job_id == "io") {
      s.lines = {error_line("io", "No space left on device")};
      s.exit_code = 1;
    }  // "silent": exits 0 without any result
    return s;
  });
  h.scheduler.add(job("io", 1));
  h.scheduler.add(job("silent", 1));
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.sink.ends_of("io")[0].disposition, JobDisposition::retry);
  EXPECT_EQ(h.sink.ends_of("silent")[0].message, "worker exited 0 without a result event");
  EXPECT_EQ(h.sink.ends_of("silent")[0].disposition, JobDisposition::retry);
  EXPECT_EQ(h.scheduler.counts().finished, 2u);
}

TEST(Scheduler, LostWorkerAndFailedLaunchAreRetried) {
  Harness h(1, [](const LaunchRequest& r, int n) {
    if (r.job_id == "lost" && n == 1) {
      Script s;
      s.exit_code = std::nullopt;
      s.transient = true;
      s.cause = ExitCause::lost;
      s.reason = "NODE_FAIL";
      return s;
    }
    return succeed(r);
  });
  h.executor.fail_launch_for["nolaunch"] = 1;
  h.scheduler.add(job("lost", 2));
  h.scheduler.add(job("nolaunch", 1));
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.sink.ends_of("lost")[0].outcome, AttemptOutcome::lost);
  EXPECT_EQ(h.sink.ends_of("lost")[0].message, "worker lost: NODE_FAIL");
  EXPECT_EQ(h.sink.ends_of("nolaunch")[0].outcome, AttemptOutcome::launch_failed);
  EXPECT_EQ(h.sink.ends_of("nolaunch")[0].disposition, JobDisposition::retry);
  EXPECT_EQ(h.scheduler.counts().finished, 2u);
}

TEST(Scheduler, EachJobIsPreparedAtItsLaunchAndARefusedOneFailsAtOnce) {
  Harness h(1, [](const LaunchRequest& r, int) { return succeed(r); });
  h.sink.refuse_prepare["broken"] = "job directory /jobs/broken: Not a directory";
  h.scheduler.add(job("a", 3));
  h.scheduler.add(job("broken", 2));
  h.scheduler.add(job("c", 1));
  // Nothing is prepared before it launches: one core, so only the costliest so far.
  h.scheduler.step();
  EXPECT_EQ(h.sink.prepared, std::vector<std::string>{"a"});
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.sink.prepared, (std::vector<std::string>{"a", "broken", "c"}));
  const auto ends = h.sink.ends_of("broken");
  ASSERT_EQ(ends.size(), 1u);  // not retried
  EXPECT_EQ(ends[0].outcome, AttemptOutcome::launch_failed);
  EXPECT_EQ(ends[0].disposition, JobDisposition::failed);
  EXPECT_EQ(ends[0].message, "job directory /jobs/broken: Not a directory");
  EXPECT_EQ(launch_order(h.executor), (std::vector<std::string>{"a", "c"}));
  EXPECT_EQ(h.scheduler.counts().finished, 2u);
  EXPECT_EQ(h.scheduler.counts().failed, 1u);
}

TEST(Scheduler, TimeoutTerminatesThenCountsAsTimeoutWithoutRetry) {
  auto o = options();
  o.timeout = std::chrono::seconds(60);
  Harness h(
      1,
      [](const LaunchRequest&, int) {
        Script s;
        s.hang = true;
        return s;
      },
      o);
  h.scheduler.add(job("slow", 1));
  const auto t0 = h.clock.now();
  h.scheduler.run_to_completion();
  ASSERT_EQ(h.executor.terminated.size(), 1u);
  EXPECT_TRUE(h.executor.killed.empty());  // checkpointed within the grace period
  auto ends = h.sink.ends_of("slow");
  ASSERT_EQ(ends.size(), 1u);
  EXPECT_EQ(ends[0].outcome, AttemptOutcome::timeout);
  EXPECT_EQ(ends[0].disposition, JobDisposition::failed);
  EXPECT_EQ(ends[0].exit_code, kExitCheckpointed);
  EXPECT_NE(ends[0].message.find("exceeded 60 s"), std::string::npos) << ends[0].message;
  EXPECT_EQ(h.clock.now() - t0, 60010ms);
  EXPECT_EQ(h.executor.launch_counts["slow"], 1);
}

TEST(Scheduler, TimeoutKillsAWorkerThatIgnoresSigterm) {
  auto o = options();
  o.timeout = std::chrono::seconds(10);
  Harness h(
      1,
      [](const LaunchRequest&, int) {
        Script s;
        s.hang = true;
        s.checkpoint_on_term = false;
        return s;
      },
      o);
  h.scheduler.add(job("stubborn", 1));
  const auto t0 = h.clock.now();
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.executor.killed.size(), 1u);
  EXPECT_EQ(h.clock.now() - t0, 15000ms);  // timeout + grace
  EXPECT_EQ(h.sink.ends_of("stubborn")[0].outcome, AttemptOutcome::timeout);
  EXPECT_EQ(h.sink.ends_of("stubborn")[0].signal, SIGKILL);
}

TEST(Scheduler, ExternallyCheckpointedWorkerIsResumedAtOnce) {
  Harness h(1, [](const LaunchRequest& r, int n) {
    if (n == 1) {
      Script s;
      s.lines = {checkpoint_line(300)};
      s.exit_code = kExitCheckpointed;
      return s;
    }
    return succeed(r);
  });
  h.scheduler.add(job("a", 1));
  h.scheduler.run_to_completion();
  auto ends = h.sink.ends_of("a");
  ASSERT_EQ(ends.size(), 2u);
  EXPECT_EQ(ends[0].outcome, AttemptOutcome::checkpointed);
  EXPECT_EQ(ends[0].disposition, JobDisposition::retry);
  EXPECT_EQ(ends[0].retry_delay, 0ms);
  EXPECT_TRUE(h.executor.launches[1].request.resume);
  EXPECT_EQ(ends[1].outcome, AttemptOutcome::result);
}

TEST(Scheduler, InitialResumeFlagIsPassedOn) {
  Harness h(1, [](const LaunchRequest& r, int) { return succeed(r); });
  auto j = job("a", 1);
  j.resume = true;
  h.scheduler.add(j);
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.executor.launches[0].request.argv.back(), "--resume");
  EXPECT_TRUE(h.sink.launching[0].resume);
}

TEST(Scheduler, StopTerminatesRunningAndLaunchesNothingMore) {
  Harness h(2, [](const LaunchRequest&, int) {
    Script s;
    s.hang = true;
    return s;
  });
  for (int i = 0; i < 5; ++i) h.scheduler.add(job("j" + std::to_string(i), 1));
  h.scheduler.step();
  ASSERT_EQ(h.executor.launches.size(), 2u);
  h.scheduler.stop();
  EXPECT_EQ(h.executor.terminated.size(), 2u);
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.executor.launches.size(), 2u);
  ASSERT_EQ(h.sink.ends.size(), 2u);
  for (const auto& [id, end] : h.sink.ends) {
    EXPECT_EQ(end.outcome, AttemptOutcome::checkpointed) << id;
    EXPECT_EQ(end.disposition, JobDisposition::stopped) << id;
  }
  EXPECT_EQ(h.scheduler.counts().stopped, 5u);
}

TEST(Scheduler, SecondStopKillsAtOnce) {
  Harness h(1, [](const LaunchRequest&, int) {
    Script s;
    s.hang = true;
    s.checkpoint_on_term = false;
    return s;
  });
  h.scheduler.add(job("a", 1));
  h.scheduler.step();
  h.scheduler.stop();
  h.scheduler.stop();
  const auto t0 = h.clock.now();
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.executor.killed.size(), 1u);
  EXPECT_EQ(h.clock.now(), t0);
  EXPECT_EQ(h.sink.ends[0].second.outcome, AttemptOutcome::interrupted);
  EXPECT_EQ(h.sink.ends[0].second.disposition, JobDisposition::stopped);
}

TEST(Scheduler, GarbageLinesAreReportedNotFatal) {
  Harness h(1, [](const LaunchRequest& r, int) {
    Script s;
    s.lines = {
        "Segmentation fault?", "{\"v\":1,\"event\":\"nonsense\"}",
        encode_event(
            EventType::progress,
            {{"step", 1}, {"strain", 0.0}, {"phi", 0.5}, {"I", 0.1}, {"mu", 0.2}, {"Z", 4.0}}),
        result_line(r.job_id), result_line(r.job_id, "arrested")};
    return s;
  });
  h.scheduler.add(job("a", 1));
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.sink.garbage.size(), 3u);  // two bad lines and the duplicate result
  ASSERT_EQ(h.sink.events.size(), 1u);
  EXPECT_EQ(h.sink.events[0].second, "progress");
  EXPECT_EQ(h.sink.ends[0].second.result->status, Classification::done);  // the first counts
}

TEST(Scheduler, EndsAsSoonAsTheLastJobExits) {
  Harness h(1, [](const LaunchRequest& r, int) { return succeed(r, 100ms); });
  h.scheduler.add(job("a", 1));
  const auto t0 = h.clock.now();
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.clock.now() - t0, 100ms);
  EXPECT_EQ(h.executor.active(), 0u);
}

TEST(Scheduler, RejectsDuplicateJobsAndBadCores) {
  Harness h(1, [](const LaunchRequest& r, int) { return succeed(r); });
  h.scheduler.add(job("a", 1));
  EXPECT_THROW(h.scheduler.add(job("a", 2)), std::invalid_argument);
  EXPECT_THROW(h.scheduler.add(job("b", 1, 0)), std::invalid_argument);
}

TEST(Scheduler, AdoptedWorkerCountsAsRunningAndIsRecorded) {
  ManualClock clock;
  RecordingSink sink;
  FakeExecutor executor(clock, 2, [](const LaunchRequest& r, int) { return succeed(r, 1000ms); });
  Scheduler scheduler(executor, sink, clock, options());
  // An executor re-attaches a worker of an earlier orchestrator: here, a launch made directly.
  LaunchRequest earlier;
  earlier.job_id = "adopted";
  earlier.cores = 2;
  const LaunchId id = executor.launch(earlier);
  scheduler.adopt(ScheduledJob{"adopted", "/jobs/adopted", 2, 1.0, true, {}}, id, 1);
  scheduler.add(job("next", 100));
  EXPECT_THROW(scheduler.add(job("adopted", 1)), std::invalid_argument);
  scheduler.run_to_completion();
  // "next" waited for the adopted worker's two cores.
  ASSERT_EQ(executor.launches.size(), 2u);
  EXPECT_EQ(executor.launches[1].at - executor.launches[0].at, 1000ms);
  ASSERT_EQ(sink.ends_of("adopted").size(), 1u);
  EXPECT_EQ(sink.ends_of("adopted")[0].outcome, AttemptOutcome::result);
  EXPECT_TRUE(sink.launching.size() == 1 && sink.launching[0].job_id == "next");
}

TEST(Scheduler, TimeoutLeftToTheExecutorIsPassedOnNotEnforced) {
  auto o = options();
  o.timeout = std::chrono::seconds(5);
  o.enforce_timeout = false;
  Harness h(
      1,
      [](const LaunchRequest& r, int) {
        Script s;
        s.duration = 10000ms;
        if (r.timeout && *r.timeout == std::chrono::seconds(5)) {  // the executor's own limit
          s.duration = 5000ms;
          s.exit_code = std::nullopt;
          s.signal = SIGTERM;
          s.cause = ExitCause::time_limit;
          s.reason = "Slurm TIMEOUT (time limit 00:00:05)";
        }
        return s;
      },
      o);
  h.scheduler.add(job("a", 1));
  h.scheduler.run_to_completion();
  EXPECT_TRUE(h.executor.terminated.empty());
  ASSERT_EQ(h.sink.ends.size(), 1u);
  EXPECT_EQ(h.sink.ends[0].second.outcome, AttemptOutcome::timeout);
  EXPECT_EQ(h.sink.ends[0].second.disposition, JobDisposition::failed);
}

TEST(Scheduler, TheExitCauseDecidesATimeoutNotTheWordsOfTheReason) {
  // The wording is for people: a reason that mentions a timeout is not one, and a time limit
  // with no words at all is.
  Harness h(1, [](const LaunchRequest& r, int n) {
    Script s;
    if (r.job_id == "worded" && n == 1) {
      s.exit_code = std::nullopt;
      s.signal = SIGKILL;
      s.cause = ExitCause::stopped;
      s.reason = "Slurm NODE_FAIL (network timeout talking to the node)";
      return s;
    }
    if (r.job_id == "silent" && n == 1) {
      s.exit_code = std::nullopt;
      s.signal = SIGTERM;
      s.cause = ExitCause::time_limit;
      return s;
    }
    return succeed(r);
  });
  h.scheduler.add(job("worded", 1));
  h.scheduler.add(job("silent", 1));
  h.scheduler.run_to_completion();
  const auto worded = h.sink.ends_of("worded");
  ASSERT_GE(worded.size(), 1u);
  EXPECT_EQ(worded[0].outcome, AttemptOutcome::crashed) << worded[0].message;
  EXPECT_NE(worded[0].message.find("NODE_FAIL"), std::string::npos) << worded[0].message;
  const auto silent = h.sink.ends_of("silent");
  ASSERT_EQ(silent.size(), 1u);
  EXPECT_EQ(silent[0].outcome, AttemptOutcome::timeout) << silent[0].message;
}

TEST(Scheduler, CheckpointedTimeSlicesAreProgressNotFailures) {
  // Five slices that each checkpoint and exit 75 (a Slurm time limit), then the result: more
  // launches than max_attempts, none of them a failure.
  Harness h(1, [](const LaunchRequest& r, int n) {
    if (n <= 5) {
      Script s;
      s.lines = {checkpoint_line(std::int64_t{1000} * n)};
      s.exit_code = kExitCheckpointed;
      s.reason = "Slurm time limit 00:10:00 near: SIGTERM, worker checkpointed (exit 75): resume";
      return s;
    }
    return succeed(r);
  });
  h.scheduler.add(job("long", 1));
  h.scheduler.run_to_completion();
  auto ends = h.sink.ends_of("long");
  ASSERT_EQ(ends.size(), 6u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(ends[i].outcome, AttemptOutcome::checkpointed);
    EXPECT_EQ(ends[i].disposition, JobDisposition::retry);
    EXPECT_TRUE(ends[i].resume_next);
  }
  EXPECT_EQ(ends[5].outcome, AttemptOutcome::result);
}

TEST(Scheduler, Exit75WithoutNewCheckpointCountsAsFailure) {
  Harness h(1, [](const LaunchRequest&, int) {
    Script s;
    s.exit_code = kExitCheckpointed;  // claims a checkpoint but reported none
    return s;
  });
  h.scheduler.add(job("stuck", 1));
  h.scheduler.run_to_completion();
  auto ends = h.sink.ends_of("stuck");
  ASSERT_EQ(ends.size(), 3u);
  EXPECT_EQ(ends[2].disposition, JobDisposition::failed);
}

TEST(Scheduler, Exit75RepeatingTheSameCheckpointStepIsNoProgress) {
  // Issue 17: a worker that prints the same checkpoint (same step) and exits 75 was relaunched
  // at once, forever. The first checkpoint at step 500 is progress; the repeats are failures,
  // retried with backoff and given up after max_attempts.
  Harness h(1, [](const LaunchRequest&, int) {
    Script s;
    s.lines = {checkpoint_line(500)};
    s.exit_code = kExitCheckpointed;
    return s;
  });
  h.scheduler.add(job("same-step", 1));
  h.scheduler.run_to_completion();
  auto ends = h.sink.ends_of("same-step");
  ASSERT_EQ(ends.size(), 4u);  // 1 with progress + 3 failed attempts (max_attempts 3)
  EXPECT_EQ(ends[0].disposition, JobDisposition::retry);
  EXPECT_EQ(ends[0].retry_delay, 0ms);
  EXPECT_GT(ends[1].retry_delay, 0ms);
  EXPECT_GT(ends[2].retry_delay, ends[1].retry_delay);
  EXPECT_NE(ends[1].message.find("no checkpoint past step 500"), std::string::npos)
      << ends[1].message;
  EXPECT_EQ(ends[3].disposition, JobDisposition::failed);
  EXPECT_NE(ends[3].message.find("gave up after 3 failed attempts"), std::string::npos)
      << ends[3].message;
}

TEST(Scheduler, ACheckpointAtOrBeforeTheKnownStepIsNoProgress) {
  // The database knows a checkpoint at step 800: a worker that checkpoints at 800 (or earlier)
  // and exits 75 made no progress, under --max-attempts 1 it fails at once.
  SchedulerOptions o = options();
  o.max_attempts = 1;
  Harness h(
      1,
      [](const LaunchRequest&, int n) {
        Script s;
        s.lines = {checkpoint_line(n == 1 ? 800 : 700)};
        s.exit_code = kExitCheckpointed;
        return s;
      },
      o);
  auto j = job("known", 1);
  j.resume = true;
  j.checkpoint_step = 800;
  h.scheduler.add(j);
  h.scheduler.run_to_completion();
  auto ends = h.sink.ends_of("known");
  ASSERT_EQ(ends.size(), 1u);
  EXPECT_EQ(ends[0].disposition, JobDisposition::failed);
}

TEST(Scheduler, LauncherIsPrependedToTheWorkerCommand) {
  Harness h(4, [](const LaunchRequest& r, int) { return succeed(r); });
  auto j = job("mpi", 1, 4);
  j.launcher = {"/usr/bin/mpirun", "-np", "4"};
  h.scheduler.add(j);
  h.scheduler.run_to_completion();
  EXPECT_EQ(h.executor.launches[0].request.argv,
            (std::vector<std::string>{"/usr/bin/mpirun", "-np", "4", "/bin/worker", "--job",
                                      "/jobs/mpi/JOB.json"}));
}
