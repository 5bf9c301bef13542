#pragma once
// One run of a job, from setup to result: the LAMMPS session, the step loop with its stop
// rules, checkpoints and resumes, and the result. Its members are defined by responsibility:
// run_loop.cpp (setup and the step loop), run_checkpoint.cpp (checkpoints and resumes),
// result_builder.cpp (result.json and the `result` event).
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "checkpoint_store.hpp"
#include "event_output.hpp"
#include "lammps_session.hpp"
#include "rheo/jamming.hpp"
#include "rheo/job_spec.hpp"
#include "rheo/result_event.hpp"
#include "rheo/worker/half_step_velocities.hpp"
#include "rheo/worker/run_monitor.hpp"
#include "rheo/worker/sample.hpp"
#include "rheo/worker/series_file.hpp"

namespace rheo::worker {

class Run {
 public:
  /// RESUME: continue from the job directory's checkpoint when there is one.
  Run(JobSpec spec, bool resume, const Comm& comm);

  /// Runs the job; returns the process exit code (rheo::WorkerExit). Throws WorkerError (and
  /// std::exception) for what run_worker reports as an `error` event.
  int execute();

 private:
  using Clock = std::chrono::steady_clock;

  std::filesystem::path job_path(const char* name) const { return spec_.job_dir / name; }
  void start_lammps(bool resumed);
  void say_hello(bool resumed);
  void resume_from_checkpoint();
  void start_capture_and_checkpoint_schedule();
  void schedule_checkpoint_at(std::int64_t step);
  void set_up_from_half_step_velocities();
  void checkpoint(const std::string& reason, bool written_by_lammps);
  nlohmann::json finish(Classification status, const std::string& reason, bool converged);
  nlohmann::json finish_isotropic();
  /// Completes EVENT with what every result carries (job id, last step and time, wall time,
  /// series file), writes it to result.json and emits it; returns its wire object.
  nlohmann::json publish_result(ResultEvent event);
  bool isotropic() const { return spec_.kind == JobKind::isotropic; }
  double elapsed_s() const {
    return std::chrono::duration<double>(Clock::now() - started_).count();
  }

  JobSpec spec_;
  bool resume_;
  Comm comm_;
  Emitter emit_;
  Clock::time_point started_ = Clock::now();
  std::unique_ptr<Lammps> lammps_;
  std::unique_ptr<HalfStepCapture> capture_;
  std::optional<HalfStepVelocities> resume_half_step_;  ///< of the checkpoint resumed from
  std::optional<SeriesWriter> series_;
  std::optional<RunMonitor> monitor_;
  std::optional<JammingDetector> jamming_;  ///< isotropic jobs
  RunState state_;
  SeriesRow last_row_{};
  std::string resumed_from_;  ///< the checkpoint file this invocation resumed from
  std::string fallback_;      ///< why newer checkpoints were passed over ("": none was)
  CheckpointStore store_;     ///< rank 0: the generations on disk
};

}  // namespace rheo::worker
