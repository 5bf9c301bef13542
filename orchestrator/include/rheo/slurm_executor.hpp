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

#include "rheo/executor.hpp"

namespace rheo {

/// Resources for the jobs of one size class: all jobs with N <= max_N (the first matching
/// class in ascending max_N order; jobs above every class use the last one).
struct SlurmSizeClass {
  std::int64_t max_N = 0;
  std::string time_limit = "01:00:00";  ///< Slurm syntax: "MM", "HH:MM:SS", "D-HH:MM:SS"
  int cores = 1;                        ///< CPUs of the allocation (>= mpi_ranks)
  int mpi_ranks = 1;                    ///< worker processes; > 1 runs under mpi_launcher
};

struct SlurmSettings {
  std::string partition;                  ///< --partition (empty: the cluster's default)
  std::string account;                    ///< --account (empty: the user's default)
  std::string qos;                        ///< --qos (empty: the association's default)
  std::vector<std::string> extra_sbatch;  ///< extra sbatch options, e.g. "--qos=short"
  /// Jobs whose class time limit is at most this many seconds, with one MPI rank, are packed:
  /// the launches between two polls go together, per size class. 0 disables packing.
  std::int64_t pack_max_seconds = 3600;
  /// How packed jobs go together: "array" (one job array, a task per job) or "allocation"
  /// (one allocation of pack_slots cores running its jobs one after another on each core,
  /// lasting at most pack_max_seconds: for many runs much shorter than Slurm's start-up cost).
  std::string pack_mode = "array";
  int pack_slots = 8;  ///< cores of one packed allocation
  /// A pack is submitted once its first job has waited this long for others to join it, or
  /// when it is full (max_array_size tasks, or a full allocation).
  double pack_wait_s = 5.0;
  std::size_t max_array_size = 1000;  ///< tasks per array (keep <= the cluster's MaxArraySize)
  std::vector<SlurmSizeClass> size_classes;  ///< sorted by max_N; at least one (a default)
  double poll_interval_s = 10.0;             ///< seconds between squeue calls
  int checkpoint_signal_lead_s = 300;        ///< SIGTERM this long before the time limit
  /// Prefix for ranks > 1; "{ranks}" and "{cores_per_rank}" are substituted.
  std::vector<std::string> mpi_launcher = {
      "srun", "--ntasks={ranks}", "--cpus-per-task={cores_per_rank}", "--kill-on-bad-exit=1"};
  /// Cores the scheduler may keep submitted at once (Executor::capacity()); 0: the partition's
  /// CPU count from sinfo at construction.
  int max_queued_cores = 0;
  /// Where job-array scripts and manifests go; empty: "<parent of the first job dir>/slurm".
  std::filesystem::path submissions_dir;
  /// How long a finished Slurm job may lack its slurm.exit_code file before the executor
  /// concludes from Slurm's state alone (shared filesystems publish files late).
  double exit_file_grace_s = 3.0;
  /// Command names or paths (for sites that wrap them).
  std::string sbatch = "sbatch", squeue = "squeue", scontrol = "scontrol", scancel = "scancel",
              sacct = "sacct", sinfo = "sinfo";
  std::string job_name_prefix = "rheo-";

  /// The class for a job with N particles.
  const SlurmSizeClass& size_class_for(std::int64_t N) const;
};

/// Reads a campaign's "backend" object: {"slurm": {...}} (or the inner object itself). Every
/// key is optional; see docs/slurm.md for names and defaults. Throws std::invalid_argument
/// naming the field ("backend/slurm/size_classes/1/time_limit: ...") for a wrong value.
SlurmSettings slurm_settings_from_json(const nlohmann::json& backend);

/// Parses a Slurm time limit ("30", "MM:SS", "HH:MM:SS", "D-HH", "D-HH:MM", "D-HH:MM:SS").
/// Throws std::invalid_argument.
std::chrono::seconds parse_slurm_time(const std::string& text);
/// Formats seconds as Slurm's "[D-]HH:MM:SS" (minutes rounded up: Slurm's granularity).
std::string format_slurm_time(std::chrono::seconds limit);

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
  /// Prepares the job directory (moves a previous attempt's slurm.* files to slurm-previous/,
  /// writes slurm-job.sh). Unpacked jobs are submitted at once (sbatch; throws
  /// std::runtime_error with sbatch's message); packed ones at the next poll(), as one array
  /// per size class (an sbatch failure then arrives as an `exited` event).
  /// The size class comes from N in JOB.json in the job directory (request.cores if absent).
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

/// The factory the `run` CLI uses for `--backend slurm` (a SlurmExecutor, so that the runner
/// can adopt() the attempts left open by an earlier orchestrator; it converts to
/// std::unique_ptr<Executor>).
std::unique_ptr<SlurmExecutor> make_slurm_executor(const SlurmSettings& settings);

}  // namespace rheo
