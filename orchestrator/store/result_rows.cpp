#include <string_view>
#include <type_traits>
#include <variant>

#include "job_insert.hpp"
#include "rheo/store.hpp"
#include "series_rows.hpp"
#include "sqlite.hpp"
#include "store_internal.hpp"

// Results: recording a worker's result with its series, and replacing the analysis of one.

namespace rheo {

using sql::Statement;
using sql::Transaction;
using store_detail::find_open_attempt;
using store_detail::kKeepNote;
using store_detail::kNow;
using store_detail::OpenAttempt;
using store_detail::with_now;

namespace {

/// The analysis columns of `results` (everything a reanalysis replaces) with their values from
/// a result event: the run summary, the analysis fields and, per kStatObservables X, X, X_var,
/// X_err, X_n, X_neff.
struct AnalysisColumn {
  std::string name;
  std::variant<std::monostate, std::int64_t, double, std::string> value;
};

using ColumnValue = decltype(AnalysisColumn::value);

template <typename T>
ColumnValue column_value(const std::optional<T>& v) {
  return v ? ColumnValue(*v) : ColumnValue(std::monostate{});
}

ColumnValue column_value(const std::optional<bool>& v) {
  return v ? ColumnValue(static_cast<std::int64_t>(*v ? 1 : 0)) : ColumnValue(std::monostate{});
}

std::vector<AnalysisColumn> analysis_columns(const ResultEvent& event) {
  std::vector<AnalysisColumn> out;
  out.push_back({"strain", column_value(event.strain)});
  out.push_back({"transient_steps", column_value(event.transient_steps)});
  out.push_back({"steady_samples", column_value(event.steady_samples)});
  out.push_back({"analysis_version", event.analysis_version.value_or(1)});
  out.push_back({"stop", event.stop.empty() ? ColumnValue(std::monostate{}) : event.stop});
  out.push_back({"blocks", column_value(event.blocks)});
  out.push_back({"block_samples", column_value(event.block_samples)});
  out.push_back({"tau_int", column_value(event.tau_int)});
  out.push_back({"decorrelated", column_value(event.decorrelated)});
  out.push_back({"targets_met", column_value(event.targets_met)});
  out.push_back({"stationary", column_value(event.stationary)});
  out.push_back({"shear_rate_window", column_value(event.shear_rate_window)});
  out.push_back({"mean_diameter", column_value(event.mean_diameter)});
  for (std::string_view x : kStatObservables) {
    const std::string name(x);
    const auto found = event.stats.find(name);
    const ResultStat stat = found == event.stats.end() ? ResultStat{} : found->second;
    out.push_back({name, column_value(stat.mean)});
    out.push_back({name + "_var", column_value(stat.var)});
    out.push_back({name + "_err", column_value(stat.err)});
    out.push_back({name + "_n", column_value(stat.n)});
    out.push_back({name + "_neff", column_value(stat.n_eff)});
  }
  return out;
}

/// RESULT's classification as a job status; throws StoreError (CONTEXT) for `failed`, which
/// is no result.
JobStatus result_status(const ResultEvent& result, const std::string& context) {
  const JobStatus status = job_status_of(result.status);
  if (!is_result_status(status)) {
    throw StoreError(context + "/status: '" + to_string(status) +
                     "' is not a result (expected done, arrested, non_simple_shear, box_guard or "
                     "not_steady)");
  }
  return status;
}

void bind_value(Statement& stmt, int index, const AnalysisColumn& column) {
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::monostate>) {
          stmt.bind_null(index);
        } else {
          stmt.bind(index, v);
        }
      },
      column.value);
}

}  // namespace

