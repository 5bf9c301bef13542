// The targets table of `rheosweep status`, from the Store's typed placement records.
#include <gtest/gtest.h>

#include <sstream>

#include "placement_view.hpp"
#include "rheo/placement_role.hpp"

using namespace rheo;
using namespace rheo::cli;

namespace {

PlacementRecord record(double P, const char* kind, double target, const char* convention,
                       PlacementStatus status, int probes, const char* reason) {
  PlacementRecord r;
  r.P = P;
  r.N = 300;
  r.kind = kind;
  r.target = target;
  r.I_convention = convention;
  r.status = status;
  r.probes = probes;
  r.reason = reason;
  return r;
}

PlacementAndCost recorded() {
  PlacementAndCost progress;
  auto unreachable = record(1e-3, kITargetKind, 1e-4, "standard", PlacementStatus::unreachable, 7,
                            "below the smallest I that flows");
  unreachable.lo = 0.2097;
  unreachable.hi = 0.211;
  progress.targets.push_back(unreachable);
  auto boundary = record(1e-3, kArrestBoundaryKind, 0, "standard", PlacementStatus::reached, 5, "");
  boundary.mu_ext = 0.21125;
  boundary.lo = 0.2097;
  boundary.hi = 0.2128;
  progress.targets.push_back(boundary);
  auto reached = record(1e-2, kITargetKind, 0.01, "paper", PlacementStatus::reached, 3, "");
  reached.mu_ext = 0.2112;
  reached.I = 0.0396;
  reached.I_err = 0.0004;
  progress.targets.push_back(reached);
  progress.remaining.particle_steps_per_core_second = 4e7;
  progress.remaining.calibration_runs = 30;
  progress.remaining.cores = 2;
  return progress;
}

}  // namespace

TEST(PlacementView, TargetsTableThenTheRemainingCost) {
  std::ostringstream out;
  print_placement_and_cost(recorded(), out);
  EXPECT_EQ(out.str(),
            "targets:\n"
            "    P    N  target        status       mu_ext                    I                 "
            "probes  reason\n"
            "-----  ---  ------------  -----------  ------------------------  ----------------  "
            "------  -------------------------------\n"
            "0.001  300  I=0.0001      unreachable  -                         -                 "
            "     7  below the smallest I that flows\n"
            "0.001  300  arrest        reached      0.21125 [0.2097, 0.2128]  -                 "
            "     5\n"
            " 0.01  300  I_paper=0.01  reached      0.2112                    0.0396 +- 0.0004  "
            "     3\n"
            "remaining: 0 jobs, about 0 core-seconds (at most 0 core-seconds), ETA under 1 min on "
            "2 cores; 4e+07 particle-steps per core-second from 30 finished runs\n");
}

TEST(PlacementView, NoTargetsPrintsOnlyTheRemainingCost) {
  PlacementAndCost progress = recorded();
  progress.targets.clear();
  std::ostringstream out;
  print_placement_and_cost(progress, out);
  EXPECT_EQ(out.str().rfind("remaining: 0 jobs", 0), 0U) << out.str();
}

TEST(PlacementView, TargetsJsonHasNullForAbsentValues) {
  const auto doc = targets_to_json(recorded().targets);
  ASSERT_EQ(doc.size(), 3U);
  EXPECT_TRUE(doc[0]["mu_ext"].is_null());
  EXPECT_TRUE(doc[0]["I"].is_null());
  EXPECT_EQ(doc[0]["lo"], 0.2097);
  EXPECT_EQ(doc[0]["status"], "unreachable");
  EXPECT_EQ(doc[0]["kind"], "I_target");
  EXPECT_EQ(doc[1]["kind"], "arrest_boundary");
  EXPECT_EQ(doc[2]["I_err"], 0.0004);
  EXPECT_EQ(doc[2]["I_convention"], "paper");
  EXPECT_EQ(doc[2]["probes"], 3);
  EXPECT_EQ(doc[2]["reason"], "");
}
