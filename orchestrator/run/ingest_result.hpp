#pragma once
// The one way a worker's result enters the database: in a live run (StoreSink) and for the
// results found in job directories at the start of a run (recovery.cpp). It validates the
// decoded result against its job (result_check.hpp), ends the attempt of a `failed` verdict,
// records the result and its series (retrying a busy or full database), sets aside a result
// that is not one, and retires the recorded series (recorded_series.hpp).
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "rheo/result_check.hpp"
#include "rheo/result_event.hpp"
#include "rheo/store.hpp"

namespace rheo::run_detail {

/// What became of a result.
enum class Ingested {
  recorded,       ///< result and series stored; the job has its classification
  worker_failed,  ///< the worker's own verdict was `failed`: the attempt and the job failed
  rejected,       ///< not a result of the job: attempt invalid_result, result.json set aside
  not_recorded,   ///< the database refused it after its retries: attempt failed, result.json kept
};

struct IngestOutcome {
  Ingested what = Ingested::recorded;
  std::string message;  ///< the attempt's message ("" when recorded)
};

/// The attempt a result belongs to, and what becomes of its job when the result is unusable.
struct IngestTarget {
  std::int64_t attempt_id = 0;
  std::optional<int> exit_code;  ///< the worker's exit code, recorded with the attempt
  /// The job's status when its result is rejected or not recorded: failed in a live run,
  /// pending for a result found at the start of a run (the job runs again).
  JobStatus unusable_status = JobStatus::failed;
};

/// Ends attempt TARGET as invalid_result with MESSAGE ("invalid result: ...") and keeps
/// JOB_DIR's result.json, if any, as result.json.rejected for inspection.
void reject_result(Store& store, const std::filesystem::path& job_dir, const IngestTarget& target,
                   const std::string& message);

/// Validates RESULT against EXPECTED and ends attempt TARGET accordingly (see Ingested). A
/// StoreError other than a malformed series is retried three times (after 0.25, 0.5 and 1 s)
/// before the result counts as not recorded; a malformed series rejects the result. Throws
/// StoreError only when ending the attempt itself fails.
IngestOutcome ingest_result(Store& store, const ResultEvent& result,
                            const ResultExpectation& expected, const IngestTarget& target);

}  // namespace rheo::run_detail
