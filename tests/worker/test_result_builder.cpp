// What a finished run reports (worker/src/result_builder.hpp).
#include <gtest/gtest.h>

#include "result_builder.hpp"

namespace rheo::worker {
namespace {

TEST(ResultBuilder, TheMonitorsStopWinsOverConvergenceAndTheStepLimit) {
  EXPECT_EQ(stop_cause_of(Classification::arrested, true), StopCause::arrested);
  EXPECT_EQ(stop_cause_of(Classification::arrested, false), StopCause::arrested);
  EXPECT_EQ(stop_cause_of(Classification::box_guard, true), StopCause::box_guard);
  EXPECT_EQ(stop_cause_of(Classification::done, true), StopCause::converged);
  EXPECT_EQ(stop_cause_of(Classification::done, false), StopCause::max_steps);
}

}  // namespace
}  // namespace rheo::worker
