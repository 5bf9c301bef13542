// Store: the typed reads of the analysis (`fit`, `plot`, `report`) from the public views
// `points`, `jamming`, `runs` and the `samples` table, with bound parameters.
#include <algorithm>
#include <cmath>
#include <limits>

#include "rheo/series_format.hpp"
#include "rheo/store.hpp"
#include "sqlite.hpp"

namespace rheo {
namespace {

using sql::Statement;

bool is_number(const Statement& stmt, int column) {
  const int type = sqlite3_column_type(stmt.handle(), column);
  return type == SQLITE_INTEGER || type == SQLITE_FLOAT;
}

/// The cell as a number; nullopt for NULL, text or a blob.
std::optional<double> number(const Statement& stmt, int column) {
  if (!is_number(stmt, column)) return std::nullopt;
  return stmt.real(column);
}

/// The cell as an integer (a real one truncated); 0 for NULL, text or a blob.
std::int64_t integer_or_zero(const Statement& stmt, int column) {
  return is_number(stmt, column) ? stmt.int64(column) : 0;
}

int count_of(const Statement& stmt, int column) {
  return static_cast<int>(integer_or_zero(stmt, column));
}

/// A number other than 0 (a flag column); false for NULL.
bool flag(const Statement& stmt, int column) {
  return is_number(stmt, column) && stmt.real(column) != 0;
}

/// The cell as text ("" for NULL).
std::string text_or_empty(const Statement& stmt, int column) {
  return stmt.is_null(column) ? std::string() : stmt.text(column);
}

/// The kStatObservables entry named NAME; StoreError for any other name.
std::string_view stat_observable(const std::string& name) {
  const auto* found = std::find(kStatObservables.begin(), kStatObservables.end(), name);
  if (found == kStatObservables.end()) {
    throw StoreError("point_variances: '" + name +
                     "' is not an observable with a variance (expected one of kStatObservables: "
                     "I, I_paper, shear_rate, ...)");
  }
  return *found;
}

/// Membership of a campaign from campaign_jobs (in_campaign = 1) for the campaign named by the
/// SQL expression NAME: runs.campaign names one campaign per job (the newest), so a campaign
/// whose jobs a later one shares would list none.
std::string linked_jobs_of(const std::string& name) {
  return "(SELECT cj.job_id FROM campaign_jobs cj JOIN campaigns c USING (campaign_id) "
         "WHERE c.name = " +
         name + " AND cj.in_campaign = 1)";
}

}  // namespace

std::vector<std::string> Store::campaign_names() const {
  Statement stmt(db(), "SELECT name FROM campaigns ORDER BY campaign_id");
  const int name = stmt.column_index("name");
  std::vector<std::string> names;
  while (stmt.step()) {
    if (sqlite3_column_type(stmt.handle(), name) == SQLITE_TEXT) names.push_back(stmt.text(name));
  }
  return names;
}

std::vector<RheologyPointRow> Store::rheology_points(const std::string& campaign) const {
  Statement stmt(db(),
                 "SELECT P, N, mu_ext, \"I\", \"I_err\", \"I_paper\", \"I_paper_err\", mu, "
                 "mu_err, phi, phi_err, usable, \"Z\", \"Z_err\", \"N1_P\", \"N1_P_err\", "
                 "\"N0_P\", \"N0_P_err\", n_realizations, n_done, n_arrested, "
                 "n_not_simple_shear, n_failed FROM points WHERE campaign = ?1 "
                 "ORDER BY P, N, mu_ext");
  stmt.bind(1, campaign);
  const struct {
    int P, N, mu_ext, I, I_err, I_paper, I_paper_err, mu, mu_err, phi, phi_err, usable, Z, Z_err,
        N1_P, N1_P_err, N0_P, N0_P_err, n_realizations, n_done, n_arrested, n_not_simple_shear,
        n_failed;
  } c{stmt.column_index("P"),
      stmt.column_index("N"),
      stmt.column_index("mu_ext"),
      stmt.column_index("I"),
      stmt.column_index("I_err"),
      stmt.column_index("I_paper"),
      stmt.column_index("I_paper_err"),
      stmt.column_index("mu"),
      stmt.column_index("mu_err"),
      stmt.column_index("phi"),
      stmt.column_index("phi_err"),
      stmt.column_index("usable"),
      stmt.column_index("Z"),
      stmt.column_index("Z_err"),
      stmt.column_index("N1_P"),
      stmt.column_index("N1_P_err"),
      stmt.column_index("N0_P"),
      stmt.column_index("N0_P_err"),
      stmt.column_index("n_realizations"),
      stmt.column_index("n_done"),
      stmt.column_index("n_arrested"),
      stmt.column_index("n_not_simple_shear"),
      stmt.column_index("n_failed")};
  std::vector<RheologyPointRow> rows;
  while (stmt.step()) {
    RheologyPointRow row;
    row.P = number(stmt, c.P).value_or(std::numeric_limits<double>::quiet_NaN());
    row.N = integer_or_zero(stmt, c.N);
    row.mu_ext = number(stmt, c.mu_ext).value_or(std::numeric_limits<double>::quiet_NaN());
    row.I = number(stmt, c.I);
    row.I_err = number(stmt, c.I_err);
    row.I_paper = number(stmt, c.I_paper);
    row.I_paper_err = number(stmt, c.I_paper_err);
    row.mu = number(stmt, c.mu);
    row.mu_err = number(stmt, c.mu_err);
    row.phi = number(stmt, c.phi);
    row.phi_err = number(stmt, c.phi_err);
    row.usable = flag(stmt, c.usable);
    row.Z = number(stmt, c.Z);
    row.Z_err = number(stmt, c.Z_err);
    row.N1_P = number(stmt, c.N1_P);
    row.N1_P_err = number(stmt, c.N1_P_err);
    row.N0_P = number(stmt, c.N0_P);
    row.N0_P_err = number(stmt, c.N0_P_err);
    row.n_realizations = count_of(stmt, c.n_realizations);
    row.n_done = count_of(stmt, c.n_done);
    row.n_arrested = count_of(stmt, c.n_arrested);
    row.n_not_simple_shear = count_of(stmt, c.n_not_simple_shear);
    row.n_failed = count_of(stmt, c.n_failed);
    rows.push_back(row);
  }
  return rows;
}

std::vector<PointVarianceRow> Store::point_variances(
    const std::string& campaign, const std::vector<std::string>& observables) const {
  // Column names come from kStatObservables only, never from the caller's text.
  std::vector<std::string> variance_columns;
  variance_columns.reserve(observables.size());
  for (const std::string& name : observables) {
    variance_columns.push_back(std::string(stat_observable(name)) + "_var");
  }
  std::string select =
      "SELECT p.P AS P, p.N AS N, p.mu_ext AS mu_ext, p.usable AS usable, p.\"I\" AS \"I\", "
      "p.\"I_paper\" AS \"I_paper\"";
  for (const std::string& column : variance_columns) {
    select += ", avg(r.\"" + column + "\") AS \"" + column + "\"";
  }
  select +=
      " FROM points p JOIN runs r ON r.P = p.P AND r.N = p.N AND r.mu_ext = p.mu_ext AND "
      "r.status = 'done' AND r.kind = 'shear' AND r.job_id IN " +
      linked_jobs_of("p.campaign") +
      " WHERE p.campaign = ?1 GROUP BY p.state_index, p.P, p.N, p.mu_ext "
      "ORDER BY p.P, p.N, p.mu_ext";
  Statement stmt(db(), select);
  stmt.bind(1, campaign);
  const int P = stmt.column_index("P"), N = stmt.column_index("N"),
            mu_ext = stmt.column_index("mu_ext"), usable = stmt.column_index("usable"),
            I = stmt.column_index("I"), I_paper = stmt.column_index("I_paper");
  std::vector<int> variance;
  variance.reserve(variance_columns.size());
  for (const std::string& column : variance_columns) variance.push_back(stmt.column_index(column));
  std::vector<PointVarianceRow> rows;
  while (stmt.step()) {
    PointVarianceRow row;
    row.P = number(stmt, P).value_or(std::numeric_limits<double>::quiet_NaN());
    row.N = integer_or_zero(stmt, N);
    row.mu_ext = number(stmt, mu_ext).value_or(std::numeric_limits<double>::quiet_NaN());
    row.usable = flag(stmt, usable);
    row.I = number(stmt, I);
    row.I_paper = number(stmt, I_paper);
    row.mean_variance.reserve(variance.size());
    for (int column : variance) row.mean_variance.push_back(number(stmt, column));
    rows.push_back(std::move(row));
  }
  return rows;
}

std::vector<JammingRow> Store::jamming_rows(const std::string& campaign) const {
  Statement stmt(db(),
                 "SELECT P, N, n_realizations, n_jammed, n_failed, Z_J, Z_J_err, phi_J, phi_J_err "
                 "FROM jamming WHERE campaign = ?1 ORDER BY P, N");
  stmt.bind(1, campaign);
  const int P = stmt.column_index("P"), N = stmt.column_index("N"),
            n_realizations = stmt.column_index("n_realizations"),
            n_jammed = stmt.column_index("n_jammed"), n_failed = stmt.column_index("n_failed"),
            Z_J = stmt.column_index("Z_J"), Z_J_err = stmt.column_index("Z_J_err"),
            phi_J = stmt.column_index("phi_J"), phi_J_err = stmt.column_index("phi_J_err");
  std::vector<JammingRow> rows;
  while (stmt.step()) {
    JammingRow row;
    row.P = number(stmt, P).value_or(std::numeric_limits<double>::quiet_NaN());
    row.N = integer_or_zero(stmt, N);
    row.n_realizations = count_of(stmt, n_realizations);
    row.n_jammed = count_of(stmt, n_jammed);
    row.n_failed = count_of(stmt, n_failed);
    row.Z_J = number(stmt, Z_J);
    row.Z_J_err = number(stmt, Z_J_err);
    row.phi_J = number(stmt, phi_J);
    row.phi_J_err = number(stmt, phi_J_err);
    rows.push_back(row);
  }
  return rows;
}

std::vector<CampaignRunRow> Store::campaign_runs(const std::string& campaign) const {
  Statement stmt(db(),
                 "SELECT job_id, P, N, mu_ext, realization, status, reason, converged, \"I\", "
                 "\"I_paper\", analysis_version, kind FROM runs WHERE job_id IN " +
                     linked_jobs_of("?1") + " ORDER BY P, N, mu_ext, realization, job_id");
  stmt.bind(1, campaign);
  const int job_id = stmt.column_index("job_id"), P = stmt.column_index("P"),
            N = stmt.column_index("N"), mu_ext = stmt.column_index("mu_ext"),
            realization = stmt.column_index("realization"), status = stmt.column_index("status"),
            reason = stmt.column_index("reason"), converged = stmt.column_index("converged"),
            I = stmt.column_index("I"), I_paper = stmt.column_index("I_paper"),
            analysis_version = stmt.column_index("analysis_version"),
            kind = stmt.column_index("kind");
  std::vector<CampaignRunRow> rows;
  while (stmt.step()) {
    CampaignRunRow row;
    row.job_id = text_or_empty(stmt, job_id);
    row.P = number(stmt, P).value_or(std::numeric_limits<double>::quiet_NaN());
    row.N = integer_or_zero(stmt, N);
    row.mu_ext = number(stmt, mu_ext).value_or(std::numeric_limits<double>::quiet_NaN());
    row.realization = count_of(stmt, realization);
    row.status = job_status_from_string(text_or_empty(stmt, status));
    row.reason = text_or_empty(stmt, reason);
    if (is_number(stmt, converged)) row.converged = stmt.real(converged) != 0;
    row.I = number(stmt, I);
    row.I_paper = number(stmt, I_paper);
    if (is_number(stmt, analysis_version)) row.analysis_version = stmt.int64(analysis_version);
    row.kind = job_kind_from_string(text_or_empty(stmt, kind), "runs.kind of job " + row.job_id);
    rows.push_back(std::move(row));
  }
  return rows;
}

std::vector<JobSample> Store::job_samples(const std::string& job_id) const {
  Statement stmt(db(),
                 "SELECT time, \"I\", \"I_paper\", mu, phi, \"Z\" FROM samples WHERE job_id = ?1 "
                 "ORDER BY step");
  stmt.bind(1, job_id);
  const int time = stmt.column_index("time"), I = stmt.column_index("I"),
            I_paper = stmt.column_index("I_paper"), mu = stmt.column_index("mu"),
            phi = stmt.column_index("phi"), Z = stmt.column_index("Z");
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<JobSample> samples;
  while (stmt.step()) {
    samples.push_back({number(stmt, time).value_or(nan), number(stmt, I).value_or(nan),
                       number(stmt, I_paper).value_or(nan), number(stmt, mu).value_or(nan),
                       number(stmt, phi).value_or(nan), number(stmt, Z).value_or(nan)});
  }
  return samples;
}

}  // namespace rheo
