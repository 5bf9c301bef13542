// Run: setup (fresh or resumed), the hello, and the step loop with its stop rules.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>

#include "exit_report.hpp"
#include "rheo/protocol.hpp"
#include "rheo/worker/lammps_input.hpp"
#include "rheo/worker/particle_packing.hpp"
#include "rheo/worker/worker.hpp"
#include "run.hpp"
#include "worker_error.hpp"

namespace rheo::worker {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// A double for JSON: NaN and infinities become null.
json finite_or_null(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

/// What the ranks do after a sample, decided on rank 0 and broadcast.
enum class Action : int { next = 0, converged = 1, max_steps = 2, stop_sample = 3, signal = 4 };

}  // namespace

Run::Run(JobSpec spec, bool resume, const Comm& comm)
    : spec_(std::move(spec)),
      resume_(resume),
      comm_(comm),
      emit_(comm.rank == 0),
      store_(spec_.job_dir) {}

void Run::start_lammps(bool resumed) {
  const fs::path log = job_path(kLammpsLogFile);
  arm_exit_report(log, comm_.rank == 0);
  // A resumed run appends to the log of the earlier invocations.
  std::vector<std::string> args{"rheosweep-worker", "-screen", "none",
                                "-nocite",          "-log",    resumed ? "none" : log.string()};
  lammps_ = std::make_unique<Lammps>(args, comm_.use_mpi);
  if (resumed) lammps_->command("log " + lammps_quote(log) + " append");
}

/// Interval checkpoints go through LAMMPS's own `restart N FILE` command, N the step of the
/// chunk end the checkpoint is due at: LAMMPS writes the restart file at the end of that step
/// and changes nothing. The command is defined after LAMMPS's setup, so LAMMPS does not force a
/// neighbor-list rebuild on restart steps (it decides that at setup): a checkpoint leaves the
/// trajectory bit for bit as it was. Atoms may then lie slightly outside the periodic box in
/// the file; read_restart's `remap` puts them back (lammps_input.cpp). Its next write would be
/// at 2N; the next checkpoint is due at or before that chunk end and redefines the command
/// first. (`write_restart` between `run ... pre no` chunks, which the worker used before,
/// re-creates the ghost atoms without rebuilding the neighbor lists: until the next rebuild,
/// contacts across the periodic boundary use stale indices; at low pressure that lasts
/// thousands of steps and ends in a burst of the box. docs/physics.md, "Checkpoints and
/// resumes".)
void Run::start_capture_and_checkpoint_schedule() {
  capture_ = std::make_unique<HalfStepCapture>(*lammps_, spec_.N);
}

void Run::schedule_checkpoint_at(std::int64_t step) {
  lammps_->command("restart " + std::to_string(step) + " " +
                   lammps_quote(job_path("checkpoint-*.restart")));
}

/// Resume: LAMMPS's setup computes the forces and the virial from the velocities it holds. It
/// gets the half-step velocities of the checkpoint's step for that (those the uninterrupted run
/// used for that step's forces), then v(n) back before the first step: the run continues as if
/// never stopped, to round-off.
void Run::set_up_from_half_step_velocities() {
  const std::vector<double> current = lammps_->velocities_by_id(spec_.N);
  lammps_->set_velocities_by_id(resume_half_step_->by_atom_id);
  lammps_->command("run 0 pre yes post no");
  lammps_->set_velocities_by_id(current);
}

void Run::say_hello(bool resumed) {
  json hello = {{"protocol", kProtocolVersion},
                {"worker", std::string("rheosweep-worker ") + kWorkerVersion},
                {"lammps_version", lammps_->version()},
                {"packages", lammps_->packages()},
                {"job_id", spec_.job_id},
                {"pid", static_cast<std::int64_t>(::getpid())},
                {"resumed", resumed},
                {"mpi_ranks", comm_.size},
                {"start_gate", true}};
  if (resumed) hello["resumed_from"] = resumed_from_;
  if (!fallback_.empty()) hello["checkpoint_fallback"] = fallback_;
  emit_(EventType::hello, hello);
}

int Run::execute() {
  bool resumed = false;
  if (resume_) {
    std::error_code ec;
    resumed = fs::exists(job_path(kCheckpointStateFile), ec) ||
              fs::exists(job_path(kPreviousCheckpointStateFile), ec);
  }
  if (resumed) {
    // A checkpoint that cannot be used is reported as kind "checkpoint", naming the file: the
    // orchestrator then starts the job afresh instead of failing on it at every run.
    resume_from_checkpoint();
    say_hello(true);
  } else {
    if (comm_.rank == 0) {
      // A fresh run replaces whatever an earlier attempt left (both checkpoint generations).
      std::error_code ec;
      for (const auto& entry : fs::directory_iterator(spec_.job_dir, ec)) {
        const std::string name = entry.path().filename().string();
        if (name.starts_with("checkpoint") || name == kResultFile) fs::remove(entry.path(), ec);
      }
    }
    start_lammps(false);
    say_hello(false);
    PackingRequest request;
    request.count = spec_.N;
    request.d_min = spec_.protocol.d_min;
    request.d_max = spec_.protocol.d_max;
    request.volume_fraction = spec_.protocol.phi_0;
    request.seed = spec_.seed;
    const Packing packing = pack_spheres(request);
    const fs::path data = job_path(kInitialDataFile);
    if (comm_.rank == 0) write_lammps_data(data, packing, spec_.protocol.rho_p);
    comm_.barrier();
    state_.packing =
        PackingProperties{spec_.N, packing.sum_d3(), packing.mean_diameter(), spec_.protocol.rho_p};
    state_.history = SampleHistory{
        Cell{packing.box_length, packing.box_length, packing.box_length, 0, 0, 0}, 0.0, 0.0};
    lammps_->commands(fresh_start_commands(spec_, data));
    start_capture_and_checkpoint_schedule();
    if (comm_.rank == 0) series_.emplace(SeriesWriter::create(job_path(kSeriesFile)));
  }
  if (const char* extra = std::getenv(kExtraCommandEnv); extra != nullptr && *extra != '\0') {
    lammps_->command(extra);
  }
  monitor_.emplace(spec_.run, state_.packing.mean_diameter);
  if (resumed) monitor_->restore(state_.monitor);
  if (isotropic()) {
    jamming_.emplace(spec_.run.jamming, spec_.N, spec_.P, state_.packing.mean_diameter,
                     state_.packing.rho_p);
    if (resumed && state_.monitor.contains("jamming")) jamming_->restore(state_.monitor["jamming"]);
  }

  const RunParams& run = spec_.run;
  std::int64_t step = lammps_->step();
  std::int64_t next_checkpoint =
      run.checkpoint_interval > 0 ? (step / run.checkpoint_interval + 1) * run.checkpoint_interval
                                  : -1;
  bool first_chunk = true;
  if (resumed && resume_half_step_) {
    set_up_from_half_step_velocities();
    first_chunk = false;
  } else if (resumed && comm_.rank == 0) {
    std::cerr << "rheosweep-worker: " << resumed_from_
              << " has no half-step velocities (written by an older worker): the resumed run "
                 "continues statistically, not exactly\n";
  }
  std::int64_t scheduled_checkpoint = -1;  ///< the step LAMMPS writes a restart file at
  bool converged = false;
  Classification stop_status = Classification::done;
  std::string stop_reason;
  Clock::time_point last_progress = Clock::now() - std::chrono::hours(1);

  while (true) {
    const std::int64_t chunk = std::min(run.sample_interval, run.max_steps - step);
    if (chunk <= 0) break;
    const std::int64_t chunk_end = step + chunk;
    if (next_checkpoint > 0 && chunk_end >= next_checkpoint && chunk_end < run.max_steps &&
        scheduled_checkpoint != chunk_end) {
      schedule_checkpoint_at(chunk_end);
      scheduled_checkpoint = chunk_end;
    }
    capture_->capture_at(chunk_end);
    lammps_->command("run " + std::to_string(chunk) + (first_chunk ? " pre yes" : " pre no") +
                     " post no");
    first_chunk = false;
    const RawState raw = lammps_->read_state(spec_.protocol.dt);
    step = raw.step;

    int action = static_cast<int>(Action::next);
    if (!raw_state_finite(raw)) {
      stop_status = Classification::failed;
      stop_reason = "non-finite box, stress or kinetic energy at step " + std::to_string(step);
      action = static_cast<int>(Action::stop_sample);
    } else if (std::llround(raw.atoms) != spec_.N) {
      stop_status = Classification::failed;
      stop_reason = "lost atoms: " + std::to_string(std::llround(raw.atoms)) + " of " +
                    std::to_string(spec_.N) + " left at step " + std::to_string(step);
      action = static_cast<int>(Action::stop_sample);
    } else {
      last_row_ = make_sample(raw, state_.packing, state_.history);
      if (comm_.rank == 0) series_->append(last_row_);
      // An isotropic run has no flow to arrest or to converge: it stops once jammed.
      const SampleVerdict verdict = isotropic() ? SampleVerdict{} : monitor_->observe(last_row_);
      if (isotropic()) {
        if (jamming_->observe(last_row_)) {
          action = static_cast<int>(Action::converged);
        } else if (step >= run.max_steps) {
          action = static_cast<int>(Action::max_steps);
        } else if (stop_requested()) {
          action = static_cast<int>(Action::signal);
        }
      } else if (verdict.stop != StopReason::none) {
        stop_status = verdict.stop == StopReason::arrested    ? Classification::arrested
                      : verdict.stop == StopReason::box_guard ? Classification::box_guard
                                                              : Classification::failed;
        stop_reason = verdict.reason;
        action = static_cast<int>(Action::stop_sample);
      } else if (comm_.rank == 0) {
        if (monitor_->decision_due(step)) {
          series_->flush();
          if (monitor_->check(job_path(kSeriesFile), state_.packing.rho_p).converged)
            action = static_cast<int>(Action::converged);
        }
        if (action == static_cast<int>(Action::next) && step >= run.max_steps) {
          action = static_cast<int>(Action::max_steps);
        }
        if (action == static_cast<int>(Action::next) && stop_requested()) {
          action = static_cast<int>(Action::signal);
        }
      } else {
        monitor_->decision_due(step);  // keep the decision schedule identical on every rank
      }
    }
    comm_.broadcast(action);

    if (comm_.rank == 0 && series_->rows() > 0 &&
        Clock::now() - last_progress >= std::chrono::duration<double>(run.progress_interval_s)) {
      last_progress = Clock::now();
      emit_(EventType::progress, {{"step", step},
                                  {"strain", finite_or_null(last_row_[series_column("strain")])},
                                  {"phi", finite_or_null(last_row_[series_column("phi")])},
                                  {"I", finite_or_null(last_row_[series_column("I")])},
                                  {"mu", finite_or_null(last_row_[series_column("mu")])},
                                  {"Z", finite_or_null(last_row_[series_column("Z")])},
                                  {"time", last_row_[series_column("time")]},
                                  {"elapsed_s", elapsed_s()}});
    }

    const auto what = static_cast<Action>(action);
    if (what == Action::signal) {
      checkpoint("signal", scheduled_checkpoint == step);
      disarm_exit_report();
      return kExitCheckpointed;
    }
    if (what == Action::converged) {
      converged = true;
      break;
    }
    if (what == Action::max_steps) break;
    if (what == Action::stop_sample) break;
    if (next_checkpoint > 0 && step >= next_checkpoint) {
      if (scheduled_checkpoint != step) {
        throw WorkerError("internal", "interval checkpoint due at step " + std::to_string(step) +
                                          " was not scheduled with LAMMPS");
      }
      checkpoint("interval", true);
      next_checkpoint = (step / run.checkpoint_interval + 1) * run.checkpoint_interval;
    }
  }

  if (comm_.rank == 0 && scheduled_checkpoint == step && state_.step != step) {
    // The run ended at a step LAMMPS wrote a restart file for: no checkpoint records it.
    std::error_code ec;
    fs::remove(job_path(("checkpoint-" + std::to_string(step) + ".restart").c_str()), ec);
  }
  if (comm_.rank == 0 && series_->rows() == 0) {
    throw WorkerError(stop_status == Classification::failed ? "numeric" : "internal",
                      stop_reason.empty() ? "no sample was taken" : stop_reason);
  }
  if (isotropic() && stop_status != Classification::failed) {
    finish_isotropic();
  } else {
    finish(stop_status, stop_reason, converged);
  }
  disarm_exit_report();
  if (stop_status == Classification::failed) {
    emit_(EventType::error, {{"message", stop_reason}, {"kind", "numeric"}});
    return kExitFailed;
  }
  return kExitOk;
}

}  // namespace rheo::worker
