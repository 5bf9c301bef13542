// Store: the jobs placement creates and the state of each target (db/migrations/005).
#include "job_insert.hpp"
#include "rheo/store.hpp"
#include "sqlite.hpp"

namespace rheo {
namespace {

std::optional<double> optional_real(const sql::Statement& stmt, int column) {
  if (stmt.is_null(column)) return std::nullopt;
  return stmt.real(column);
}

using store_detail::kNow;

}  // namespace

std::vector<PlacementJobRow> Store::placement_runs(std::int64_t campaign_id) const {
  sql::Statement stmt(db(),
                      "SELECT j.job_id, j.P, j.N, j.mu_ext, j.realization, j.status, r.\"I\", "
                      "r.\"I_err\", r.\"I_paper\", r.\"I_paper_err\", "
                      "CASE WHEN r.job_id IS NULL OR r.reason = '' THEN j.message ELSE r.reason "
                      "END, coalesce(pj.role, 'grid'), coalesce(pj.target, 0), "
                      "coalesce(cj.in_campaign, 0) "
                      "FROM jobs j "
                      "LEFT JOIN campaign_jobs cj ON cj.job_id = j.job_id AND cj.campaign_id = ?1 "
                      "LEFT JOIN placement_jobs pj ON pj.job_id = j.job_id AND pj.campaign_id = ?1 "
                      "LEFT JOIN results r ON r.job_id = j.job_id "
                      "WHERE (cj.in_campaign = 1 OR pj.job_id IS NOT NULL) AND j.kind = 'shear' "
                      "ORDER BY j.P, j.N, j.mu_ext, j.realization, j.job_id");
  stmt.bind(1, campaign_id);
  std::vector<PlacementJobRow> rows;
  while (stmt.step()) {
    PlacementJobRow row;
    row.job_id = stmt.text(0);
    row.P = stmt.real(1);
    row.N = stmt.int64(2);
    row.mu_ext = stmt.real(3);
    row.realization = static_cast<int>(stmt.int64(4));
    row.status = job_status_from_string(stmt.text(5));
    row.I = optional_real(stmt, 6);
    row.I_err = optional_real(stmt, 7);
    row.I_paper = optional_real(stmt, 8);
    row.I_paper_err = optional_real(stmt, 9);
    row.reason = stmt.text(10);
    try {
      row.role = placement_role_from_string(stmt.text(11));
    } catch (const std::invalid_argument& e) {
      throw StoreError("placement_jobs of job " + row.job_id + ": " + e.what());
    }
    row.target = stmt.real(12);
    row.in_campaign = stmt.int64(13) != 0;
    rows.push_back(std::move(row));
  }
  return rows;
}

void Store::add_placement_jobs(std::int64_t campaign_id, const std::vector<PlacedJob>& jobs,
                               const std::filesystem::path& jobs_root) {
  if (mode_ != Mode::read_write) throw StoreError("placing jobs needs a read-write database");
  sql::Transaction tx(db());
  store_detail::CampaignJobInserter inserter(db(), campaign_id, jobs_root);
  sql::Statement role(db(),
                      "INSERT INTO placement_jobs (campaign_id, job_id, role, target, "
                      "created_at) VALUES (?, ?, ?, ?, " +
                          std::string(kNow) + ") ON CONFLICT DO NOTHING");
  for (const PlacedJob& placed : jobs) {
    const PlannedJob& planned = placed.job;
    if (planned.job_id.empty()) throw StoreError("a placed job has no id");
    if (placed.role == PlacementRole::grid) {
      throw StoreError("placed job " + planned.job_id + ": role grid is not placed");
    }
    inserter.add(planned);
    role.bind(1, campaign_id)
        .bind(2, planned.job_id)
        .bind(3, to_string(placed.role))
        .bind(4, placed.target);
    role.run();
  }
  tx.commit();
}

void Store::record_placements(std::int64_t campaign_id,
                              const std::vector<PlacementRecord>& records) {
  if (mode_ != Mode::read_write)
    throw StoreError("recording placements needs a read-write database");
  sql::Transaction tx(db());
  sql::Statement clear(db(), "DELETE FROM placements WHERE campaign_id = ?");
  clear.bind(1, campaign_id).run();
  sql::Statement insert(db(),
                        "INSERT INTO placements (campaign_id, P, N, kind, target, I_convention, "
                        "tolerance, status, mu_ext, \"I\", \"I_err\", lo, hi, probes, reason, "
                        "updated_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, " +
                            std::string(kNow) + ")");
  for (const PlacementRecord& r : records) {
    insert.bind(1, campaign_id)
        .bind(2, r.P)
        .bind(3, r.N)
        .bind(4, r.kind)
        .bind(5, r.target)
        .bind(6, r.I_convention)
        .bind(7, r.tolerance)
        .bind(8, to_string(r.status))
        .bind(9, r.mu_ext)
        .bind(10, r.I)
        .bind(11, r.I_err)
        .bind(12, r.lo)
        .bind(13, r.hi)
        .bind(14, r.probes)
        .bind(15, r.reason);
    insert.run();
  }
  tx.commit();
}

std::optional<std::pair<std::string, std::string>> Store::campaign_source(
    std::int64_t campaign_id) const {
  sql::Statement stmt(db(), "SELECT source, file FROM campaigns WHERE campaign_id = ?");
  stmt.bind(1, campaign_id);
  if (!stmt.step()) return std::nullopt;
  return std::make_pair(stmt.text(0), stmt.text(1));
}

std::vector<CostSample> Store::cost_samples(std::int64_t campaign_id) const {
  sql::Statement stmt(db(),
                      // The trigger-kept narrow copy of each result (007_counts.sql),
                      // from the results outward (CROSS JOIN fixes the order): the cost is
                      // the finished runs', not the campaign's 10^5 jobs'.
                      "SELECT rc.P, rc.N, rc.mu_ext, rc.status, rc.steps, rc.wall_s, rc.ranks, "
                      "rc.\"I\", rc.strain FROM run_costs rc CROSS JOIN campaign_jobs cj "
                      "WHERE cj.campaign_id = ? AND cj.job_id = rc.job_id "
                      "ORDER BY rc.P, rc.N, rc.mu_ext");
  stmt.bind(1, campaign_id);
  std::vector<CostSample> out;
  while (stmt.step()) {
    CostSample sample;
    sample.P = stmt.real(0);
    sample.N = stmt.int64(1);
    sample.mu_ext = stmt.real(2);
    sample.status = job_status_from_string(stmt.text(3));
    sample.steps = stmt.is_null(4) ? 0 : stmt.int64(4);
    sample.wall_s = stmt.is_null(5) ? 0 : stmt.real(5);
    sample.ranks = static_cast<int>(stmt.int64(6));
    sample.I = optional_real(stmt, 7);
    sample.strain = optional_real(stmt, 8);
    out.push_back(sample);
  }
  return out;
}

std::vector<PlacementRecord> Store::placements(std::int64_t campaign_id) const {
  sql::Statement stmt(db(),
                      "SELECT P, N, kind, target, I_convention, tolerance, status, mu_ext, "
                      "\"I\", \"I_err\", lo, hi, probes, reason FROM placements "
                      "WHERE campaign_id = ? ORDER BY P, N, kind, target");
  stmt.bind(1, campaign_id);
  std::vector<PlacementRecord> out;
  while (stmt.step()) {
    PlacementRecord r;
    r.P = stmt.real(0);
    r.N = stmt.int64(1);
    r.kind = stmt.text(2);
    r.target = stmt.real(3);
    r.I_convention = stmt.text(4);
    r.tolerance = stmt.real(5);
    try {
      r.status = placement_status_from_string(stmt.text(6));
    } catch (const std::invalid_argument& e) {
      throw StoreError("placements: " + std::string(e.what()));
    }
    r.mu_ext = optional_real(stmt, 7);
    r.I = optional_real(stmt, 8);
    r.I_err = optional_real(stmt, 9);
    r.lo = optional_real(stmt, 10);
    r.hi = optional_real(stmt, 11);
    r.probes = static_cast<int>(stmt.int64(12));
    r.reason = stmt.text(13);
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace rheo
