// Run: writing a checkpoint and resuming from the newest usable one (CheckpointStore keeps the
// generations; this side drives LAMMPS and the ranks).
#include <cstdlib>
#include <iostream>
#include <system_error>
#include <vector>

#include "exit_report.hpp"
#include "rheo/protocol.hpp"
#include "rheo/util/atomic_file.hpp"
#include "rheo/worker/lammps_input.hpp"
#include "rheo/worker/worker.hpp"
#include "run.hpp"
#include "worker_error.hpp"

namespace rheo::worker {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string join(const std::vector<std::string>& parts, const char* separator) {
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : separator) + p;
  return out;
}

}  // namespace

void Run::checkpoint(const std::string& reason, bool written_by_lammps) {
  const std::int64_t step = lammps_->step();
  const CheckpointFileNames names = checkpoint_file_names(step);
  const fs::path restart = job_path(names.restart.c_str());
  const fs::path tmp = restart.string() + ".tmp";
  if (comm_.rank == 0) series_->flush();
  if (!written_by_lammps) {
    // Only before the process ends (a signal): write_restart leaves the neighbor lists stale
    // for the run that would follow (see start_capture_and_checkpoint_schedule).
    lammps_->command("write_restart " + lammps_quote(tmp));
  }
  const std::optional<HalfStepVelocities> half_step = capture_->gathered(step, comm_);
  comm_.barrier();
  if (comm_.rank == 0) {
    std::error_code ec;
    if (!written_by_lammps) {
      fs::rename(tmp, restart, ec);
      if (ec) throw WorkerError("io", restart.string() + ": cannot rename: " + ec.message());
    }
    try {
      util::fsync_file(restart);  // durable before checkpoint.json names it
    } catch (const std::exception& e) {
      throw WorkerError("io", e.what());
    }
    state_.step = step;
    state_.series_rows = series_->rows();
    state_.series_bytes = series_->bytes();
    state_.restart_file = names.restart;
    state_.restart_bytes = fs::file_size(restart, ec);
    if (ec) throw WorkerError("io", restart.string() + ": cannot stat: " + ec.message());
    try {
      state_.restart_checksum = file_checksum(restart);
      state_.half_step_file.clear();
      state_.half_step_checksum.clear();
      if (half_step) {
        const fs::path file = job_path(names.half_step.c_str());
        write_half_step_file(file, *half_step);
        state_.half_step_file = names.half_step;
        state_.half_step_checksum = file_checksum(file);
      } else {
        std::cerr << "rheosweep-worker: no half-step velocities of step " << step
                  << " were captured: a resume from this checkpoint continues statistically, "
                     "not exactly\n";
      }
    } catch (const std::runtime_error& e) {
      throw WorkerError("io", e.what());
    }
    state_.monitor = monitor_->to_json();
    if (jamming_) state_.monitor["jamming"] = jamming_->to_json();
    RunState saved = state_;
    saved.wall_s_before = state_.wall_s_before + elapsed_s();
    store_.commit(saved);
    json event = {{"step", step},
                  {"file", restart.string()},
                  {"reason", reason},
                  {"series_rows", series_->rows()}};
    if (!fallback_.empty()) event["checkpoint_fallback"] = fallback_;
    emit_(EventType::checkpoint, event);
  }
}

