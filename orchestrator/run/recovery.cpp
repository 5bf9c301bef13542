#include "recovery.hpp"

#include <spdlog/spdlog.h>

#include <fstream>
#include <set>
#include <vector>

#include "ingest_result.hpp"
#include "job_text.hpp"
#include "leftover_workers.hpp"
#include "rheo/job_files.hpp"
#include "rheo/json_limits.hpp"
#include "rheo/local_executor.hpp"
#include "rheo/protocol.hpp"
#include "rheo/result_event.hpp"
#include "rheo/runner.hpp"
#include "rheo/scheduler.hpp"

namespace rheo::run_detail {
namespace fs = std::filesystem;
using nlohmann::json;

LeftoverResult leftover_result(const fs::path& job_dir, const std::string& job_id) {
  const fs::path file = job_dir / kResultFile;
  std::ifstream in(file, std::ios::binary);
  if (!in) return {};
  auto not_a_result = [](std::string why) {
    LeftoverResult leftover;
    leftover.problem = std::move(why);
    return leftover;
  };
  // A result is a few kB; anything much larger, or nested deeper than any result, is not one.
  std::string text(kMaxResultFileBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kMaxResultFileBytes || json_depth_exceeded_at(text)) {
    return not_a_result("larger than " + std::to_string(kMaxResultFileBytes) +
                        " bytes or nested deeper than " + std::to_string(kMaxJsonDepth) +
                        " levels");
  }
  json doc = json::parse(text, nullptr, false);
  if (!doc.is_object()) return not_a_result("not a JSON object");
  if (!doc.contains("v")) doc["v"] = kProtocolVersion;
  if (!doc.contains("event")) doc["event"] = "result";
  DecodedLine decoded = decode_event_line(doc.dump());
  if (!decoded.event) return not_a_result(decoded.error);
  if (decoded.event->type != EventType::result) return not_a_result("not a result event");
  LeftoverResult leftover;
  try {
    leftover.result = decode_result_event(decoded.event->body);
  } catch (const ResultEventError& e) {
    return not_a_result(e.what());
  }
  if (!leftover.result->job_id.empty() && leftover.result->job_id != job_id) {
    return not_a_result("the result of job " + leftover.result->job_id + ", not of " + job_id);
  }
  return leftover;
}

namespace {

/// Keeps JOB_DIR's result.json as result.json.rejected (for inspection), saying why.
void set_aside(const fs::path& job_dir, const std::string& job_id, const std::string& problem) {
  spdlog::warn("job {}: leftover {} is not a result ({}); kept as {}, the job runs again", job_id,
               kResultFile, problem, kRejectedResultFile);
  std::error_code ec;
  fs::rename(job_dir / kResultFile, job_dir / kRejectedResultFile, ec);
}

}  // namespace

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
    job_files.insert((fs::path(row->job_dir) / kJobFile).string());
  }
  kill_leftover_workers(job_files);
  for (const auto& a : local) {
    const fs::path dir = dirs[a.attempt_id];
    const LeftoverResult leftover = leftover_result(dir, a.job_id);
    if (leftover.problem) set_aside(dir, a.job_id, *leftover.problem);
    if (leftover.result) {
      const auto row = store.job(a.job_id);
      const IngestOutcome ingested =
          ingest_result(store, *leftover.result, expectation(a.job_id, dir, *row),
                        IngestTarget{a.attempt_id, std::nullopt, JobStatus::pending});
      switch (ingested.what) {
        case Ingested::recorded:
        case Ingested::worker_failed:
          spdlog::info("job {}: recorded the result its worker wrote while no orchestrator ran",
                       a.job_id);
          break;
        case Ingested::rejected:
        case Ingested::not_recorded:
          spdlog::warn("job {}: leftover {} not recorded ({}); the job runs again", a.job_id,
                       kResultFile, ingested.message);
          break;
      }
      continue;  // the attempt is ended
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
  const LeftoverResult leftover = leftover_result(dir, row.job_id);
  if (leftover.problem) set_aside(dir, row.job_id, *leftover.problem);
  // A `failed` verdict left behind is not taken over: the job runs again.
  if (!leftover.result || leftover.result->status == Classification::failed) return false;
  // The check needs the job's spec (its sample interval): read it when the row came without.
  const std::optional<JobRow> full = row.spec.is_null() ? store.job(row.job_id) : std::nullopt;
  const std::int64_t attempt = store.begin_attempt(row.job_id, executor, "", 0, "");
  const IngestOutcome ingested =
      ingest_result(store, *leftover.result, expectation(row.job_id, dir, full ? *full : row),
                    IngestTarget{attempt, std::nullopt, JobStatus::pending});
  if (ingested.what != Ingested::recorded) {
    spdlog::warn("job {}: kept {} not recorded ({}); the job runs", row.job_id, kResultFile,
                 ingested.message);
    return false;
  }
  spdlog::info(
      "job {} ({}): recorded the result.json its worker wrote earlier (not recorded "
      "then); not computed again",
      row.job_id, describe(row));
  return true;
}
}  // namespace rheo::run_detail
