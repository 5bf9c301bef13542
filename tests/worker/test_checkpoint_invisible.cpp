// Checkpoints and resumes leave the trajectory alone (issue 16): the real worker at low and at
// moderate pressure, with and without interval checkpoints, killed (SIGKILL) after a checkpoint
// and stopped (SIGTERM) between checkpoints, then resumed. LAMMPS's `write_restart` between
// `run ... pre no` chunks, which the worker used before, left stale neighbor lists behind; at
// P = 1e-5 the box then compressed and burst a few thousand steps after a checkpoint.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rheo/protocol.hpp"
#include "rheo/worker/half_step_velocities.hpp"
#include "rheo/worker/series_file.hpp"
#include "worker_e2e_harness.hpp"

namespace rheo::worker {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// A job of these runs (rheo/worker_e2e_harness.hpp) and its outcome as the checks below read it.
class Job : public e2e::Job {
 public:
  using e2e::Job::Job;

  void write_spec(std::int64_t N, double P, double mu_ext, std::int64_t steps,
                  std::int64_t checkpoint_interval) {
    json spec = e2e::base_spec(dir(), N, P, mu_ext);
    spec["job_id"] = "checkpoint-invisible";
    spec["seed"] = 77;
    spec["run"] = {{"sample_interval", 100},    {"min_steps", steps},
                   {"max_steps", steps},        {"checkpoint_interval", checkpoint_interval},
                   {"arrest_window_time", 1e9}, {"progress_interval_s", 0.0}};
    e2e::Job::write_spec(spec);
  }

  /// Exit code (128 + signal when killed); EVENTS gets the decoded stdout events.
  int run(bool resume, const std::function<void(const json&, pid_t)>& on_event = {},
          std::vector<json>* events = nullptr) {
    const e2e::Outcome outcome = run_worker(resume, {}, on_event);
    last_stderr_ = outcome.stderr_text;
    if (events != nullptr) *events = outcome.events;
    return outcome.exit_code;
  }
  const std::string& last_stderr() const { return last_stderr_; }

  std::vector<SeriesRow> rows() const {
    std::vector<SeriesRow> out;
    scan_series(file("series.csv"), 0, [&](std::int64_t, const SeriesRow& r) { out.push_back(r); });
    return out;
  }

 private:
  std::string last_stderr_;
};

double at(const SeriesRow& row, const char* name) {
  return row[series_column(name)];
}

/// Whether the box flipped (fix nph's `flip`: a tilt jumps by a box length) between rows I - 1
/// and I.
bool flipped(const std::vector<SeriesRow>& rows, std::size_t i) {
  if (i == 0) return false;
  for (const auto& [tilt, length] : {std::pair{"xy", "lx"}, {"xz", "lx"}, {"yz", "ly"}}) {
    if (std::fabs(at(rows[i], tilt) - at(rows[i - 1], tilt)) > 0.5 * at(rows[i], length))
      return true;
  }
  return false;
}

/// The largest relative difference between A and B of the box (each of lx..yz against the
/// largest cell length), the kinetic energy and the stress (each component against the
/// measured pressure), over the rows whose step is in (FROM, TO]. With UNTIL_FLIP the rows stop
/// before the first flip of B's box: LAMMPS flips at the first neighbor-list rebuild after the
/// tilt passes its limit, a flip nudges the barostat, and a resumed run rebuilds on its own
/// schedule, so it flips a few steps earlier or later (docs/physics.md, "Checkpoints and
/// resumes").
double largest_difference(const std::vector<SeriesRow>& a, const std::vector<SeriesRow>& b,
                          double from, double to, bool until_flip = false) {
  double worst = 0;
  int compared = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    const double step = at(a[i], "step");
    EXPECT_EQ(step, at(b[i], "step")) << "row " << i;
    if (!(step > from && step <= to)) continue;
    if (until_flip && flipped(b, i)) break;
    ++compared;
    const double length = std::max({at(b[i], "lx"), at(b[i], "ly"), at(b[i], "lz")});
    for (const char* name : {"lx", "ly", "lz", "xy", "xz", "yz"}) {
      worst = std::max(worst, std::fabs(at(a[i], name) - at(b[i], name)) / length);
    }
    worst = std::max(worst, std::fabs(at(a[i], "ke") - at(b[i], "ke")) / std::fabs(at(b[i], "ke")));
    const double pressure = std::fabs(at(b[i], "pressure"));
    for (const char* name :
         {"sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy", "sigma_xz", "sigma_yz"}) {
      worst = std::max(worst, std::fabs(at(a[i], name) - at(b[i], name)) / pressure);
    }
  }
  EXPECT_GT(compared, 0) << "no rows in (" << from << ", " << to << "]";
  return worst;
}

