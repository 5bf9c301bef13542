#include "recovery.hpp"

#include <spdlog/spdlog.h>

#include <fstream>
#include <set>
#include <vector>

#include "job_text.hpp"
#include "leftover_workers.hpp"
#include "recorded_series.hpp"
#include "rheo/json_limits.hpp"
#include "rheo/local_executor.hpp"
#include "rheo/protocol.hpp"
#include "rheo/result_check.hpp"
#include "rheo/result_event.hpp"
#include "rheo/runner.hpp"
#include "rheo/scheduler.hpp"

namespace rheo::run_detail {
namespace fs = std::filesystem;
using nlohmann::json;

std::optional<json> leftover_result(const fs::path& job_dir, const std::string& job_id) {
  std::ifstream in(job_dir / "result.json", std::ios::binary);
  if (!in) return std::nullopt;
  // A result is a few kB; anything much larger, or nested deeper than any result, is not one.
  std::string text(kMaxResultFileBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kMaxResultFileBytes || json_depth_exceeded_at(text)) {
    spdlog::warn(
        "{}: not a result (larger than {} bytes or nested deeper than {} levels); "
        "ignored",
        (job_dir / "result.json").string(), kMaxResultFileBytes, kMaxJsonDepth);
    return std::nullopt;
  }
  json doc = json::parse(text, nullptr, false);
  if (!doc.is_object()) return std::nullopt;
  if (!doc.contains("v")) doc["v"] = kProtocolVersion;
  if (!doc.contains("event")) doc["event"] = "result";
  DecodedLine decoded = decode_event_line(doc.dump());
  if (!decoded.event || decoded.event->type != EventType::result) return std::nullopt;
  if (event_text(decoded.event->body, "job_id", job_id) != job_id) return std::nullopt;
  return decoded.event->body;
}

std::map<std::string, Adopted> recover(Store& store, Executor& executor,
                                       const std::string& executor_name) {
  std::map<std::string, Adopted> adopted;
  const auto open = store.open_attempts();
  if (open.empty()) return adopted;
  std::set<std::string> job_files;
  std::map<std::int64_t, fs::path> dirs;
  std::vector<AttemptRow> local;
  for (const auto& a : open) {
    auto row = store.job(a.job_id);
    if (!row) continue;
    dirs[a.attempt_id] = row->job_dir;
    if (a.executor == executor_name) {
      const Reattachment r = executor.reattach({a.job_id, row->job_dir, a.external_id, 0});
      if (r.kind == Reattachment::Kind::attached) {
        adopted[a.job_id] = Adopted{r.id, a.attempt_id};
        spdlog::info("job {}: re-attached to {}", a.job_id, r.description);
        continue;
      }
      if (r.kind == Reattachment::Kind::never_started) {
        store.abandon_attempt(a.attempt_id, "orchestrator stopped before the " + executor_name +
                                                " executor accepted attempt " +
                                                std::to_string(a.attempt_id));
        continue;
      }
    } else if (a.executor != kLocalExecutorName) {
      throw RunError("attempt " + std::to_string(a.attempt_id) + " of job " + a.job_id +
                     " runs under " + a.executor + " (job " +
                     (a.external_id.empty() ? std::string("?") : a.external_id) +
                     "); run with --backend " + a.executor + " to re-attach it");
    }
    local.push_back(a);
    job_files.insert((fs::path(row->job_dir) / "JOB.json").string());
  }
  kill_leftover_workers(job_files);
  for (const auto& a : local) {
    const fs::path dir = dirs[a.attempt_id];
    std::optional<json> result = leftover_result(dir, a.job_id);
    if (result) {
      const auto row = store.job(a.job_id);
      if (auto problem = result_problem(*result, expectation(a.job_id, dir, *row))) {
        spdlog::warn(
            "job {}: leftover result.json is not a result ({}); kept as "
            "result.json.rejected, the job runs again",
            a.job_id, *problem);
        std::error_code ec;
        fs::rename(dir / "result.json", dir / "result.json.rejected", ec);
        result.reset();
      }
    }
    if (result) {
      const auto status = parse_classification(event_text(*result, "status", ""));
      try {
        if (status == Classification::failed) {
          store.end_attempt(a.attempt_id, std::nullopt, AttemptOutcome::failed,
                            event_text(*result, "reason", "worker reported failure"),
                            JobStatus::failed);
        } else {
          const ResultEvent decoded = decode_result_event(*result);
          store.record_result(a.attempt_id, a.job_id, decoded, decoded.series_file);
          retire_recorded_series(dir, decoded.series_file);
        }
        spdlog::info("job {}: recorded the result its worker wrote while no orchestrator ran",
                     a.job_id);
        continue;
      } catch (const std::runtime_error& e) {  // StoreError or ResultEventError
        spdlog::warn("job {}: leftover result.json not usable ({}); the job runs again", a.job_id,
                     e.what());
      }
    }
    const std::string reason = "orchestrator stopped while attempt " +
                               std::to_string(a.attempt_id) + " ran (pid " + std::to_string(a.pid) +
                               " on " + (a.host.empty() ? std::string("?") : a.host) +
                               "); worker stopped";
    store.abandon_attempt(a.attempt_id, reason);
    spdlog::info("job {}: {}; it resumes from its last checkpoint", a.job_id, reason);
  }
  return adopted;
}

bool record_kept_result(Store& store, const std::string& executor, const JobRow& row,
                        const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir / "result.json", ec)) return false;
  const auto result = leftover_result(dir, row.job_id);
  if (!result ||
      parse_classification(event_text(*result, "status", "")) == Classification::failed) {
    return false;
  }
  // The check needs the job's spec (its sample interval): read it when the row came without.
  const std::optional<JobRow> full = row.spec.is_null() ? store.job(row.job_id) : std::nullopt;
  if (result_problem(*result, expectation(row.job_id, dir, full ? *full : row))) return false;
  const std::int64_t attempt = store.begin_attempt(row.job_id, executor, "", 0, "");
  try {
    const ResultEvent decoded = decode_result_event(*result);
    store.record_result(attempt, row.job_id, decoded, decoded.series_file);
    retire_recorded_series(dir, decoded.series_file);
  } catch (const SeriesFormatError& e) {
    // Bad content: set aside (result.json.rejected) instead of failing again every run.
    store.end_attempt(attempt, std::nullopt, AttemptOutcome::invalid_result,
                      std::string("invalid result: /series_file: ") + e.what(), JobStatus::pending);
    fs::rename(dir / "result.json", dir / "result.json.rejected", ec);
    return false;
  } catch (const std::runtime_error& e) {  // StoreError or ResultEventError
    store.end_attempt(attempt, std::nullopt, AttemptOutcome::crashed,
                      std::string("kept result.json could not be recorded: ") + e.what(),
                      JobStatus::pending);
    return false;
  }
  spdlog::info(
      "job {} ({}): recorded the result.json its worker wrote earlier (not recorded "
      "then); not computed again",
      row.job_id, describe(row));
  return true;
}
}  // namespace rheo::run_detail
