#pragma once
// The checkpoint generations in a job directory. Each checkpoint at step N is a LAMMPS restart
// file (checkpoint-N.restart), the half-step velocities of step N (checkpoint-N.vhalf,
// rheo/worker/half_step_velocities.hpp) and the RunState naming them. Two generations stay on
// disk: the newest (checkpoint.json) and the one before (checkpoint.prev.json), for --resume to
// fall back to when the newest is unusable. Every file is written atomically and durably
// (rheo/util/atomic_file.hpp). docs/physics.md, "Checkpoints and resumes".
#include <array>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "rheo/series_derive.hpp"
#include "rheo/worker/half_step_velocities.hpp"
#include "rheo/worker/sample.hpp"
#include "rheo/worker/series_file.hpp"

namespace rheo::worker {

inline constexpr const char* kCheckpointFormat = "rheosweep.worker-checkpoint/1";

/// Everything needed to continue a run, written at each checkpoint (checkpoint.json).
struct RunState {  // NOLINT(bugprone-exception-escape): implicit members only move and free
  std::int64_t step = 0;
  std::int64_t series_rows = 0;
  std::uintmax_t series_bytes = 0;
  std::string restart_file;          ///< name inside the job directory
  std::uintmax_t restart_bytes = 0;  ///< its size; 0: not recorded (an older worker's checkpoint)
  std::string restart_checksum;      ///< its file_checksum(); "": not recorded
  std::string half_step_file;        ///< v(n - 1/2) of this step; "": none (an older worker's)
  std::string half_step_checksum;    ///< its file_checksum()
  SampleHistory history;
  PackingProperties packing;
  double wall_s_before = 0;  ///< wall time of earlier invocations
  nlohmann::json monitor;

  nlohmann::json to_json() const;
  /// Throws WorkerError kind "io" for another format, nlohmann::json::exception for a missing or
  /// mistyped field.
  static RunState from_json(const nlohmann::json& j);
};

/// The checkpoint in FILE, parsed. Throws WorkerError kind "checkpoint" naming FILE when it
/// cannot be read or parsed or is not a checkpoint.
RunState parse_checkpoint(const std::filesystem::path& file);

/// The names, inside the job directory, of the restart and half-step files of the checkpoint at
/// STEP.
struct CheckpointFileNames {
  std::string restart;
  std::string half_step;
};
CheckpointFileNames checkpoint_file_names(std::int64_t step);

/// Why RESTART is not a LAMMPS restart file this machine can read, or "" when its first bytes are
/// LAMMPS's magic string and native byte-order flag. Reads 20 bytes: a cheap check that keeps
/// garbage away from read_restart.
std::string restart_file_problem(const std::filesystem::path& restart);

/// FNV-1a (64 bit) of FILE's bytes as 16 hex digits. Throws std::runtime_error if unreadable.
std::string file_checksum(const std::filesystem::path& file);

/// A checkpoint generation that passed every check: its state, its half-step velocities (none
/// for an older worker's checkpoint) and series.csv truncated to the rows it counts, open for
/// appending.
struct UsableGeneration {
  RunState state;
  std::optional<HalfStepVelocities> half_step;
  SeriesWriter series;
};

/// The checkpoint files of one job directory, as rank 0 sees them.
class CheckpointStore {
 public:
  explicit CheckpointStore(std::filesystem::path job_dir);

  /// checkpoint.json, then checkpoint.prev.json: the generations newest first.
  const std::array<std::filesystem::path, 2>& generation_files() const { return files_; }

  /// The generation in STATE_FILE when it can be resumed from: it parses and has ATOMS atoms,
  /// its restart file is there, of the recorded size and checksum and a LAMMPS restart file,
  /// its half-step file matches its checksum and step, and series.csv holds exactly the rows it
  /// counts, none after its step; series.csv is then truncated to those rows. Otherwise throws
  /// WorkerError kind "checkpoint" naming the file at fault, with series.csv left as it was.
  UsableGeneration open_generation(const std::filesystem::path& state_file,
                                   std::int64_t atoms) const;

  /// After a resume from generation_files()[CHOSEN] with state RESUMED: the generations on disk
  /// are what the next commit keeps (the older one is read back when CHOSEN is the newest).
  void adopt(const RunState& resumed, std::size_t chosen);

  /// Makes SAVED (whose restart and half-step files are on disk) the newest generation. The
  /// newest before it becomes the previous generation unless it is at SAVED's step (then SAVED
  /// replaces it and the previous one stays); restart and half-step files of other checkpoints
  /// are removed. Throws WorkerError kind "io" when a file cannot be written.
  void commit(const RunState& saved);

 private:
  std::filesystem::path job_dir_;
  std::array<std::filesystem::path, 2> files_;
  nlohmann::json newest_;    ///< the state in checkpoint.json (null: none yet)
  nlohmann::json previous_;  ///< the one in checkpoint.prev.json (null: none)
};

}  // namespace rheo::worker
