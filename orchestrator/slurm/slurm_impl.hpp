#pragma once
// SlurmExecutor::Impl, private to orchestrator/slurm/: the state of the Slurm executor and the
// index of where each part of it lives. A job directory is tracked by files (the wrapper
// script writes slurm.started, slurm.stdout, slurm.exit_code; the executor writes
// slurm.job_id); Slurm is asked through sbatch, squeue, scontrol, the jobcomp file and sacct.
// Contract: rheo/slurm_executor.hpp; for users: docs/slurm.md.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "command.hpp"
#include "rheo/slurm_executor.hpp"

namespace rheo {
namespace slurm {

// Files of a job directory (and the shared submissions folder) the executor and its scripts
// use.
inline constexpr const char* kJobIdFile = "slurm.job_id";
inline constexpr const char* kStartedFile = "slurm.started";
inline constexpr const char* kStdoutFile = "slurm.stdout";
inline constexpr const char* kStderrFile = "slurm.stderr";
inline constexpr const char* kSignalFile = "slurm.signal";
inline constexpr const char* kExitCodeFile = "slurm.exit_code";
inline constexpr const char* kWrapperFile = "slurm-job.sh";
inline constexpr const char* kBatchFile = "slurm-batch.sh";
inline constexpr const char* kPreviousDir = "slurm-previous";
inline constexpr const char* kClaimDir = "slurm.claim";
inline constexpr const char* kCancelFile = "slurm.cancel";
/// slurm.job_id while sbatch runs: "submitting <job name> <array index or -1>".
inline constexpr const char* kSubmittingMark = "submitting";
/// How long to wait for Slurm to call a job finished after its exit_code file appeared.
inline constexpr auto kStateAfterExitFile = std::chrono::seconds(30);
/// Smallest pause between two looks at the job directories.
inline constexpr auto kScanInterval = std::chrono::milliseconds(200);
/// Smallest pause between two squeue calls asked for before poll_interval_s is up.
inline constexpr auto kMinQueueRefresh = std::chrono::seconds(1);

// --- text helpers (slurm_text.cpp) -------------------------------------------------------

/// TEXT without leading and trailing blanks and newlines.
std::string trim(const std::string& text);
/// FILE's content, or nullopt if it cannot be opened.
std::optional<std::string> read_small_file(const std::filesystem::path& file);
/// The name of the effective user (squeue -u), or its uid.
std::string current_user();
/// The first line of TEXT, trimmed.
std::string first_line(const std::string& text);
/// "sbatch --parsable x.sh: <its error, else its output, else its exit status>".
std::string command_error(const std::vector<std::string>& argv, const CommandResult& result);
/// An sbatch failure that waiting may fix (controller busy or unreachable).
bool is_transient_sbatch_error(const std::string& message);
/// "KEY=VALUE KEY=VALUE" (scontrol, jobcomp/filetxt) -> the VALUE of KEY, or "".
std::string field_value(const std::string& record, const std::string& key);
/// "CANCELLED by 0" (sacct) -> "CANCELLED".
std::string state_word(const std::string& state);

}  // namespace slurm

struct SlurmExecutor::Impl {
  using Clock = std::chrono::steady_clock;

  struct Launch {
    LaunchId id = 0;
    std::string job_id;
    std::filesystem::path job_dir;
    std::string external_id;  ///< empty until submitted
    std::string time_limit;   ///< as submitted ("00:05:00")
    bool packed = false;
    bool in_allocation = false;  ///< packed into a shared allocation (pack_mode "allocation")
    std::size_t size_class = 0;
    bool submitted = false;
    bool started = false;
    bool terminate_requested = false;
    bool kill_requested = false;
    bool dropped = false;  ///< terminated before submission
    std::string dropped_reason = "terminated before submission to Slurm";
    std::optional<std::string> submit_error;
    bool submit_error_transient = false;
    std::uint64_t offset = 0;
    std::string slurm_state;  ///< last state seen in squeue/scontrol/jobcomp/sacct
    std::string slurm_reason;
    bool seen_in_queue = false;
    bool gone_from_queue = false;
    Clock::time_point submitted_at{};
    std::optional<Clock::time_point> exit_file_seen;
    std::optional<Clock::time_point> finished_without_file;
  };
  SlurmSettings settings;
  std::string user = slurm::current_user();
  LaunchId next_id = 1;
  std::map<LaunchId, Launch> launches;                  ///< not yet reported exited
  std::multimap<std::string, LaunchId> by_external_id;  ///< shared by a packed allocation
  struct PendingPack {
    std::vector<LaunchId> ids;
    Clock::time_point since{};  ///< when the first of them was launched
  };
  std::map<std::size_t, PendingPack> pending_packs;  ///< by size class
  int capacity_cores = 1;
  std::size_t submission_count = 0;
  std::uint64_t array_sequence = 0;
  Clock::time_point last_scan{};
  Clock::time_point last_queue_refresh{};
  bool queue_refresh_wanted = false;
  std::optional<bool> sacct_available;
  std::optional<std::filesystem::path> jobcomp_file;  ///< resolved lazily; empty path: none
  bool jobcomp_resolved = false;

