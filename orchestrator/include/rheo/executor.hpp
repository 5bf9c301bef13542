#pragma once
// The executor interface: how the scheduler starts, watches and stops workers. Implementations:
// LocalExecutor (Boost.Process), SlurmExecutor (sbatch/squeue/scancel), and fakes in tests.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace rheo {

/// What to launch: one worker invocation for one job.
struct LaunchRequest {
  std::string job_id;
  std::filesystem::path job_dir;  ///< holds JOB.json; the worker writes only here
  std::vector<std::string> argv;  ///< full argument vector, argv[0] = worker executable
  int cores = 1;                  ///< cores the job occupies
  std::int64_t N = 0;             ///< particles (JOB.json's N): Slurm picks the size class by it
  int ranks = 1;                  ///< MPI ranks the job wants (JOB.json's mpi_ranks)
  bool resume = false;            ///< argv already carries --resume when true
  std::optional<std::chrono::seconds> timeout;  ///< wall-clock limit, if any
  /// Start the worker held at its start gate (rheo/start_gate.hpp): the executor gives it the
  /// gate as descriptor kStartGateFd (argv already carries `--start-gate 3`) and keeps it
  /// closed until release() or cancel(). Only when supports_gated_launch().
  bool gated = false;
};

/// Opaque handle of a launched worker, unique within one executor.
using LaunchId = std::uint64_t;

/// Something that happened to a launched worker.
/// Why a worker is gone (ExecutorEvent::Kind::exited). The scheduler decides on this, on
/// `exit_code`, `signal` and `transient`; `reason` is words for people, never searched.
enum class ExitCause {
  worker,      ///< the worker process ended (`exit_code`), or a signal not sent by the executor
               ///< for one of the causes below killed it (`signal`)
  time_limit,  ///< the executor ended it at its own time limit (Slurm TIMEOUT)
  stopped,     ///< the executor or the cluster ended it otherwise (cancelled, preempted, node
               ///< failure, out of memory, dropped)
  lost,        ///< gone without an exit status (waitpid failed, no trace in Slurm, sbatch
               ///< failed); `transient` says whether a retry may succeed
};

struct ExecutorEvent {
  enum class Kind {
    started,  ///< running (a gated launch: held at its gate); `pid`/`external_id`/`host` set
    line,     ///< one protocol line from the worker's stdout (`text`)
    exited,   ///< the worker is gone: `cause`, and `exit_code` or `signal` when known
  };
  Kind kind;
  LaunchId id = 0;
  std::string text;
  std::optional<int> exit_code;
  std::optional<int> signal;
  ExitCause cause = ExitCause::worker;  ///< on exit
  /// On exit, what the executor knows beyond the cause and the status, for the attempt's
  /// message ("Slurm NODE_FAIL ...", "lost: waitpid failed: ..."); empty when nothing.
  std::string reason;
  bool transient = false;  ///< on exit: the executor believes a retry may succeed
  std::int64_t pid = 0;
  std::string host;
  std::string external_id;  ///< e.g. Slurm job id
};

/// An attempt that an earlier orchestrator started and recorded, to be re-attached.
struct ReattachRequest {
  std::string job_id;
  std::filesystem::path job_dir;
  std::string external_id;          ///< as recorded for the attempt (may be empty)
  std::uint64_t stdout_offset = 0;  ///< protocol bytes already seen (0: every line again)
};

/// What became of a ReattachRequest.
struct Reattachment {
  enum class Kind {
    attached,       ///< watched again under `id`; its events come from later polls
    never_started,  ///< the executor shows no trace of it: launch the job again
    not_supported,  ///< this executor cannot re-attach (its workers die with the orchestrator)
  };
  Kind kind = Kind::not_supported;
  LaunchId id = 0;          ///< when attached
  std::string description;  ///< when attached, for the log: e.g. "Slurm job 1234"
};

/// What an executor does by itself, so that the runner asks instead of branching on which
/// executor it has. The defaults describe processes started on this machine.
struct ExecutorCapabilities {
  /// It applies a wall-clock limit of its own to every job (Slurm's time_limit, which starts
  /// when the job does): the scheduler then times no job (it would count queue time), and
  /// `run --timeout` is not used.
  bool enforces_time_limit = false;
  /// It starts a multi-rank job's ranks itself (srun inside the allocation): the job needs no
  /// MPI launcher in front of the worker.
  bool launches_mpi_ranks = false;
};

class Executor {
 public:
  virtual ~Executor() = default;
  /// Total cores available for jobs.
  virtual int capacity() const = 0;
  virtual ExecutorCapabilities capabilities() const { return {}; }
  /// The cores a job of N particles asking for RANKS MPI ranks occupies under this executor
  /// (LaunchRequest::cores). The default: one per rank.
  virtual int cores_for(std::int64_t N, int ranks) const {
    (void)N;
    return ranks > 1 ? ranks : 1;
  }
  /// Starts a worker. Throws std::runtime_error if it cannot even be launched.
  virtual LaunchId launch(const LaunchRequest& request) = 0;
  /// Events since the last call, waiting at most TIMEOUT for the first one.
  virtual std::vector<ExecutorEvent> poll(std::chrono::milliseconds timeout) = 0;
  /// Asks a worker to stop gracefully (SIGTERM: it checkpoints and exits 75).
  virtual void terminate(LaunchId id) = 0;
  /// Kills a worker and its process group/allocation at once.
  virtual void kill(LaunchId id) = 0;
  /// Workers launched and not yet reported exited (gated ones included).
  virtual std::size_t active() const = 0;
  /// Whether launch() takes LaunchRequest::gated. The default cannot: the scheduler then never
  /// asks for it.
  virtual bool supports_gated_launch() const { return false; }
  /// Opens the gate of a gated worker: it starts its job. False when it could not be opened
  /// (the worker is gone or was not gated, or its gate was opened or cancelled before); the
  /// worker's exit is reported by poll() as always.
  virtual bool release(LaunchId id) {
    (void)id;
    return false;
  }
  /// Closes the gate of a gated worker without opening it: the worker exits kExitNotStarted
  /// (76) having written nothing. No effect on a worker whose gate was opened.
  virtual void cancel(LaunchId id) { (void)id; }
  /// Takes over a worker of an attempt recorded by an earlier orchestrator (recovery after a
  /// crash or a SIGKILL of `run`). Executors whose workers outlive the orchestrator (Slurm)
  /// override it; the default cannot re-attach, and the runner then stops the leftover worker
  /// itself and closes the attempt.
  virtual Reattachment reattach(const ReattachRequest& request) {
    (void)request;
    return {};
  }
};

}  // namespace rheo
