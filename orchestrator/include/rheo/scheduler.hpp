#pragma once
// The scheduler: decides which job runs when, on an Executor, and what each worker exit means.
// It owns no processes, files or database: it talks to an Executor (launch/poll/terminate/kill)
// and reports every state change to a SchedulerSink (the runner implements it with the Store).
// Time comes from an injectable Clock so backoff and timeouts are testable without sleeping.
//
// Policy (docs/cli.md, "How run schedules and retries"):
// - Order: most costly first (PlannedJob::cost). No backfill: when the most costly ready job
//   does not fit in the free cores, nothing cheaper overtakes it. A job wanting more cores than
//   the executor has runs alone.
// - Deterministic outcomes are final, never retried: a `result` event (any classification,
//   also "failed"; one that does not decode ends the attempt invalid_result, with the decoder's
//   reason), an `error` event of any kind but io and checkpoint, exit code 2 (bad spec).
// - Transient outcomes are retried with exponential backoff, up to max_attempts failures in
//   this run: a crash (a signal, or a non-zero exit without an error event), an `error` of kind
//   io, an exit 0 without a result event, an executor that says the worker was lost, a launch
//   that failed. The retry resumes from the last checkpoint when one was seen.
// - Exit 75 (checkpointed) while the scheduler did not ask for it: someone else stopped the
//   worker; it is relaunched with --resume at once if it wrote a checkpoint past the newest
//   one known (progress: a Slurm time limit, say). One that repeats an earlier step, or wrote
//   none, made no progress: it counts as a failed attempt and is retried with backoff, up to
//   max_attempts, like a crash.
// - Per-job timeout: SIGTERM at the deadline (the worker checkpoints and exits 75), SIGKILL
//   after the grace period; the job ends `failed` with outcome "timeout", not retried (the same
//   job would time out again). Its checkpoint stays in the job directory.
// - Stop (SIGINT/SIGTERM of the orchestrator): nothing new starts, running workers get
//   SIGTERM (SIGKILL after the grace period, or at once on a second stop), and each attempt
//   ends as "checkpointed" or "interrupted" with the job back to pending.
// - Prestart (executors that support gated launches, Executor::supports_gated_launch, once a
//   worker's `hello` has said `"start_gate": true`, i.e. the worker command takes
//   --start-gate; a worker that does not say so is never launched with it): when every core
//   is busy and the next ready job in the order above needs one core and no
//   launcher (no mpirun), its JOB.json is written and its worker launched now, held at its
//   start gate, at most one per running job and never more than the cores, and not in a step
//   that released one (its loading would compete with the released worker's start). When a
//   core frees, the prestarted workers are released first, in the order they were
//   prestarted, before anything else of that step (a finished job's result is recorded
//   after). A core frees at a worker's exit, or already when its `result` event comes in: a
//   worker has only its exit left then, and its cores go to prestarted workers at once (so
//   for about a millisecond one more worker than the cores runs). A prestarted
//   worker is not an attempt until released: its attempt is recorded (on_launching_started)
//   just before its gate opens, its timeout counts from then. A stop cancels the gates (the
//   workers exit 76, their jobs stay pending, no attempt). A prestarted worker that exits
//   before its release (it crashed while loading) leaves no attempt either; its job goes back
//   to the queue and is launched without a gate next time, where a failure counts.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "rheo/attempt_outcome.hpp"
#include "rheo/executor.hpp"
#include "rheo/protocol.hpp"
#include "rheo/result_event.hpp"

