// rheosweep-worker --job JOB.json [--resume] [--start-gate FD]: one simulation; protocol on stdout
// (docs/worker-protocol.md), exit codes rheo::WorkerExit.
#include <mpi.h>

#include <CLI/CLI.hpp>
#include <iostream>

#include "rheo/job_spec.hpp"
#include "rheo/protocol.hpp"
#include "rheo/worker/worker.hpp"

int main(int argc, char** argv) try {
  CLI::App app{
      "rheosweep-worker: one stress-controlled shear simulation through the LAMMPS library",
      "rheosweep-worker"};
  rheo::worker::WorkerOptions options;
  app.add_option("--job", options.job_file, "job specification (JOB.json)")->required();
  app.add_flag("--resume", options.resume, "continue from the job directory's last checkpoint");
  int start_gate = -1;
  app.add_option("--start-gate", start_gate,
                 "read and check the job, then wait for one byte on descriptor FD before "
                 "starting it; end of file: exit 76 with nothing written")
      ->option_text("FD")
      ->check(CLI::NonNegativeNumber);
  app.set_version_flag("--version",
                       std::string("rheosweep-worker ") + rheo::worker::kWorkerVersion);
  app.footer(
      "Exit codes: 0 result written (any classification), 1 run failed (error event), 2 bad\n"
      "specification or usage (nothing written), 75 stopped by SIGTERM/SIGINT after a checkpoint,\n"
      "76 its --start-gate closed before it started (nothing written).");
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    std::cout << rheo::encode_event(
                     rheo::EventType::error,
                     {{"message", std::string("usage: ") + e.what()}, {"kind", "spec"}})
              << std::endl;
    return rheo::kExitBadSpec;
  }

  if (start_gate >= 0) options.start_gate = start_gate;

  const bool use_mpi = rheo::worker::launched_under_mpi();
  if (use_mpi) MPI_Init(&argc, &argv);
  const int code = rheo::worker::run_worker(options, use_mpi);
  if (use_mpi) {
    if (code == rheo::kExitFailed) MPI_Abort(MPI_COMM_WORLD, code);
    MPI_Finalize();
  }
  return code;
} catch (const std::exception& e) {  // run_worker reports its own; this is what is left
  std::cerr << "rheosweep-worker: " << e.what() << '\n';
  return rheo::kExitFailed;
} catch (...) {
  std::cerr << "rheosweep-worker: unexpected exception\n";
  return rheo::kExitFailed;
}
