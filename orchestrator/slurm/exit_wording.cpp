// When a Slurm job counts as ended, and the words for how it ended (exit status, checkpoint
// before the time limit, cancelled, timed out, node failure, ...).
#include <csignal>
#include <stdexcept>

#include "rheo/protocol.hpp"
#include "slurm_impl.hpp"

namespace rheo {
namespace fs = std::filesystem;
using namespace slurm;
using Clock = SlurmExecutor::Impl::Clock;

std::optional<int> SlurmExecutor::Impl::read_exit_code(const Launch& launch) {
  const auto text = read_small_file(launch.job_dir / kExitCodeFile);
  if (!text) return std::nullopt;
  try {
    return std::stoi(trim(*text));
  } catch (const std::exception&) {
    return std::nullopt;  // being written; the next scan reads it
  }
}

std::optional<ExecutorEvent> SlurmExecutor::Impl::check_exit(Launch& launch,
                                                             std::vector<ExecutorEvent>& events) {
  const auto now = Clock::now();
  if (launch.dropped)
    return exited(launch, ExitCause::stopped, std::nullopt, SIGTERM,
                  launch.dropped_reason + job_suffix(launch), true);
  if (launch.submit_error)
    return exited(launch, ExitCause::lost, std::nullopt, std::nullopt,
                  "sbatch failed: " + *launch.submit_error, launch.submit_error_transient);
  if (!launch.submitted) return std::nullopt;

  const auto exit_code = read_exit_code(launch);
  const bool slurm_done = is_terminal_slurm_state(launch.slurm_state) || launch.gone_from_queue;
  if (exit_code && (*exit_code == 0 || launch.in_allocation)) {
    // A clean finish needs no word from Slurm; nor does one job of a packed allocation (the
    // allocation goes on with the others).
  } else if (exit_code) {
    if (!launch.exit_file_seen) {
      launch.exit_file_seen = now;
      queue_refresh_wanted = true;
    }
    if (!slurm_done && now - *launch.exit_file_seen < kStateAfterExitFile) {
      queue_refresh_wanted = true;
      return std::nullopt;
    }
  } else {
    if (!slurm_done) return std::nullopt;
    if (!launch.finished_without_file) {
      launch.finished_without_file = now;
      return std::nullopt;
    }
    if (now - *launch.finished_without_file <
        std::chrono::duration<double>(settings.exit_file_grace_s))
      return std::nullopt;
  }
  if (launch.gone_from_queue && !is_terminal_slurm_state(launch.slurm_state))
    look_up_finished_state(launch);
  check_started(launch, events);
  read_lines(launch, true, events);
  return exit_code ? exited_with_status(launch, *exit_code) : exited_by_slurm(launch);
}

std::string SlurmExecutor::Impl::job_suffix(const Launch& launch) const {
  return " [Slurm job " + launch.external_id + "]";
}

ExecutorEvent SlurmExecutor::Impl::exited_with_status(const Launch& launch, int status) {
  const std::string& state = launch.slurm_state;
  const bool killed_by_slurm = state == "CANCELLED" || state == "TIMEOUT" || state == "PREEMPTED" ||
                               state == "NODE_FAIL" || state == "OUT_OF_MEMORY" ||
                               state == "BOOT_FAIL";
  std::optional<int> code = status;
  std::optional<int> signal;
  if (status > 128 && status < 160) {
    code.reset();
    signal = status - 128;
  }
  if (status == 0)
    return exited(launch, ExitCause::worker, 0, std::nullopt,
                  "worker finished" + job_suffix(launch), false);
  if (status == kExitCheckpointed) {
    std::string why;
    if (state == "CANCELLED" || state == "PREEMPTED")
      why = outcome_for_slurm_state(state, launch.time_limit).reason;
    else if (launch.terminate_requested)
      why = "terminated on request (scancel --signal=TERM)";
    else if (fs::exists(launch.job_dir / kSignalFile))
      // Not worded "timeout": the job did not time out, it stopped in time and resumes.
      why = "Slurm time limit " + launch.time_limit + " near: SIGTERM";
    else
      why = "worker stopped";
    return exited(launch, ExitCause::worker, code, std::nullopt,
                  why + ", worker checkpointed (exit 75): resume" + job_suffix(launch), true);
  }
  if (killed_by_slurm) {
    const auto outcome = outcome_for_slurm_state(state, launch.time_limit);
    return exited(launch, state == "TIMEOUT" ? ExitCause::time_limit : ExitCause::stopped, code,
                  signal,
                  outcome.reason + ", worker " +
                      (signal ? "killed by signal " + std::to_string(*signal)
                              : "exit status " + std::to_string(status)) +
                      job_suffix(launch),
                  outcome.transient);
  }
  return exited(launch, ExitCause::worker, code, signal,
                (signal ? "worker killed by signal " + std::to_string(*signal)
                        : "worker exited with status " + std::to_string(status)) +
                    " (see " + (launch.job_dir / kStderrFile).string() + ")" + job_suffix(launch),
                false);
}

ExecutorEvent SlurmExecutor::Impl::exited_by_slurm(const Launch& launch) {
  const auto outcome = outcome_for_slurm_state(launch.slurm_state, launch.time_limit);
  std::string reason = outcome.reason;
  if (!launch.started && launch.in_allocation) {
    return exited(
        launch, ExitCause::lost, std::nullopt, std::nullopt,
        "not started: its packed allocation ended first (" + reason + ")" + job_suffix(launch),
        true);
  }
  if (!launch.started) reason += ", before the worker started";
  if (launch.slurm_state == "FAILED" || launch.slurm_state == "COMPLETED")
    reason += " (see the batch log slurm-*.log)";
  // Transient: no status at all (the scheduler's "lost", retried). Final: killed by Slurm.
  const std::optional<int> signal = outcome.transient ? std::nullopt : std::optional<int>(SIGKILL);
  const ExitCause cause = launch.slurm_state == "TIMEOUT" ? ExitCause::time_limit
                          : outcome.transient             ? ExitCause::lost
                                                          : ExitCause::stopped;
  return exited(launch, cause, std::nullopt, signal, reason + job_suffix(launch),
                outcome.transient);
}

ExecutorEvent SlurmExecutor::Impl::exited(const Launch& launch, ExitCause cause,
                                          std::optional<int> code, std::optional<int> signal,
                                          std::string reason, bool transient) {
  ExecutorEvent event;
  event.kind = ExecutorEvent::Kind::exited;
  event.id = launch.id;
  event.cause = cause;
  event.exit_code = code;
  event.signal = signal;
  event.reason = std::move(reason);
  event.transient = transient;
  event.external_id = launch.external_id;
  return event;
}

}  // namespace rheo
