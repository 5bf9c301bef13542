#include "job_insert.hpp"
#include "rheo/store.hpp"
#include "sqlite.hpp"
#include "store_internal.hpp"

// Attempts: their start, launch details, checkpoints, hello, end.

namespace rheo {
namespace {

using sql::Statement;
using sql::Transaction;
using store_detail::find_attempt;
using store_detail::find_open_attempt;
using store_detail::kKeepNote;
using store_detail::OpenAttempt;
using store_detail::with_now;

/// The columns of an AttemptRow, by name (read_attempt).
constexpr std::string_view kAttemptColumns =
    "attempt_id, job_id, started_at, coalesce(ended_at, '') AS ended_at, host, pid, executor, "
    "external_id, exit_code, outcome, message";

/// Where each AttemptRow field is in a statement selecting kAttemptColumns.
struct AttemptColumnIndex {
  int attempt_id, job_id, started_at, ended_at, host, pid, executor, external_id, exit_code,
      outcome, message;
  explicit AttemptColumnIndex(const Statement& stmt)
      : attempt_id(stmt.column_index("attempt_id")),
        job_id(stmt.column_index("job_id")),
        started_at(stmt.column_index("started_at")),
        ended_at(stmt.column_index("ended_at")),
        host(stmt.column_index("host")),
        pid(stmt.column_index("pid")),
        executor(stmt.column_index("executor")),
        external_id(stmt.column_index("external_id")),
        exit_code(stmt.column_index("exit_code")),
        outcome(stmt.column_index("outcome")),
        message(stmt.column_index("message")) {}
};

AttemptRow read_attempt(const Statement& stmt, const AttemptColumnIndex& c) {
  AttemptRow row;
  row.attempt_id = stmt.int64(c.attempt_id);
  row.job_id = stmt.text(c.job_id);
  row.started_at = stmt.text(c.started_at);
  row.ended_at = stmt.text(c.ended_at);
  row.host = stmt.text(c.host);
  row.pid = stmt.int64(c.pid);
  row.executor = stmt.text(c.executor);
  row.external_id = stmt.text(c.external_id);
  if (!stmt.is_null(c.exit_code)) row.exit_code = static_cast<int>(stmt.int64(c.exit_code));
  if (!stmt.is_null(c.outcome) && !stmt.text(c.outcome).empty()) {
    row.outcome = parse_attempt_outcome(stmt.text(c.outcome));
    if (!row.outcome) {
      throw StoreError("attempt " + std::to_string(row.attempt_id) + " of job " + row.job_id +
                       ": unknown outcome '" + stmt.text(c.outcome) + "' (expected " +
                       attempt_outcome_names() + ")");
    }
  }
  row.message = stmt.text(c.message);
  return row;
}

}  // namespace

namespace store_detail {

OpenAttempt find_attempt(sqlite3* db, std::int64_t attempt_id) {
  Statement stmt(db, sql::kKeepPrepared,
                 "SELECT job_id, ended_at IS NULL, outcome FROM attempts WHERE attempt_id = ?");
  stmt.bind(1, attempt_id);
  if (!stmt.step()) throw StoreError("attempt " + std::to_string(attempt_id) + ": no such attempt");
  return {stmt.text(0), stmt.int64(1) != 0, stmt.text(2)};
}

OpenAttempt find_open_attempt(sqlite3* db, std::int64_t attempt_id) {
  OpenAttempt attempt = find_attempt(db, attempt_id);
  if (!attempt.open) {
    throw StoreError("attempt " + std::to_string(attempt_id) + " of job " + attempt.job_id +
                     " already ended (outcome '" + attempt.outcome + "')");
  }
  return attempt;
}

}  // namespace store_detail

std::int64_t Store::begin_attempt(const std::string& job_id, const std::string& executor,
                                  const std::string& host, std::int64_t pid,
                                  const std::string& external_id) {
  Transaction tx(db());
  Statement job_stmt(db(), sql::kKeepPrepared, "SELECT status FROM jobs WHERE job_id = ?");
  job_stmt.bind(1, job_id);
  if (!job_stmt.step()) throw StoreError("job " + job_id + ": no such job");
  const JobStatus status = job_status_from_string(job_stmt.text(0));
  if (is_result_status(status)) {
    throw StoreError("job " + job_id + " already finished (" + to_string(status) +
                     "); it is never run again");
  }
  Statement open_stmt(db(), sql::kKeepPrepared,
                      "SELECT attempt_id FROM attempts WHERE job_id = ? AND ended_at IS NULL");
  open_stmt.bind(1, job_id);
  if (open_stmt.step()) {
    throw StoreError("job " + job_id + " has an open attempt " +
                     std::to_string(open_stmt.int64(0)) + "; end or abandon it first");
  }
  Statement insert(db(), sql::kKeepPrepared,
                   with_now("INSERT INTO attempts (job_id, started_at, host, pid, executor, "
                            "external_id) VALUES (?, $NOW, ?, ?, ?, ?)"));
  insert.bind(1, job_id).bind(2, host).bind(3, pid).bind(4, executor).bind(5, external_id);
  insert.run();
  const std::int64_t attempt_id = sqlite3_last_insert_rowid(db());
  Statement update(db(), sql::kKeepPrepared,
                   "UPDATE jobs SET status = 'running', attempts = attempts + 1 "
                   "WHERE job_id = ?");
  update.bind(1, job_id).run();
  tx.commit();
  return attempt_id;
}

void Store::update_attempt_launch(std::int64_t attempt_id, const std::string& host,
                                  std::int64_t pid, const std::string& external_id) {
  Transaction tx(db());
  Statement stmt(db(), sql::kKeepPrepared,
                 "UPDATE attempts SET host = ?, pid = ?, external_id = ? WHERE attempt_id = ?");
  stmt.bind(1, host).bind(2, pid).bind(3, external_id).bind(4, attempt_id).run();
  if (sql::changes(db()) == 0) {
    throw StoreError("attempt " + std::to_string(attempt_id) + ": no such attempt");
  }
  tx.commit();
}

void Store::record_checkpoint(std::int64_t attempt_id, std::int64_t step) {
  Transaction tx(db());
  const OpenAttempt attempt = find_attempt(db(), attempt_id);
  Statement a(db(), sql::kKeepPrepared,
              "UPDATE attempts SET last_checkpoint_step = ? WHERE attempt_id = ?");
  a.bind(1, step).bind(2, attempt_id).run();
  Statement j(db(), sql::kKeepPrepared,
              "UPDATE jobs SET last_checkpoint_step = ? WHERE job_id = ?");
  j.bind(1, step).bind(2, attempt.job_id).run();
  tx.commit();
}

std::vector<AttemptRow> Store::open_attempts() const {
  Statement stmt(db(), sql::kKeepPrepared,
                 "SELECT " + std::string(kAttemptColumns) +
                     " FROM attempts WHERE ended_at IS NULL ORDER BY attempt_id");
  const AttemptColumnIndex columns(stmt);
  std::vector<AttemptRow> rows;
  while (stmt.step()) rows.push_back(read_attempt(stmt, columns));
  return rows;
}

std::vector<AttemptRow> Store::attempts(const std::string& job_id) const {
  Statement stmt(db(), sql::kKeepPrepared,
                 "SELECT " + std::string(kAttemptColumns) +
                     " FROM attempts WHERE job_id = ? ORDER BY attempt_id");
  stmt.bind(1, job_id);
  const AttemptColumnIndex columns(stmt);
  std::vector<AttemptRow> rows;
  while (stmt.step()) rows.push_back(read_attempt(stmt, columns));
  return rows;
}

void Store::end_attempt(std::int64_t attempt_id, std::optional<int> exit_code,
                        AttemptOutcome outcome, const std::string& message, JobStatus new_status) {
  Transaction tx(db());
  const OpenAttempt attempt = find_open_attempt(db(), attempt_id);
  if (new_status == JobStatus::running) {
    throw StoreError("attempt " + std::to_string(attempt_id) +
                     ": an ended attempt cannot leave its job running");
  }
  if (is_result_status(new_status)) {
    Statement has_result(db(), sql::kKeepPrepared, "SELECT 1 FROM results WHERE job_id = ?");
    has_result.bind(1, attempt.job_id);
    if (!has_result.step()) {
      throw StoreError("job " + attempt.job_id + " has no result; status " + to_string(new_status) +
                       " is set by record_result");
    }
  }
  Statement end(db(), sql::kKeepPrepared,
                with_now("UPDATE attempts SET ended_at = $NOW, exit_code = ?1, outcome = ?2, "
                         "message = " +
                         std::string(kKeepNote) + " WHERE attempt_id = ?4"));
  std::optional<std::int64_t> code;
  if (exit_code) code = *exit_code;
  end.bind(1, code).bind(2, to_string(outcome)).bind(3, message).bind(4, attempt_id).run();
  Statement job(db(), sql::kKeepPrepared,
                "UPDATE jobs SET status = ?, message = CASE WHEN ? = '' THEN message ELSE ? "
                "END WHERE job_id = ?");
  job.bind(1, to_string(new_status)).bind(2, message).bind(3, message).bind(4, attempt.job_id);
  job.run();
  tx.commit();
}

void Store::abandon_attempt(std::int64_t attempt_id, const std::string& reason) {
  Transaction tx(db());
  const OpenAttempt attempt = find_open_attempt(db(), attempt_id);
  Statement end(db(), sql::kKeepPrepared,
                with_now("UPDATE attempts SET ended_at = $NOW, outcome = ?, message = ? "
                         "WHERE attempt_id = ?"));
  end.bind(1, to_string(AttemptOutcome::lost)).bind(2, reason).bind(3, attempt_id).run();
  Statement job(db(), sql::kKeepPrepared,
                "UPDATE jobs SET status = 'pending', message = ? "
                "WHERE job_id = ? AND status = 'running'");
  job.bind(1, reason).bind(2, attempt.job_id).run();
  tx.commit();
}

void Store::set_attempt_exit_code(std::int64_t attempt_id, int exit_code) {
  Transaction tx(db());
  find_attempt(db(), attempt_id);
  Statement stmt(db(), sql::kKeepPrepared,
                 "UPDATE attempts SET exit_code = ? WHERE attempt_id = ?");
  stmt.bind(1, exit_code).bind(2, attempt_id).run();
  tx.commit();
}

void Store::record_worker_hello(std::int64_t attempt_id, const std::string& worker,
                                const std::string& lammps_version, const std::string& note) {
  Transaction tx(db());
  find_attempt(db(), attempt_id);
  Statement stmt(db(), sql::kKeepPrepared,
                 "UPDATE attempts SET worker = ?1, lammps_version = ?2, message = CASE WHEN ?3 = "
                 "'' THEN message ELSE ?3 END WHERE attempt_id = ?4");
  stmt.bind(1, worker).bind(2, lammps_version).bind(3, note).bind(4, attempt_id).run();
  tx.commit();
}

}  // namespace rheo
