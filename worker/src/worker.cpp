#include "rheo/worker/worker.hpp"

#include <mpi.h>
#include <unistd.h>

#include <cstdlib>
#include <iostream>
#include <stdexcept>
#include <system_error>

#include "event_output.hpp"
#include "exit_report.hpp"
#include "lammps_session.hpp"
#include "rheo/job_spec.hpp"
#include "rheo/protocol.hpp"
#include "rheo/start_gate.hpp"
#include "run.hpp"
#include "worker_error.hpp"

namespace rheo::worker {
namespace {

namespace fs = std::filesystem;

bool directory_writable(const fs::path& dir) {
  return ::access(dir.c_str(), W_OK | X_OK) == 0;
}

/// Loads and checks the spec; resolves a relative job_dir against the job file's directory.
JobSpec load_spec(const WorkerOptions& options) {
  JobSpec spec = load_job_spec(options.job_file);
  if (spec.job_dir.is_relative()) {
    spec.job_dir = fs::absolute(options.job_file).parent_path() / spec.job_dir;
  }
  spec.job_dir = fs::absolute(spec.job_dir).lexically_normal();
  if (!spec.job_dir.has_filename()) {
    spec.job_dir = spec.job_dir.parent_path();
  }
  std::error_code ec;
  const std::string source = options.job_file.string();
  if (fs::exists(spec.job_dir, ec)) {
    if (!fs::is_directory(spec.job_dir, ec)) {
      throw SpecError("/job_dir", "not a directory: " + spec.job_dir.string(), source);
    }
  } else if (!fs::create_directories(spec.job_dir, ec)) {
    throw SpecError("/job_dir", "cannot create " + spec.job_dir.string() + ": " + ec.message(),
                    source);
  }
  if (!directory_writable(spec.job_dir)) {
    throw SpecError("/job_dir", "directory not writable: " + spec.job_dir.string(), source);
  }
  return spec;
}

}  // namespace

bool launched_under_mpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", "MPI_LOCALNRANKS"}) {
    if (const char* v = std::getenv(name); v != nullptr && std::atoi(v) > 1) return true;
  }
  // srun with PMIx exports PMIX_RANK and the step's task count but none of the sizes above.
  const char* step_tasks = std::getenv("SLURM_STEP_NUM_TASKS");
  return std::getenv("PMIX_RANK") != nullptr && step_tasks != nullptr && std::atoi(step_tasks) > 1;
}

int run_worker(const WorkerOptions& options, bool use_mpi) {
  Comm comm;
  comm.use_mpi = use_mpi;
  if (use_mpi) {
    MPI_Comm_rank(MPI_COMM_WORLD, &comm.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &comm.size);
  }
  const Emitter emit(comm.rank == 0);
  if (options.start_gate && use_mpi) {
    const std::string message = "usage: --start-gate is for a worker started alone, not under MPI";
    if (comm.rank == 0) std::cerr << "rheosweep-worker: " << message << "\n";
    emit(EventType::error, {{"message", message}, {"kind", "spec"}});
    return kExitBadSpec;
  }
  JobSpec spec;
  std::string spec_problem;
  try {
    spec = load_spec(options);
  } catch (const SpecError& e) {
    spec_problem = e.what();
  }
  // Everything above writes nothing into an existing job directory; a closed gate leaves it so.
  if (options.start_gate && !wait_for_start_gate(*options.start_gate)) return kExitNotStarted;
  if (!spec_problem.empty()) {
    if (comm.rank == 0) std::cerr << "rheosweep-worker: " << spec_problem << "\n";
    emit(EventType::error, {{"message", spec_problem}, {"kind", "spec"}});
    return kExitBadSpec;
  }

  install_exit_handlers();
  try {
    Run run(std::move(spec), options.resume, comm);
    const int code = run.execute();
    disarm_exit_report();
    return code;
  } catch (const WorkerError& e) {
    disarm_exit_report();
    emit(EventType::error, {{"message", e.what()}, {"kind", e.kind()}});
  } catch (const std::exception& e) {
    disarm_exit_report();
    emit(EventType::error, {{"message", e.what()}, {"kind", "internal"}});
  }
  return kExitFailed;
}

}  // namespace rheo::worker
