#include "store_sink.hpp"

#include <spdlog/spdlog.h>

#include "ingest_result.hpp"
#include "job_text.hpp"
#include "rheo/campaign.hpp"
#include "rheo/job_files.hpp"
#include "rheo/job_spec.hpp"
#include "rheo/util/atomic_file.hpp"
#include "rheo/util/encode.hpp"
#include "rheo/util/utc_time.hpp"

namespace rheo::run_detail {
namespace fs = std::filesystem;

const JobRow& StoreSink::row_with_spec(const ScheduledJob& job) {
  JobRow& r = rows_.at(job.job_id);
  if (r.spec.is_null()) {
    if (auto full = store_.job(job.job_id)) r.spec = std::move(full->spec);
  }
  return r;
}

std::optional<std::string> StoreSink::on_prepare(const ScheduledJob& job) {
  // What the database says about the job is checked against the job's identity before
  // anything is written: an edited job_dir (or a job id such as "../../x") would write files
  // elsewhere, an edited spec would run other physics under this job's id.
  const std::string tree = job.job_dir.parent_path().filename().string();
  if (job.job_dir.filename() != job.job_id || tree.size() < 5 ||
      tree.compare(tree.size() - 5, 5, ".jobs") != 0)
    return "job directory " + util::printable(job.job_dir.string()) + " of job " +
           util::printable(job.job_id) +
           " in the database is not <tree>.jobs/<job id> (the database was edited); not run";
  try {
    nlohmann::json doc = row_with_spec(job).spec;
    doc["job_id"] = job.job_id;
    doc["job_dir"] = job.job_dir.string();
    const JobSpec spec = job_spec_from_json(doc);  // refuses a spec the worker would refuse
    if (const std::string id = job_id_from_identity(job_identity(spec)); id != job.job_id)
      return "the stored spec of job " + job.job_id +
             " is not that job's (N=" + std::to_string(spec.N) + ", its identity is " + id +
             "; the database was edited); not run";
    fs::create_directories(job.job_dir);
    util::update_derived_file(job.job_dir / kJobFile, to_json(spec).dump(2) + "\n");
  } catch (const std::exception& e) {
    return "job directory " + job.job_dir.string() + ": " + e.what();
  }
  return std::nullopt;
}

void StoreSink::begin(const ScheduledJob& job, int attempt, bool resume,
                      const ExecutorEvent* started) {
  std::error_code ec;
  fs::remove(job.job_dir / kResultFile, ec);  // a result.json present later is this attempt's
  append_line(job.job_dir / kWorkerStderrFile, "--- rheosweep: attempt " + std::to_string(attempt) +
                                                   (resume ? " (resume)" : "") + " at " +
                                                   util::utc_now() + " ---");
  attempt_ids_[job.job_id] = started ? store_.begin_attempt(job.job_id, executor_, started->host,
                                                            started->pid, started->external_id)
                                     : store_.begin_attempt(job.job_id, executor_, "", 0, "");
}

void StoreSink::on_launching(const ScheduledJob& job, int attempt, bool resume) {
  begin(job, attempt, resume, nullptr);
}

void StoreSink::on_launching_started(const ScheduledJob& job, int attempt, bool resume,
                                     const ExecutorEvent& started) {
  begin(job, attempt, resume, &started);
}

void StoreSink::on_started(const ScheduledJob& job, const ExecutorEvent& started) {
  store_.update_attempt_launch(attempt_ids_.at(job.job_id), started.host, started.pid,
                               started.external_id);
}

void StoreSink::on_event(const ScheduledJob& job, const ParsedEvent& event) {
  const std::int64_t attempt = attempt_ids_.at(job.job_id);
  switch (event.type) {
    case EventType::hello: {
      // A worker that resumed from an older checkpoint says why the newest was unusable.
      const std::string fallback = event_text(event.body, "checkpoint_fallback", "");
      std::string note;
      if (!fallback.empty()) {
        note = "resumed from " + event_text(event.body, "resumed_from", "an older checkpoint") +
               " (the newest checkpoint was unusable: " + fallback + ")";
        progress_.clear();
        spdlog::warn("job {} ({}): {}", job.job_id, describe(row(job)), note);
      }
      store_.record_worker_hello(attempt, event_text(event.body, "worker", ""),
                                 event_text(event.body, "lammps_version", ""), note);
      break;
    }
    case EventType::checkpoint:
      if (const auto step = event_step(event.body)) {
        store_.record_checkpoint(attempt, *step);
      } else {
        spdlog::warn(
            "job {}: checkpoint event without a step (a non-negative integer below "
            "2^63), found {}; not recorded",
            job.job_id, event_text(event.body, "step", "none"));
      }
      break;
    case EventType::error:
      progress_.clear();
      spdlog::warn("job {} ({}): worker error ({}): {}", job.job_id, describe(row(job)),
                   event_text(event.body, "kind", "?"), event_text(event.body, "message", ""));
      break;
    case EventType::progress:
    case EventType::result:
      break;
  }
}

void StoreSink::on_garbage(const ScheduledJob& job, const std::string& line,
                           const std::string& why) {
  // Bounded: each line at most kMaxGarbageLineBytes, at most kMaxGarbageLogBytes per job and
  // run; a worker printing without end cannot fill the disk.
  std::size_t& logged = garbage_bytes_[job.job_id];
  if (logged < kMaxGarbageLogBytes) {
    std::string entry = util::utc_now() + " " + why + ": ";
    if (line.size() > kMaxGarbageLineBytes) {
      entry += line.substr(0, kMaxGarbageLineBytes) + "... (" + std::to_string(line.size()) +
               " bytes, the rest not logged)";
    } else {
      entry += line;
    }
    logged += entry.size() + 1;
    if (logged >= kMaxGarbageLogBytes) {
      entry += "\n" + util::utc_now() + " rheosweep: " + std::to_string(kMaxGarbageLogBytes) +
               " bytes logged for this job in this run; further lines that are not events are "
               "dropped";
    }
    append_line(job.job_dir / kProtocolGarbageFile, entry);
  }
  if (warned_garbage_.insert(job.job_id).second) {
    progress_.clear();
    spdlog::warn("job {}: worker printed a line that is not a protocol event ({}); kept in {}",
                 job.job_id, why, (job.job_dir / kProtocolGarbageFile).string());
  }
}

void StoreSink::on_attempt_end(const ScheduledJob& job, const AttemptEnd& end) {
  const std::int64_t attempt = attempt_ids_.at(job.job_id);
  attempt_ids_.erase(job.job_id);
  const JobRow& r = end.disposition == JobDisposition::finished ? row_with_spec(job) : row(job);
  progress_.clear();
  const IngestTarget target{attempt, end.exit_code, JobStatus::failed};
  if (end.outcome == AttemptOutcome::invalid_result) {  // its result event did not decode
    reject_result(store_, job.job_dir, target, end.message);
    progress_.failed(r.cost);
    ++failed_;
    spdlog::error("job {}: {}; nothing of it was recorded{}", job.job_id, end.message,
                  progress_.plain_suffix());
    return;
  }
  if (end.disposition == JobDisposition::finished) {
    const ResultEvent& result = *end.result;
    const IngestOutcome ingested =
        ingest_result(store_, result, expectation(job.job_id, job.job_dir, r), target);
    switch (ingested.what) {
      case Ingested::recorded:
        progress_.finished(r.cost);
        spdlog::info("job {} ({}) {} after {} steps{}", job.job_id, describe(r),
                     to_string(result.status), result.steps, progress_.plain_suffix());
        return;
      case Ingested::worker_failed:
        spdlog::error("job {} ({}) failed: {}", job.job_id, describe(r), ingested.message);
        break;
      case Ingested::rejected:
        spdlog::error("job {}: {}; nothing of it was recorded{}", job.job_id, ingested.message,
                      progress_.plain_suffix());
        break;
      case Ingested::not_recorded:
        spdlog::error("job {} ({}): {}", job.job_id, describe(r), ingested.message);
        break;
    }
    progress_.failed(r.cost);
    ++failed_;
    return;
  }
  const AttemptOutcome outcome = end.outcome;
  switch (end.disposition) {
    case JobDisposition::failed:
      store_.end_attempt(attempt, end.exit_code, outcome, end.message, JobStatus::failed);
      progress_.failed(r.cost);
      ++failed_;
      spdlog::error("job {} ({}) failed: {}{}", job.job_id, describe(r), end.message,
                    progress_.plain_suffix());
      break;
    case JobDisposition::retry:
      store_.end_attempt(attempt, end.exit_code, outcome, end.message, JobStatus::pending);
      spdlog::warn("job {} ({}): {}; retrying in {:.1f} s{}", job.job_id, describe(r), end.message,
                   static_cast<double>(end.retry_delay.count()) / 1000.0,
                   end.resume_next ? " from its checkpoint" : "");
      break;
    case JobDisposition::stopped:
      store_.end_attempt(attempt, end.exit_code, outcome, end.message, JobStatus::pending);
      spdlog::info("job {} ({}): {}", job.job_id, describe(r), end.message);
      break;
    case JobDisposition::finished:
      break;
  }
}

}  // namespace rheo::run_detail
