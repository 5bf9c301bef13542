// run_controls: the command line wins over the campaign's backend.local, which wins over the
// defaults. And what a launch request carries.
#include <gtest/gtest.h>

#include "fake_executor.hpp"
#include "rheo/runner.hpp"
#include "rheo/scheduler.hpp"

using namespace rheo;
using namespace std::chrono_literals;

TEST(RunControls, DefaultsWhenNeitherTheCampaignNorTheCommandLineSaysAnything) {
  const RunControls c = run_controls(RunOptions{}, LocalSettings{});
  EXPECT_EQ(c.max_attempts, 3);
  EXPECT_EQ(c.timeout, std::nullopt);
  EXPECT_EQ(c.backoff_initial, 2000ms);
}

TEST(RunControls, TheCampaignReplacesTheDefaults) {
  LocalSettings local;
  local.max_attempts = 1;
  local.job_timeout = 86400s;
  local.retry_backoff = 30000ms;
  const RunControls c = run_controls(RunOptions{}, local);
  EXPECT_EQ(c.max_attempts, 1);
  EXPECT_EQ(c.timeout, 86400s);
  EXPECT_EQ(c.backoff_initial, 30000ms);
}

TEST(RunControls, TheCommandLineWinsOverTheCampaign) {
  LocalSettings local;
  local.max_attempts = 1;
  local.job_timeout = 86400s;
  local.retry_backoff = 30000ms;
  RunOptions options;
  options.max_attempts = 5;
  options.timeout = 10s;
  options.backoff_initial = 0ms;
  const RunControls c = run_controls(options, local);
  EXPECT_EQ(c.max_attempts, 5);
  EXPECT_EQ(c.timeout, 10s);
  EXPECT_EQ(c.backoff_initial, 0ms);
}

// What the scheduler hands to the executor: the job's N and ranks travel in the LaunchRequest,
// so no executor has to read JOB.json back.
TEST(LaunchRequest, CarriesTheJobsParticlesAndRanks) {
  rheo::testing::ManualClock clock;
  rheo::testing::RecordingSink sink;
  rheo::testing::FakeExecutor executor(clock, 8, [](const LaunchRequest& r, int) {
    rheo::testing::Script s;
    s.lines = {rheo::testing::result_line(r.job_id)};
    return s;
  });
  SchedulerOptions options;
  options.worker_command = {"/bin/worker"};
  Scheduler scheduler(executor, sink, clock, options);
  scheduler.add(ScheduledJob{"big", "/jobs/big", 4, 10.0, false, {}, 100000, 4});
  scheduler.run_to_completion();
  ASSERT_EQ(executor.launches.size(), 1u);
  const LaunchRequest& request = executor.launches[0].request;
  EXPECT_EQ(request.N, 100000);
  EXPECT_EQ(request.ranks, 4);
  EXPECT_EQ(request.cores, 4);
}
