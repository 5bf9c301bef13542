#pragma once
// How the worker's process ends when it does not return from run_worker: SIGTERM/SIGINT become
// a stop request the run loop acts on (checkpoint, exit 75); an exit() or MPI_Abort from inside
// LAMMPS (its error path: no C++ exceptions in Debian's build) becomes an `error` event with
// LAMMPS's message from the job's log; while LAMMPS reads a restart file, its errors and
// crashes are reported as an unusable checkpoint (kind "checkpoint") naming that file, so the
// orchestrator starts the job afresh. Process-wide state: one run per process at a time.
#include <array>
#include <csignal>
#include <filesystem>
#include <string>

namespace rheo::worker {

/// Once per process: the atexit handler report_exit_inside_lammps and the SIGTERM/SIGINT
/// handlers that record a stop request (stop_requested).
void install_exit_handlers();

/// Whether SIGTERM or SIGINT arrived since install_exit_handlers.
bool stop_requested();

/// From now on an exit inside LAMMPS is reported, from LAMMPS_LOG, once; EMITS: this rank
/// speaks the protocol (rank 0), the others report nothing.
void arm_exit_report(const std::filesystem::path& lammps_log, bool emits);

/// The process ends by the worker's own choice from now on: nothing more is reported.
void disarm_exit_report();

/// While armed, turns the LAMMPS log's last error into an `error` event (kind "lammps"; kind
/// "checkpoint" naming the restart file while a RestartReadGuard lives) on stdout, then disarms;
/// a no-op otherwise. Called by the atexit handler and the MPI_Abort interposer.
void report_exit_inside_lammps();

/// The error message in a LAMMPS log: the last "ERROR..." line and the "Last command: ..." line
/// after it, joined with " | "; empty when the log has no ERROR line or cannot be read.
std::string lammps_error_from_log(const std::filesystem::path& log_file);

/// While alive, LAMMPS is reading RESTART: its errors and crashes are reported as an unusable
/// checkpoint naming RESTART (kind "checkpoint"; a crash by SIGSEGV, SIGBUS, SIGFPE, SIGILL or
/// SIGABRT writes the `error` line when EMITS and exits 1), and SIGTERM/SIGINT end the process
/// at once as by default (garbage can keep read_restart looping, and there is nothing to
/// checkpoint yet; the checkpoint on disk is untouched). The destructor restores the handlers.
class RestartReadGuard {
 public:
  RestartReadGuard(const std::filesystem::path& restart, bool emits);
  RestartReadGuard(const RestartReadGuard&) = delete;
  RestartReadGuard& operator=(const RestartReadGuard&) = delete;
  ~RestartReadGuard();

 private:
  static constexpr std::array<int, 7> kSignals{SIGSEGV, SIGBUS,  SIGFPE, SIGILL,
                                               SIGABRT, SIGTERM, SIGINT};
  std::array<struct sigaction, 7> old_{};
};

}  // namespace rheo::worker