void Store::record_result(std::int64_t attempt_id, const std::string& job_id,
                          const ResultEvent& result, const std::filesystem::path& series_csv) {
  const std::string context = "result of job " + job_id;
  Transaction tx(db());
  Statement existing(db(), sql::kKeepPrepared, "SELECT attempt_id FROM results WHERE job_id = ?");
  existing.bind(1, job_id);
  if (existing.step()) {
    throw StoreError("job " + job_id + " already has a result (from attempt " +
                     std::to_string(existing.int64(0)) + "); a second one is refused");
  }
  const OpenAttempt attempt = find_open_attempt(db(), attempt_id);
  if (attempt.job_id != job_id) {
    throw StoreError("attempt " + std::to_string(attempt_id) + " belongs to job " + attempt.job_id +
                     ", not " + job_id);
  }
  Statement dir(db(), sql::kKeepPrepared, "SELECT job_dir, spec FROM jobs WHERE job_id = ?");
  dir.bind(1, job_id);
  if (!dir.step()) throw StoreError("job " + job_id + ": no such job");
  const std::filesystem::path job_dir = dir.text(0);
  const nlohmann::json spec = nlohmann::json::parse(dir.text(1), nullptr, false);

  if (!result.job_id.empty() && result.job_id != job_id) {
    throw StoreError(context + "/job_id: the event is for job \"" + result.job_id + "\"");
  }
  const JobStatus status = result_status(result, context);

  const std::filesystem::path series_path =
      series_csv.is_relative() ? job_dir / series_csv : series_csv;
  const std::int64_t samples = series::import_series_file(
      db(), job_id, series_path, series::series_constants(spec, result.mean_diameter));

  const std::vector<AnalysisColumn> analysis = analysis_columns(result);
  std::string columns =
      "job_id, attempt_id, status, reason, converged, steps, time, wall_s, series_samples, raw, "
      "recorded_at, analyzed_at";
  std::string values =
      "?, ?, ?, ?, ?, ?, ?, ?, ?, ?, " + std::string(kNow) + ", " + std::string(kNow);
  for (const auto& column : analysis) {
    columns += ", \"" + column.name + "\"";
    values += ", ?";
  }
  Statement insert(db(), sql::kKeepPrepared,
                   "INSERT INTO results (" + columns + ") VALUES (" + values + ")");
  insert.bind(1, job_id)
      .bind(2, attempt_id)
      .bind(3, to_string(status))
      .bind(4, result.reason)
      .bind(5, result.converged ? 1 : 0)
      .bind(6, result.steps)
      .bind(7, result.time)
      .bind(8, result.wall_s)
      .bind(9, samples)
      .bind(10, result.raw.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  int index = 11;
  for (const auto& column : analysis) bind_value(insert, index++, column);
  insert.run();

  Statement end(db(), sql::kKeepPrepared,
                with_now("UPDATE attempts SET ended_at = $NOW, outcome = ?1, message = " +
                         std::string(kKeepNote) + " WHERE attempt_id = ?4"));
  end.bind(1, to_string(AttemptOutcome::result)).bind(3, result.reason).bind(4, attempt_id).run();
  Statement job(db(), sql::kKeepPrepared,
                "UPDATE jobs SET status = ?, message = ? WHERE job_id = ?");
  job.bind(1, to_string(status)).bind(2, result.reason).bind(3, job_id).run();
  tx.commit();
}

// --- reanalysis ------------------------------------------------------------------------

std::vector<StoredResult> Store::stored_results(const std::optional<std::string>& campaign) const {
  std::string sql =
      "SELECT r.job_id, r.status, r.analysis_version, r.raw, j.spec, r.series_samples "
      "FROM results r JOIN jobs j ON j.job_id = r.job_id";
  if (campaign) {
    sql +=
        " WHERE r.job_id IN (SELECT cj.job_id FROM campaign_jobs cj JOIN campaigns c "
        "USING (campaign_id) WHERE c.name = ?)";
  }
  sql += " ORDER BY r.job_id";
  Statement stmt(db(), sql);
  if (campaign) stmt.bind(1, *campaign);
  std::vector<StoredResult> out;
  while (stmt.step()) {
    StoredResult r;
    r.job_id = stmt.text(0);
    r.status = job_status_from_string(stmt.text(1));
    r.analysis_version = static_cast<int>(stmt.int64(2));
    try {
      r.event = nlohmann::json::parse(stmt.text(3));
      r.spec = nlohmann::json::parse(stmt.text(4));
    } catch (const nlohmann::json::exception& e) {
      throw StoreError("job " + r.job_id + ": stored result or spec is not JSON: " + e.what());
    }
    r.series_samples = stmt.int64(5);
    out.push_back(std::move(r));
  }
  return out;
}

int Store::stale_result_count(int analysis_version) const {
  Statement stmt(db(), "SELECT count(*) FROM results WHERE analysis_version < ?");
  stmt.bind(1, analysis_version);
  stmt.step();
  return static_cast<int>(stmt.int64(0));
}

void Store::replace_analysis(const std::string& job_id, const ResultEvent& event) {
  const std::string context = "reanalysis of job " + job_id;
  Transaction tx(db());
  const JobStatus status = result_status(event, context);
  const std::vector<AnalysisColumn> analysis = analysis_columns(event);
  std::string set =
      "status = ?, reason = ?, converged = ?, raw = ?, analyzed_at = " + std::string(kNow);
  for (const auto& column : analysis) set += ", \"" + column.name + "\" = ?";
  Statement update(db(), "UPDATE results SET " + set + " WHERE job_id = ?");
  update.bind(1, to_string(status))
      .bind(2, event.reason)
      .bind(3, event.converged ? 1 : 0)
      .bind(4, event.raw.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  int index = 5;
  for (const auto& column : analysis) bind_value(update, index++, column);
  update.bind(index, job_id).run();
  if (sql::changes(db()) != 1) throw StoreError(context + ": the job has no result");
  Statement job(db(), "UPDATE jobs SET status = ?, message = ? WHERE job_id = ?");
  job.bind(1, to_string(status)).bind(2, event.reason).bind(3, job_id).run();
  tx.commit();
}

}  // namespace rheo
