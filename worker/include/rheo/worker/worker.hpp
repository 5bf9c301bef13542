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

}  // namespace rheo::worker
