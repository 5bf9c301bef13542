#pragma once
// StoreSink: the Scheduler's sink in `rheosweep run`. Every state change of an attempt goes to
// the Store (begin, launch details, hello, checkpoints, result or failure); results go through
// ingest_result (checked before anything of them is recorded); lines that are not events go to
// the job's protocol-garbage.log, bounded.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>

#include "progress_line.hpp"
#include "rheo/scheduler.hpp"
#include "rheo/store.hpp"

namespace rheo::run_detail {

/// Bounds of protocol-garbage.log: per logged line, and per job and run.
constexpr std::size_t kMaxGarbageLineBytes = 4096;
constexpr std::size_t kMaxGarbageLogBytes = std::size_t{1} << 20;

class StoreSink final : public SchedulerSink {
 public:
  StoreSink(Store& store, std::string executor_name, std::unordered_map<std::string, JobRow> rows,
            Progress& progress)
      : store_(store),
        executor_(std::move(executor_name)),
        rows_(std::move(rows)),
        progress_(progress) {}

  /// A job that joined the run after the sink was made (placement).
  void add_row(JobRow row) {
    std::string id = row.job_id;
    rows_.insert_or_assign(std::move(id), std::move(row));
  }

  /// Creates the job directory and writes JOB.json from the job's row (validated as the worker
  /// would validate it), unless it already holds exactly that.
  std::optional<std::string> on_prepare(const ScheduledJob& job) override;
  void on_launching(const ScheduledJob& job, int attempt, bool resume) override;
  void on_started(const ScheduledJob& job, const ExecutorEvent& started) override;
  /// One transaction: the attempt row with its host and pid (a prestarted worker's release).
  void on_launching_started(const ScheduledJob& job, int attempt, bool resume,
                            const ExecutorEvent& started) override;
  void on_event(const ScheduledJob& job, const ParsedEvent& event) override;
  void on_garbage(const ScheduledJob& job, const std::string& line,
                  const std::string& why) override;
  void on_attempt_end(const ScheduledJob& job, const AttemptEnd& end) override;

  /// An attempt recorded by an earlier orchestrator whose worker was re-attached.
  void adopt(const std::string& job_id, std::int64_t attempt_id) {
    attempt_ids_[job_id] = attempt_id;
  }

  std::size_t failed() const { return failed_; }

 private:
  const JobRow& row(const ScheduledJob& job) const { return rows_.at(job.job_id); }
  /// row() with its spec, read from the store the first time it is needed (the runner reads
  /// its runnable jobs without specs, so that 10^5 of them cost no JSON before a launch).
  const JobRow& row_with_spec(const ScheduledJob& job);
  /// Opens attempt ATTEMPT of JOB: result.json removed, a header in worker.stderr, the
  /// attempt row (with STARTED's host, pid and external id when given).
  void begin(const ScheduledJob& job, int attempt, bool resume, const ExecutorEvent* started);

  Store& store_;
  std::string executor_;
  std::unordered_map<std::string, JobRow> rows_;
  Progress& progress_;
  std::map<std::string, std::int64_t> attempt_ids_;
  std::set<std::string> warned_garbage_;
  std::map<std::string, std::size_t> garbage_bytes_;  ///< logged per job in this run
  std::size_t failed_ = 0;
};

}  // namespace rheo::run_detail
