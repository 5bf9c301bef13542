#pragma once
// Recovery at the start of `run`: the attempts a crashed orchestrator left open are re-attached
// (Executor::reattach), or their workers stopped and the results they completed meanwhile
// recorded; a result.json a worker wrote but the store never recorded is recorded instead of
// computed again.
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "rheo/executor.hpp"
#include "rheo/result_event.hpp"
#include "rheo/store.hpp"

namespace rheo::run_detail {

/// Largest result.json read back from a job directory (real ones are a few kB).
constexpr std::size_t kMaxResultFileBytes = std::size_t{4} << 20;

/// What a worker left in JOB_DIR/result.json: nothing (no file), a decoded result naming JOB_ID
/// or no job, or why the file is not one (too large or deep, not JSON, not a result event,
/// a field that does not decode, another job's).
struct LeftoverResult {
  std::optional<ResultEvent> result;
  std::optional<std::string> problem;
};
LeftoverResult leftover_result(const std::filesystem::path& job_dir, const std::string& job_id);

/// Attempts the executor re-attached (their workers run on): the result maps their job ids to
/// the executor's launch id and the attempt id.
struct Adopted {
  LaunchId launch = 0;
  std::int64_t attempt_id = 0;
};

/// Ends the attempts a crashed orchestrator left open. An attempt of this run's executor is
/// re-attached when the executor can (Executor::reattach). Local workers are killed; a result
/// such a worker completed meanwhile (result.json) is recorded instead of recomputed. An
/// attempt of another executor that re-attaches makes the run refuse to start (no job may
/// run twice).
std::map<std::string, Adopted> recover(Store& store, Executor& executor,
                                       const std::string& executor_name);

/// A job that is to run but whose worker already finished: a valid result.json in DIR that
/// was never recorded (the store failed while recording it, or the database was restored from
/// a backup). Records it under a new attempt and returns true; the job is not computed again.
/// A result.json that does not decode is set aside as result.json.rejected; one that decodes
/// but is not a result of the job ends that attempt invalid_result (set aside too); a `failed`
/// verdict is left alone. In each case the job runs (false).
bool record_kept_result(Store& store, const std::string& executor, const JobRow& row,
                        const std::filesystem::path& dir);

}  // namespace rheo::run_detail