namespace rheo {

/// Field KEY of a worker event as text: a string as is, a number or other value as JSON,
/// FALLBACK when absent or null. Never throws (workers' output is data, not code).
std::string event_text(const nlohmann::json& body, const char* key, const std::string& fallback);

/// The `step` of a checkpoint (or progress) event: a non-negative integer below 2^63, else
/// nullopt (a step of 1e30 or 2^64-1 is not one; it must not become INT64_MIN or -1).
std::optional<std::int64_t> event_step(const nlohmann::json& body);

/// Monotonic time source.
class Clock {
 public:
  using time_point = std::chrono::steady_clock::time_point;
  virtual ~Clock() = default;
  virtual time_point now() const = 0;
};

/// std::chrono::steady_clock.
class SteadyClock final : public Clock {
 public:
  time_point now() const override { return std::chrono::steady_clock::now(); }
};

/// One job as the scheduler sees it.
struct ScheduledJob {
  std::string job_id;
  std::filesystem::path job_dir;  ///< holds JOB.json
  int cores = 1;                  ///< cores it occupies while running (MPI ranks)
  double cost = 0;                ///< expected cost; higher runs first
  bool resume = false;            ///< first launch resumes from the job dir's checkpoint
  /// Prepended to the worker command for this job, e.g. {"/usr/bin/mpirun", "-np", "4"}.
  std::vector<std::string> launcher;
  std::int64_t N = 0;  ///< particles, passed on in LaunchRequest::N
  int ranks = 1;       ///< MPI ranks, passed on in LaunchRequest::ranks
  /// The step of the newest checkpoint known (the database's, then each attempt's): a
  /// checkpoint event is progress only past it.
  std::optional<std::int64_t> checkpoint_step{};
};

/// What becomes of the job after an attempt.
enum class JobDisposition {
  finished,  ///< has its result; never runs again
  failed,    ///< final failure in this run
  retry,     ///< will be launched again in this run (after `retry_delay`)
  stopped,   ///< back to pending: the run is stopping
};

struct AttemptEnd {
  AttemptOutcome outcome = AttemptOutcome::crashed;
  JobDisposition disposition = JobDisposition::failed;
  std::optional<int> exit_code;
  std::optional<int> signal;
  std::string message;                ///< human-readable reason ("" for a clean result)
  std::optional<ResultEvent> result;  ///< the decoded `result` event when outcome == result
  int attempt = 0;                    ///< 1-based attempt number within this run
  bool resume_next = false;           ///< the retry resumes from a checkpoint
  std::chrono::milliseconds retry_delay{0};
};

/// Receives every state change. Calls come from Scheduler::step() on the caller's thread.
/// A sink that throws aborts step() with that exception (the run is broken, e.g. the DB
/// failed); the scheduler's state stays consistent so the caller can stop() and drain.
class SchedulerSink {
 public:
  virtual ~SchedulerSink() = default;
  /// Before each launch of JOB, ahead of on_launching(): makes its job directory ready
  /// (JOB.json), so that a run of many jobs writes each one's files only when it starts. A
  /// returned message means the job cannot run (its directory cannot be made or written, its
  /// spec is refused): the attempt ends `launch_failed` with that message and the job fails
  /// at once, without retries. The default has nothing to prepare.
  virtual std::optional<std::string> on_prepare(const ScheduledJob& /*job*/) {
    return std::nullopt;
  }
  /// Just before the executor launches attempt ATTEMPT (1-based, this run) of JOB.
  virtual void on_launching(const ScheduledJob& job, int attempt, bool resume) = 0;
  /// The executor reports the worker running (pid/host/external id).
  virtual void on_started(const ScheduledJob& job, const ExecutorEvent& started) = 0;
  /// A prestarted worker (see the policy above), already running as STARTED says, is about to
  /// be released as attempt ATTEMPT of JOB: on_launching() and on_started() in one, called
  /// before its gate opens, so that the attempt is recorded before the worker can write
  /// anything. The default calls the two.
  virtual void on_launching_started(const ScheduledJob& job, int attempt, bool resume,
                                    const ExecutorEvent& started) {
    on_launching(job, attempt, resume);
    on_started(job, started);
  }
  /// A valid protocol event other than `result` (hello, progress, checkpoint, error).
  virtual void on_event(const ScheduledJob& job, const ParsedEvent& event) = 0;
  /// A stdout line that is not a valid protocol event (logged, never fatal).
  virtual void on_garbage(const ScheduledJob& job, const std::string& line,
                          const std::string& why) = 0;
  /// The attempt is over; END says how and what happens next.
  virtual void on_attempt_end(const ScheduledJob& job, const AttemptEnd& end) = 0;
};

struct SchedulerOptions {
  /// The worker command; the scheduler appends `--job <job_dir>/JOB.json [--resume]`.
  std::vector<std::string> worker_command;
  /// Failed attempts per job in this run before it is given up, >= 1. An attempt that stopped
  /// itself with exit 75 after a new checkpoint (e.g. before a Slurm time limit) made progress
  /// and is not counted.
  int max_attempts = 3;
  std::optional<std::chrono::seconds> timeout;  ///< per-job wall-clock limit
  /// Whether the scheduler enforces `timeout` itself; false leaves it to the executor (it is
  /// still passed in LaunchRequest::timeout), e.g. Slurm, where queue time must not count.
  bool enforce_timeout = true;
  std::chrono::milliseconds kill_grace{30000};  ///< SIGTERM -> SIGKILL delay
  std::chrono::milliseconds backoff_initial{2000};
  double backoff_factor = 2.0;
  std::chrono::milliseconds backoff_max{120000};
  std::chrono::milliseconds max_poll_wait{250};  ///< longest single wait in step()
};

struct SchedulerCounts {
  std::size_t queued = 0;      ///< waiting to start (including those in backoff, and prestarted)
  std::size_t prestarted = 0;  ///< of the queued: launched, held at their start gate
  /// Attempts running that have not sent their result yet: a worker whose result is in has
  /// only its exit left, its core already lent to the next one (the progress line's count).
  std::size_t running = 0;
  std::size_t finished = 0;  ///< with a result
  std::size_t failed = 0;
  std::size_t stopped = 0;  ///< left pending by a stop
  int cores_busy = 0;
};

class Scheduler {
 public:
  Scheduler(Executor& executor, SchedulerSink& sink, const Clock& clock, SchedulerOptions options);

  /// Queues JOB. Throws std::invalid_argument for a duplicate job id or cores < 1.
  void add(ScheduledJob job);

