#pragma once
// rheosweep-worker: one stress-controlled shear simulation through the LAMMPS C library
// interface, sampled, analysed and classified. Protocol: docs/worker-protocol.md.
#include <filesystem>
#include <optional>
#include <string>

#include "rheo/job_files.hpp"

namespace rheo::worker {

inline constexpr const char* kWorkerVersion = "0.1.0";

// The files in the job directory: rheo/job_files.hpp (kSeriesFile, kResultFile, ...).

/// Debug hook: when this environment variable is set, its value is passed to lammps_command()
/// once, after the protocol's setup commands and before the first run (docs/worker-protocol.md).
inline constexpr const char* kExtraCommandEnv = "RHEO_WORKER_EXTRA_COMMAND";

struct WorkerOptions {
  std::filesystem::path job_file;
  bool resume = false;
  /// --start-gate FD: read and check the job, then wait for one byte on FD before anything is
  /// written or printed; its end of file exits kExitNotStarted (rheo/start_gate.hpp).
  std::optional<int> start_gate;
};

/// Whether the environment says this process was started by an MPI launcher with more than one
/// rank (OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX_SIZE... > 1).
bool launched_under_mpi();

/// Runs the job and returns the process exit code (rheo::WorkerExit). Writes the protocol to
/// stdout (rank 0 only). When USE_MPI, MPI must already be initialised and LAMMPS runs on
/// MPI_COMM_WORLD; otherwise it runs serially (lammps_open_no_mpi).
int run_worker(const WorkerOptions& options, bool use_mpi);

/// Writes TEXT to FILE atomically (FILE.tmp, then rename). Throws std::runtime_error.
void write_file_atomically(const std::filesystem::path& file, const std::string& text);

/// While LAMMPS runs, turns its log's last error into an `error` event (kind "lammps"; kind
/// "checkpoint" naming the restart file while LAMMPS reads one) on stdout, once; a no-op otherwise.
/// Called by the atexit handler and the MPI_Abort interposer.
void report_exit_inside_lammps();

/// Why RESTART is not a LAMMPS restart file this machine can read, or "" when its first bytes are
/// LAMMPS's magic string and native byte-order flag. Reads 20 bytes: a cheap check that keeps
/// garbage away from read_restart.
std::string restart_file_problem(const std::filesystem::path& restart);

/// FNV-1a (64 bit) of FILE's bytes as 16 hex digits. Throws std::runtime_error if unreadable.
std::string file_checksum(const std::filesystem::path& file);

/// The error message in a LAMMPS log: the last "ERROR..." line and the "Last command: ..." line
/// after it, joined with " | "; empty when the log has no ERROR line.
std::string lammps_error_from_log(const std::filesystem::path& log_file);

}  // namespace rheo::worker
