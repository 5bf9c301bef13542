// run_controls: the command line wins over the campaign's backend.local, which wins over the
// defaults.
#include <gtest/gtest.h>

#include "rheo/runner.hpp"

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