  // --- state and the Executor interface (slurm_executor.cpp)

  explicit Impl(SlurmSettings s);
  Launch& get(LaunchId id);
  /// A job of a packed allocation: withdrawn if nothing claimed it yet, else its worker gets
  /// SIGNAL through slurm.cancel (the other jobs of the allocation go on).
  static void stop_in_allocation(Launch& launch, const std::string& signal);
  void scancel(const Launch& launch, const std::vector<std::string>& options);

  // --- preparing and submitting: single jobs, packed arrays and allocations (submission.cpp)

  static void move_previous_attempt(const std::filesystem::path& job_dir);
  std::vector<std::string> launcher_prefix(int ranks, int cores) const;
  /// Runs sbatch on SCRIPT; returns the job id. Throws std::runtime_error with sbatch's words.
  std::string sbatch(const std::filesystem::path& script, bool& transient);
  void mark_submitted(Launch& launch, const std::string& external_id);
  /// Written before sbatch runs, so that an orchestrator dying between sbatch's acceptance
  /// and the id being written can still find the job (adopt() looks the unique name up).
  static void mark_submitting(const Launch& launch, const std::string& name, long index);
  void submit_single(Launch& launch, int ranks, int cores);
  std::filesystem::path submissions_dir_for(const Launch& first) const;
  /// Submits every pending pack as job arrays of at most max_array_size tasks.
  void flush_packs();
  void submit_array(std::size_t class_index, const std::vector<LaunchId>& ids);
  /// Jobs per packed allocation: pack_slots lanes, each running as many jobs one after
  /// another as fit in pack_max_seconds at the class's time limit (at least one).
  std::size_t allocation_capacity(const std::vector<LaunchId>& ids) const;
  /// One allocation of up to pack_slots cores; lane k runs jobs k, k + slots, ... in turn.
  /// Each job is claimed (mkdir slurm.claim) before it starts, so the orchestrator can
  /// withdraw one that has not started; SIGTERM to the batch shell stops new starts and is
  /// passed to the running wrappers (their workers checkpoint).
  void submit_allocation(const std::vector<LaunchId>& ids);
  void fail_unsubmitted(const std::vector<LaunchId>& ids, const std::string& message,
                        bool transient);

  // --- batch scripts: the worker wrapper and the #SBATCH options (batch_scripts.cpp)

  static void write_wrapper(const Launch& launch, const std::vector<std::string>& command);
  std::string sbatch_header(const std::string& name, const std::string& time_limit, int ranks,
                            int cores, const std::filesystem::path& output,
                            const std::filesystem::path& chdir) const;

  // --- watching: the job directories and squeue (queue.cpp)

  int query_partition_cpus() const;
  /// Reads new complete lines of slurm.stdout (all of it, partial last line too, when FINAL).
  void read_lines(Launch& launch, bool final, std::vector<ExecutorEvent>& events);
  static ExecutorEvent line_event(const Launch& launch, std::string text);
  void check_started(Launch& launch, std::vector<ExecutorEvent>& events);
  void refresh_queue();
  void scan(std::vector<ExecutorEvent>& events);

  // --- the final state of a job squeue no longer lists: scontrol, jobcomp, sacct (final_state.cpp)

  /// For a job squeue no longer lists: scontrol, then jobcomp/filetxt, then sacct.
  void look_up_finished_state(Launch& launch);
  std::optional<std::string> find_jobcomp_record(const std::string& external_id);
  void resolve_jobcomp();
  std::string find_jobcomp_job_by_name(const std::string& name);

  // --- how a job ended, in words (exit_wording.cpp)

  static std::optional<int> read_exit_code(const Launch& launch);
  /// The exited event when the job is over, or nullopt while it is not (yet) known to be.
  std::optional<ExecutorEvent> check_exit(Launch& launch, std::vector<ExecutorEvent>& events);
  std::string job_suffix(const Launch& launch) const;
  ExecutorEvent exited_with_status(const Launch& launch, int status);
  ExecutorEvent exited_by_slurm(const Launch& launch);
  static ExecutorEvent exited(const Launch& launch, ExitCause cause, std::optional<int> code,
                              std::optional<int> signal, std::string reason, bool transient);

  // --- re-attaching after an orchestrator crash (crash_recovery.cpp)

  /// slurm.job_id's content as a Slurm id: "submitting NAME INDEX" (the orchestrator died
  /// while sbatch ran) is looked up by the unique job name in squeue, then the job completion
  /// log, then the started marker; "" when Slurm never accepted the job.
  std::string resolve_recorded_id(const std::filesystem::path& job_dir,
                                  const std::string& recorded);
};

}  // namespace rheo
