#pragma once
// The Slurm executor: runs workers as Slurm batch jobs (sbatch), watches them through files in
// each job directory plus squeue/scontrol (sacct and jobcomp/filetxt when the cluster has
// them), and stops them with scancel. User documentation: docs/slurm.md.
//
// Files per job directory (one attempt; the previous attempt's are moved to slurm-previous/):
//   slurm-job.sh      the worker wrapper run by the batch job (records the files below)
//   slurm-batch.sh    the batch script of an unpacked job (packed jobs: submissions dir)
//   slurm.job_id      the Slurm id ("123" or "123_4" for an array task), written at submission
//   slurm.started     "<slurm id> <host> <pid> <epoch seconds>" once the worker starts
//   slurm.stdout      the worker's stdout: protocol lines, tailed by offset
//   slurm.stderr      the worker's stderr
//   slurm.signal      "<signal> <epoch seconds>" if the wrapper received SIGTERM
//   slurm.exit_code   the worker's exit status ($?), written when it ends
//   slurm.claim/      packed allocations only: made by whoever takes the job (the allocation
//                     to run it, or the orchestrator to withdraw it)
//   slurm.cancel      packed allocations only: "TERM" or "KILL" for the running worker
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "rheo/backend_settings.hpp"
#include "rheo/executor.hpp"

namespace rheo {

/// What a finished Slurm job means for the scheduler.
struct SlurmOutcome {
  std::string reason;  ///< "Slurm TIMEOUT (time limit 00:05:00)", ...
  bool transient = false;
};
/// The retry policy for a Slurm job state (long names as squeue %T prints them: COMPLETED,
/// FAILED, CANCELLED, TIMEOUT, PREEMPTED, NODE_FAIL, OUT_OF_MEMORY, BOOT_FAIL, DEADLINE, ...)
/// when the worker recorded no exit status of its own.
SlurmOutcome outcome_for_slurm_state(const std::string& state, const std::string& time_limit);
/// True for states after which the job will not run again (everything but PENDING, RUNNING,
/// CONFIGURING, COMPLETING, SUSPENDED, REQUEUED, RESIZING, STOPPED, SIGNALING, STAGE_OUT).
bool is_terminal_slurm_state(const std::string& state);

class SlurmExecutor : public Executor {
 public:
  /// Queries the partition's CPUs when settings.max_queued_cores is 0. Throws
  /// std::runtime_error if Slurm cannot be reached then ("sinfo: ...").
  explicit SlurmExecutor(SlurmSettings settings);
  ~SlurmExecutor() override;
  SlurmExecutor(const SlurmExecutor&) = delete;
  SlurmExecutor& operator=(const SlurmExecutor&) = delete;

  int capacity() const override;
  /// Slurm applies each size class's time_limit and srun starts the ranks.
  ExecutorCapabilities capabilities() const override;
  /// The size class's cores for N (SlurmSettings::size_class_for); without size classes, one
  /// per rank.
  int cores_for(std::int64_t N, int ranks) const override;
  /// Prepares the job directory (moves a previous attempt's slurm.* files to slurm-previous/,
  /// writes slurm-job.sh). Unpacked jobs are submitted at once (sbatch; throws
  /// std::runtime_error with sbatch's message); packed ones at the next poll(), as one array
  /// per size class (an sbatch failure then arrives as an `exited` event).
  /// The size class comes from request.N; without size classes the job gets request.ranks
  /// ranks on request.cores cores.
  /// request.timeout is not used (the scheduler enforces its own timeouts).
  LaunchId launch(const LaunchRequest& request) override;
  /// Events: `started` when the worker begins (external_id = Slurm id, host, pid on that
  /// host); one `line` per stdout line (text without its '\n'; so each line event stands for
  /// text.size() + 1 bytes of slurm.stdout); `exited` when the Slurm job is over.
  std::vector<ExecutorEvent> poll(std::chrono::milliseconds timeout) override;
  /// Running: scancel --batch --signal=TERM (the worker checkpoints, exits 75). Queued:
  /// scancel. Not yet submitted: dropped, reported exited at the next poll.
  void terminate(LaunchId id) override;
  /// scancel: the whole allocation ends now.
  void kill(LaunchId id) override;
  std::size_t active() const override;
  /// adopt() for the runner's recovery: attached, or never_started when adopt() returns nullopt.
  Reattachment reattach(const ReattachRequest& request) override;

  /// Re-attaches to the Slurm job of an attempt recorded before the orchestrator restarted.
  /// EXTERNAL_ID is the Slurm id recorded for the attempt; when empty, the id written at
  /// submission (JOB_DIR/slurm.job_id) is used. Nothing is submitted. Stdout is read from
  /// STDOUT_OFFSET bytes on (0: every line again). Returns nullopt when the job directory
  /// shows no submission at all (the job was never submitted: launch it again). A job that
  /// ended while nobody watched is reported (remaining lines, then exited) by the next polls;
  /// a job already running gets a `started` event again.
  std::optional<LaunchId> adopt(const std::string& job_id, const std::string& external_id,
                                const std::filesystem::path& job_dir,
                                std::uint64_t stdout_offset = 0);

  /// The Slurm id of a launch, once submitted (empty before).
  std::string external_id(LaunchId id) const;
  /// Bytes of slurm.stdout already reported as `line` events.
  std::uint64_t stdout_offset(LaunchId id) const;
  /// Number of sbatch invocations so far (packing makes this much smaller than launches).
  std::size_t submissions() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// The factory the `run` CLI uses for `--backend slurm`.
std::unique_ptr<SlurmExecutor> make_slurm_executor(const SlurmSettings& settings);

}  // namespace rheo
