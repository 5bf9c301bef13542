#include "ingest_result.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <system_error>
#include <thread>

#include "recorded_series.hpp"
#include "rheo/job_files.hpp"

namespace rheo::run_detail {
namespace fs = std::filesystem;

void reject_result(Store& store, const fs::path& job_dir, const IngestTarget& target,
                   const std::string& message) {
  store.end_attempt(target.attempt_id, target.exit_code, AttemptOutcome::invalid_result, message,
                    target.unusable_status);
  std::error_code ec;
  if (fs::exists(job_dir / kResultFile, ec)) {
    fs::rename(job_dir / kResultFile, job_dir / kRejectedResultFile, ec);
  }
}

IngestOutcome ingest_result(Store& store, const ResultEvent& result,
                            const ResultExpectation& expected, const IngestTarget& target) {
  if (auto problem = result_problem(result, expected)) {
    const std::string message = "invalid result: " + *problem;
    reject_result(store, expected.job_dir, target, message);
    return {Ingested::rejected, message};
  }
  if (result.status == Classification::failed) {
    const std::string reason = result.reason.empty() ? "worker reported failure" : result.reason;
    store.end_attempt(target.attempt_id, target.exit_code, AttemptOutcome::failed, reason,
                      JobStatus::failed);
    return {Ingested::worker_failed, reason};
  }
  try {
    for (int retry = 0;; ++retry) {
      try {
        store.record_result(target.attempt_id, expected.job_id, result, result.series_file);
        break;
      } catch (const SeriesFormatError&) {
        throw;  // bad content: no retry fixes it
      } catch (const StoreError& e) {
        if (retry == 3) throw;
        spdlog::warn("job {}: recording its result failed ({}); retrying", expected.job_id,
                     e.what());
        std::this_thread::sleep_for(std::chrono::milliseconds(250) * (1 << retry));
      }
    }
  } catch (const SeriesFormatError& e) {
    // A malformed series.csv row is the worker's output at fault, once: invalid_result.
    const std::string message = std::string("invalid result: /series_file: ") + e.what();
    reject_result(store, expected.job_dir, target, message);
    return {Ingested::rejected, message};
  } catch (const StoreError& e) {
    const std::string message = std::string("result could not be recorded: ") + e.what() +
                                "; kept in " + kResultFile + ", the next run records it";
    store.end_attempt(target.attempt_id, target.exit_code, AttemptOutcome::failed, message,
                      target.unusable_status);
    return {Ingested::not_recorded, message};
  }
  retire_recorded_series(expected.job_dir, result.series_file);
  if (target.exit_code) store.set_attempt_exit_code(target.attempt_id, *target.exit_code);
  return {Ingested::recorded, ""};
}

}  // namespace rheo::run_detail
