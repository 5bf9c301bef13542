#pragma once
// LocalExecutor: workers as child processes of the orchestrator (Boost.Process).
// - argv is executed directly (no shell); the working directory is the job directory;
//   stdin is /dev/null.
// - each worker leads its own process group, so terminate()/kill() reach its children too
//   (SIGTERM / SIGKILL to the group);
// - stdout is read line by line by one reader thread per worker and delivered by poll(); the
//   worker's exit ends the reading (a descendant that keeps the pipe open does not hold it);
// - stderr is appended to <job_dir>/worker.stderr;
// - the exit is reported with the exit code, or the signal that ended the worker;
// - a gated launch (LaunchRequest::gated) gets one end of a socket pair as descriptor
//   kStartGateFd; release() sends it one byte, cancel() closes it, and the orchestrator's end
//   closes with the orchestrator (close-on-exec, held by no other process), so a gated worker
//   of an orchestrator that died exits kExitNotStarted.
// LaunchRequest::timeout is not enforced here: the Scheduler enforces timeouts.
#include <cstddef>
#include <memory>

#include "rheo/executor.hpp"

namespace rheo {

/// The backend name of the local executor (`run --backend local`, attempts.executor). Its
/// workers are processes of this machine: the runner finds and stops those an orchestrator
/// that died left behind, in /proc.
inline constexpr const char* kLocalExecutorName = "local";

/// Longest stdout line of a worker delivered whole (1 MiB; events are a few kB). A longer line
/// is delivered as "[line of N bytes truncated] " followed by its first kMaxWorkerLineBytes
/// bytes, which is not an event.
inline constexpr std::size_t kMaxWorkerLineBytes = std::size_t{1} << 20;

class LocalExecutor final : public Executor {
 public:
  /// CORES: the capacity reported to the scheduler (-j), >= 1.
  explicit LocalExecutor(int cores);
  /// SIGKILLs the process group of every worker still running and reaps it.
  ~LocalExecutor() override;
  LocalExecutor(const LocalExecutor&) = delete;
  LocalExecutor& operator=(const LocalExecutor&) = delete;

  int capacity() const override;
  /// Throws std::runtime_error naming the executable and the job when the worker cannot be
  /// started (missing executable, unwritable job directory, ...).
  LaunchId launch(const LaunchRequest& request) override;
  std::vector<ExecutorEvent> poll(std::chrono::milliseconds timeout) override;
  void terminate(LaunchId id) override;
  void kill(LaunchId id) override;
  std::size_t active() const override;
  bool supports_gated_launch() const override;
  bool release(LaunchId id) override;
  void cancel(LaunchId id) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Number of cores of this machine (at least 1).
int hardware_cores();

}  // namespace rheo