  /// Takes over a worker launched by an earlier orchestrator and re-attached by the executor
  /// (Executor::reattach): it counts as running attempt ATTEMPT of JOB under launch ID,
  /// its events come from later polls. Throws std::invalid_argument like add().
  void adopt(ScheduledJob job, LaunchId id, int attempt = 1);

  /// Launches what fits, waits for executor events (at most max_wait, less when a backoff or a
  /// deadline is due sooner), handles them and the timers. Returns false once nothing is
  /// queued or running (the run is over).
  bool step();

  /// Stop launching; SIGTERM every running worker. A second call SIGKILLs them at once.
  void stop();
  bool stopping() const { return stopping_; }

  /// step() until it returns false.
  void run_to_completion();

  SchedulerCounts counts() const;

 private:
  struct Running {
    ScheduledJob job;
    int attempt = 0;
    bool resume = false;
    Clock::time_point started_at;
    std::optional<Clock::time_point> deadline;
    std::optional<Clock::time_point> kill_at;
    bool terminate_for_timeout = false;
    bool terminate_for_stop = false;
    bool killed = false;
    bool not_prepared = false;  ///< on_prepare() refused the job: final, never retried
    bool gate_failed = false;   ///< released from prestart, but its gate could not be opened
    std::optional<ResultEvent> result;
    /// Why the attempt's `result` event does not decode (decode_result_event): it ends
    /// invalid_result with that reason.
    std::optional<std::string> result_problem;
    std::optional<WorkerError> error;  ///< the first `error` event
    /// Cores that prestarted workers took when this worker's result came in, before its exit
    /// (lend_cores_after_result); until the exit they are counted in cores_busy_ for both.
    int cores_lent = 0;
    bool saw_checkpoint = false;
    bool checkpointed_now = false;  ///< a checkpoint past job.checkpoint_step came in this attempt
    int failures = 0;               ///< failed attempts of this job before this one
  };
  struct Queued {
    ScheduledJob job;
    int attempts_done = 0;  ///< attempts already made in this run
    int failures = 0;       ///< of which failed (see SchedulerOptions::max_attempts)
    bool resume = false;
    Clock::time_point ready_at;
    bool no_prestart = false;  ///< its prestarted worker died at its gate: launch it ungated
  };
  /// A job whose worker was launched held at its start gate; still queued, not an attempt.
  struct Prestarted {
    LaunchId id = 0;
    Queued queued;
    std::optional<ExecutorEvent> started;  ///< the executor's `started` event, once seen
    bool cancelled = false;                ///< its gate was closed by stop()
    bool killed = false;                   ///< and then killed by a second stop()
  };

  struct Ended {
    Running run;
    AttemptEnd end;
  };

  void flush_ended();
  void launch_ready();
  void launch(std::size_t queue_index);
  void prestart_from(std::size_t queue_index);
  /// Releases prestarted workers onto FREE_CORES cores (none that BATCH shows exiting);
  /// returns the cores they took.
  int release_prestarted(int free_cores, const std::vector<ExecutorEvent>& batch);
  /// After a line of running worker ID: once its result is in, and its exit is not in BATCH,
  /// lends its cores to prestarted workers (Running::cores_lent).
  void lend_cores_after_result(LaunchId id, const std::vector<ExecutorEvent>& batch);
  void handle_prestarted(const ExecutorEvent& event);
  Running start_attempt(Queued q) const;
  /// Ends attempt RUN, whose job on_prepare() refused with PROBLEM: launch_failed, final.
  void refuse_unprepared(Running run, std::string problem);
  LaunchRequest request_for(const Running& run) const;
  void handle(const ExecutorEvent& event);
  void handle_line(Running& run, const std::string& text);
  void handle_exit(LaunchId id, Running run, const ExecutorEvent& event);
  void finish(Running& run, AttemptEnd end, bool saw_checkpoint);
  void check_timers();
  std::chrono::milliseconds wait_budget() const;
  std::chrono::milliseconds backoff(int attempts_done) const;
  void requeue(ScheduledJob job, int attempts_done, int failures, bool resume,
               Clock::time_point ready_at, bool no_prestart = false);

  Executor& executor_;
  SchedulerSink& sink_;
  const Clock& clock_;
  SchedulerOptions options_;
  std::vector<Queued> queue_;  ///< sorted by cost, most costly first
  std::map<LaunchId, Running> running_;
  std::vector<Prestarted> prestarted_;  ///< in the order they were prestarted
  std::vector<Ended> ended_;            ///< exited in this step, reported at its end
  std::map<std::string, bool> known_;   ///< every job id ever added
  int cores_busy_ = 0;
  bool stopping_ = false;
  int stop_requests_ = 0;
  bool worker_takes_gate_ = false;  ///< a hello said "start_gate": true
  bool released_in_step_ = false;   ///< this step() released a prestarted worker
  std::size_t finished_ = 0, failed_ = 0, stopped_ = 0;
};

}  // namespace rheo
