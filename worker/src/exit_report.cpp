#include "exit_report.hpp"

#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include "event_output.hpp"
#include "rheo/protocol.hpp"

namespace rheo::worker {
namespace {

namespace fs = std::filesystem;

// ---- process-wide state used by the signal and atexit handlers ----------------------------

std::atomic<int> g_stop_signal{0};

void on_stop_signal(int signal) {
  g_stop_signal.store(signal);
}

/// While armed, an exit() from inside LAMMPS is turned into an `error` event carrying LAMMPS's
/// message from the job's log.
struct ExitReporter {
  bool armed = false;
  bool emits = true;  ///< rank 0
  char log_file[4096] = {0};
  /// Set while LAMMPS reads this restart file: an error then is the checkpoint's (kind
  /// "checkpoint", the message names the file), so the orchestrator starts the job afresh.
  char restart_file[4096] = {0};
};
ExitReporter g_exit_reporter;

/// The `error` line written when LAMMPS crashes (SIGSEGV, SIGBUS, SIGFPE, SIGILL, or SIGABRT
/// from an uncaught std::bad_alloc) while reading a restart file: a restart file that passed the
/// cheap checks but is garbage inside ends as an unusable checkpoint, not as a crash.
char g_crash_line[8192];
std::size_t g_crash_line_size = 0;

void on_crash_reading_restart(int) {
  if (g_crash_line_size > 0 && ::write(STDOUT_FILENO, g_crash_line, g_crash_line_size) < 0) {
    // nothing more can be done inside a signal handler
  }
  ::_exit(kExitFailed);
}

/// SIGTERM/SIGINT while LAMMPS reads a restart file: garbage can keep read_restart looping, and
/// there is nothing to checkpoint yet, so the signal ends the process as by default (the
/// checkpoint on disk is untouched) instead of waiting for a sample that never comes.
void on_stop_reading_restart(int signal) {
  ::signal(signal, SIG_DFL);
  ::raise(signal);
}

}  // namespace

void install_exit_handlers() {
  static bool handlers_installed = false;
  if (!handlers_installed) {
    std::atexit(report_exit_inside_lammps);
    std::signal(SIGTERM, on_stop_signal);
    std::signal(SIGINT, on_stop_signal);
    handlers_installed = true;
  }
}

bool stop_requested() {
  return g_stop_signal.load() != 0;
}

void arm_exit_report(const fs::path& lammps_log, bool emits) {
  std::snprintf(g_exit_reporter.log_file, sizeof g_exit_reporter.log_file, "%s",
                lammps_log.c_str());
  g_exit_reporter.emits = emits;
  g_exit_reporter.armed = true;
}

void disarm_exit_report() {
  g_exit_reporter.armed = false;
}

void report_exit_inside_lammps() {
  if (!g_exit_reporter.armed || !g_exit_reporter.emits) return;
  g_exit_reporter.armed = false;
  g_crash_line_size = 0;  // an abort() after this report must not add a second error line
  std::string message = lammps_error_from_log(g_exit_reporter.log_file);
  if (message.empty()) {
    message = "LAMMPS ended the process without an ERROR line in " +
              std::string(g_exit_reporter.log_file);
  }
  const bool reading_restart = g_exit_reporter.restart_file[0] != '\0';
  if (reading_restart) {
    message = std::string(g_exit_reporter.restart_file) +
              ": unusable checkpoint: LAMMPS cannot read the restart file: " + message;
  }
  emit_event_line(EventType::error,
                  {{"message", message}, {"kind", reading_restart ? "checkpoint" : "lammps"}});
}

std::string lammps_error_from_log(const fs::path& log_file) {
  std::ifstream in(log_file);
  if (!in) return "";
  std::string line, error, last_command;
  while (std::getline(in, line)) {
    if (line.starts_with("ERROR")) {
      error = line;
      last_command.clear();
    } else if (!error.empty() && line.starts_with("Last command:")) {
      last_command = line;
    }
  }
  if (error.empty()) return "";
  return last_command.empty() ? error : error + " | " + last_command;
}

RestartReadGuard::RestartReadGuard(const fs::path& restart, bool emits) {
  std::snprintf(g_exit_reporter.restart_file, sizeof g_exit_reporter.restart_file, "%s",
                restart.c_str());
  const std::string line =
      emits
          ? encode_event(
                EventType::error,
                {{"message", restart.string() + ": unusable checkpoint: LAMMPS crashed reading the "
                                                "restart file"},
                 {"kind", "checkpoint"}}) +
                "\n"
          : std::string();
  g_crash_line_size = std::min(line.size(), sizeof g_crash_line);
  std::memcpy(g_crash_line, line.data(), g_crash_line_size);
  struct sigaction crash {};
  crash.sa_handler = on_crash_reading_restart;
  sigemptyset(&crash.sa_mask);
  struct sigaction stop {};
  stop.sa_handler = on_stop_reading_restart;
  sigemptyset(&stop.sa_mask);
  for (std::size_t i = 0; i < kSignals.size(); ++i) {
    const bool is_stop = kSignals[i] == SIGTERM || kSignals[i] == SIGINT;
    ::sigaction(kSignals[i], is_stop ? &stop : &crash, &old_[i]);
  }
}

RestartReadGuard::~RestartReadGuard() {
  for (std::size_t i = 0; i < kSignals.size(); ++i) ::sigaction(kSignals[i], &old_[i], nullptr);
  g_crash_line_size = 0;
  g_exit_reporter.restart_file[0] = '\0';
}

}  // namespace rheo::worker

/// LAMMPS's per-rank errors (error->one: neighbor list overflow, ...) end in MPI_Abort, which
/// skips atexit handlers. This definition interposes the MPI library's (the executable's symbol
/// wins for calls from liblammps) so that such an error, too, becomes an `error` event with
/// LAMMPS's message; then it aborts through the profiling interface as MPI_Abort would.
extern "C" int MPI_Abort(MPI_Comm comm, int errorcode) {
  std::fflush(nullptr);  // LAMMPS's log stream holds the ERROR line
  rheo::worker::report_exit_inside_lammps();
  return PMPI_Abort(comm, errorcode);
}
