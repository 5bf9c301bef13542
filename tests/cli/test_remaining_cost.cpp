// The remaining-cost line and object of `plan` and `status`, from the typed estimate.
#include <gtest/gtest.h>

#include <sstream>

#include "remaining_cost.hpp"

using namespace rheo;
using namespace rheo::cli;

namespace {

std::string line_of(const RemainingCost& cost) {
  std::ostringstream out;
  print_remaining_cost(cost, out);
  return out.str();
}

}  // namespace

TEST(RemainingCostView, EtaInHoursMinutesOrUnderAMinute) {
  RemainingCost cost;
  cost.estimate.jobs = 12;
  cost.estimate.core_seconds = 4 * 3 * 3600.0;  // 3 h on 4 cores
  cost.estimate.upper_bound_core_seconds = 4 * 5 * 3600.0;
  cost.particle_steps_per_core_second = 1.25e7;
  cost.calibration_runs = 7;
  cost.cores = 4;
  EXPECT_EQ(line_of(cost),
            "remaining: 12 jobs, about 12.0 core-hours (at most 20.0 core-hours), ETA 3.0 h on 4 "
            "cores; 1.25e+07 particle-steps per core-second from 7 finished runs\n");
  cost.estimate.core_seconds = 4 * 90.5;  // 1.51 min: rounded up
  EXPECT_NE(line_of(cost).find("about 6.0 core-minutes (at most 20.0 core-hours), ETA 2 min"),
            std::string::npos)
      << line_of(cost);
  cost.estimate.core_seconds = 0;
  cost.cores = 0;  // counted as one
  EXPECT_NE(line_of(cost).find("ETA under 1 min on 0 cores"), std::string::npos) << line_of(cost);
}

TEST(RemainingCostView, JsonInCoreHours) {
  RemainingCost cost;
  cost.estimate = {3, 1.5, 6e7, 7200.0, 14400.0};
  cost.particle_steps_per_core_second = 8e6;
  cost.cores = 2;
  EXPECT_EQ(to_json(cost), nlohmann::json({{"jobs", 3},
                                           {"placement_runs", 1.5},
                                           {"particle_steps", 6e7},
                                           {"core_hours", 2.0},
                                           {"core_hours_upper_bound", 4.0},
                                           {"particle_steps_per_core_second", 8e6},
                                           {"calibration_runs", 0},
                                           {"cores", 2},
                                           {"eta_hours", 1.0}}));
  EXPECT_NE(line_of(cost).find("3 jobs + about 1.5 placed runs"), std::string::npos);
}