/// The scenario of issue 16 at pressure P: one run with a checkpoint every 20,000 steps and
/// one without are bit for bit the same. A run killed by SIGKILL right after its checkpoint at
/// 60,000 steps and resumed, and a run stopped by SIGTERM after 70,000 steps (its checkpoint
/// off the interval) and resumed, follow the uninterrupted run within 1e-8 for the 2,000 steps
/// after the resume point (up to a box flip), and complete.
void check_checkpoints_are_invisible(double P, std::int64_t N) {
  constexpr std::int64_t kSteps = 100000;
  const std::string tag = std::to_string(P);
  Job with("with-" + tag), without("without-" + tag), killed("killed-" + tag),
      stopped("stopped-" + tag);
  with.write_spec(N, P, 0.3, kSteps, 20000);
  without.write_spec(N, P, 0.3, kSteps, 0);
  killed.write_spec(N, P, 0.3, kSteps, 20000);
  stopped.write_spec(N, P, 0.3, kSteps, 20000);
  ASSERT_EQ(with.run(false), kExitOk) << with.last_stderr();
  ASSERT_EQ(without.run(false), kExitOk) << without.last_stderr();
  const std::vector<SeriesRow> reference = with.rows();
  ASSERT_EQ(reference.size(), static_cast<std::size_t>(kSteps / 100));
  EXPECT_EQ(largest_difference(reference, without.rows(), 0, kSteps), 0.0)
      << "interval checkpoints changed the trajectory";

  bool sent = false;
  const int first = killed.run(false, [&](const json& e, pid_t pid) {
    if (!sent && e.at("event") == "checkpoint" && e.at("step") == 60000) {
      ::kill(pid, SIGKILL);
      sent = true;
    }
  });
  ASSERT_TRUE(sent);
  ASSERT_EQ(first, 128 + SIGKILL);
  ASSERT_EQ(killed.run(true), kExitOk) << killed.last_stderr();

  sent = false;
  std::vector<json> events;
  const int second = stopped.run(
      false,
      [&](const json& e, pid_t pid) {
        if (!sent && e.at("event") == "progress" && e.at("step") >= 70000) {
          ::kill(pid, SIGTERM);
          sent = true;
        }
      },
      &events);
  ASSERT_EQ(second, kExitCheckpointed) << stopped.last_stderr();
  std::int64_t signal_step = -1;
  for (const json& e : events) {
    if (e.at("event") == "checkpoint" && e.at("reason") == "signal") signal_step = e.at("step");
  }
  ASSERT_GT(signal_step, 70000);
  ASSERT_EQ(stopped.run(true), kExitOk) << stopped.last_stderr();

  for (Job* job : {&killed, &stopped}) {
    ASSERT_EQ(job->rows().size(), reference.size()) << job->dir();
    EXPECT_EQ(largest_difference(job->rows(), reference, 0, 60000), 0.0) << job->dir();
  }
  const double after_kill = largest_difference(killed.rows(), reference, 60000, 62000, true);
  const double after_signal =
      largest_difference(stopped.rows(), reference, static_cast<double>(signal_step),
                         static_cast<double>(signal_step) + 2000, true);
  EXPECT_LE(after_kill, 1e-8) << "resumed after SIGKILL at step 60000";
  EXPECT_LE(after_signal, 1e-8) << "resumed after SIGTERM at step " << signal_step;
  std::printf(
      "P = %g: resumed runs within %.2e (after SIGKILL) and %.2e (after SIGTERM) of the "
      "uninterrupted one over 2,000 steps\n",
      P, after_kill, after_signal);
}

TEST(CheckpointInvisible, AtLowPressure) {
  check_checkpoints_are_invisible(1e-5, 300);
}

TEST(CheckpointInvisible, AtModeratePressure) {
  check_checkpoints_are_invisible(1e-3, 300);
}

TEST(HalfStepFile, RoundTripsAndRejectsWhatIsNotIt) {
  const fs::path dir = fs::temp_directory_path() / ("rheo_vhalf_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "checkpoint-500.vhalf";
  HalfStepVelocities v;
  v.step = 500;
  v.by_atom_id = {1.0, -2.5e-9, 0.0, 3.0, 4.0, -0.0};
  write_half_step_file(file, v);
  const HalfStepVelocities back = read_half_step_file(file, 2, 500);
  EXPECT_EQ(back.step, 500);
  EXPECT_EQ(back.by_atom_id, v.by_atom_id);
  auto message = [&](std::int64_t atoms, std::int64_t step) {
    try {
      read_half_step_file(file, atoms, step);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(3, 500).find("holds 2 atoms, the job has 3"), std::string::npos);
  EXPECT_NE(message(2, 600).find("is of step 500"), std::string::npos);
  fs::resize_file(file, fs::file_size(file) - 8);
  EXPECT_NE(message(2, 500).find("truncated"), std::string::npos);
  std::ofstream(file, std::ios::trunc) << "garbage, not velocities";
  EXPECT_NE(message(2, 500).find("not a half-step velocity file"), std::string::npos);
  fs::remove(file);
  EXPECT_NE(message(2, 500).find("missing"), std::string::npos);
  v.by_atom_id[4] = std::nan("");
  write_half_step_file(file, v);
  EXPECT_NE(message(2, 500).find("non-finite velocity of atom ID 2"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rheo::worker