/// Continues from the newest usable checkpoint generation (checkpoint.json, else
/// checkpoint.prev.json): LAMMPS reads its restart file and series.csv is truncated to it.
/// Throws WorkerError kind "checkpoint" with every generation's problem when none is usable.
void Run::resume_from_checkpoint() {
  const std::array<fs::path, 2>& files = store_.generation_files();
  std::vector<std::string> unusable;  // why newer generations were passed over
  for (int next = 0;;) {
    int chosen = -1;
    if (comm_.rank == 0) {
      for (int i = next; i < static_cast<int>(files.size()) && chosen < 0; ++i) {
        const fs::path& file = files[static_cast<std::size_t>(i)];
        std::error_code ec;
        if (!fs::exists(file, ec)) {
          if (i == 0) unusable.push_back(file.string() + ": missing");
          continue;
        }
        try {
          series_.reset();
          UsableGeneration generation = store_.open_generation(file, spec_.N);
          state_ = std::move(generation.state);
          resume_half_step_ = std::move(generation.half_step);
          series_.emplace(std::move(generation.series));
          chosen = i;
        } catch (const WorkerError& e) {
          unusable.emplace_back(e.what());
        }
      }
    }
    comm_.broadcast(chosen);
    if (chosen < 0) {
      std::error_code ec;
      std::string message = join(unusable, "; ");
      if (!fs::exists(files[1], ec)) {
        message += "; no older checkpoint (" + files[1].filename().string() + ") to fall back to";
      }
      throw WorkerError("checkpoint", message);
    }
    const fs::path& file = files[static_cast<std::size_t>(chosen)];
    if (comm_.rank != 0) {
      state_ = parse_checkpoint(file);
      resume_half_step_.reset();
      if (!state_.half_step_file.empty()) {
        resume_half_step_ =
            read_half_step_file(job_path(state_.half_step_file.c_str()), spec_.N, state_.step);
      }
    }
    const fs::path restart = job_path(state_.restart_file.c_str());
    start_lammps(true);
    std::vector<std::string> commands = resume_commands(spec_, restart);
    bool at_other_step = false;
    {
      RestartReadGuard guard(restart, comm_.rank == 0);
      // LAMMPS read garbage and may have left its heap damaged: this process is not to be
      // trusted any more. Report and end at once, still under the guard, without closing that
      // LAMMPS instance (its destructor can crash) and without trying the older generation.
      auto abandon = [&](const std::string& why) {
        static_cast<void>(lammps_.release());
        emit_(EventType::error, {{"message", restart.string() + ": unusable checkpoint: " + why},
                                 {"kind", "checkpoint"}});
        std::_Exit(kExitFailed);
      };
      while (!commands.empty()) {
        const std::string line = commands.front();
        commands.erase(commands.begin());
        try {
          lammps_->command(line);
        } catch (const std::exception& e) {
          // LAMMPS has no error exceptions in this build; one escaping it is a std::bad_alloc
          // or std::length_error from a count read out of the garbage.
          abandon(std::string("LAMMPS failed reading the restart file: ") + e.what());
        }
        if (line.starts_with("read_restart ")) break;
      }
      if (lammps_->step() != state_.step) {
        const std::string why = "at step " + std::to_string(lammps_->step()) + ", " +
                                file.filename().string() + " says " + std::to_string(state_.step);
        if (state_.restart_checksum.empty()) {
          // Without a recorded checksum (an older worker's checkpoint) the file may be garbage.
          abandon(why +
                  " (the restart file has no recorded checksum: the older generation is "
                  "not tried)");
        }
        unusable.push_back(restart.string() + ": " + why);
        at_other_step = true;
      }
    }
    if (at_other_step) {
      // The restart file is the one the checkpoint recorded (checksum): LAMMPS read it without
      // harm, so a fresh instance can try the older generation.
      lammps_.reset();
      series_.reset();
      next = chosen + 1;
      continue;
    }
    lammps_->commands(commands);
    start_capture_and_checkpoint_schedule();
    resumed_from_ = file.filename().string();
    fallback_ = join(unusable, "; ");
    if (comm_.rank == 0) store_.adopt(state_, static_cast<std::size_t>(chosen));
    int fell_back = fallback_.empty() ? 0 : 1;  // rank 0 knows every reason
    comm_.broadcast(fell_back);
    if (fell_back != 0) {
      const std::string note = "rheosweep-worker: resumed from the older checkpoint " +
                               file.string() + " (step " + std::to_string(state_.step) +
                               "): " + fallback_;
      if (comm_.rank == 0) std::cerr << note << "\n";
      std::string printable = note;  // for LAMMPS's print (into log.lammps): no quotes or variables
      for (char& c : printable) {
        if (c == '"' || c == '$') c = '\'';
      }
      lammps_->command("print \"" + printable + "\" screen no");
    }
    return;
  }
}

}  // namespace rheo::worker
