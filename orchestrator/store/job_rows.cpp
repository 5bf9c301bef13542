#include <algorithm>
#include <optional>
#include <unordered_map>

#include "job_insert.hpp"
#include "rheo/store.hpp"
#include "sqlite.hpp"

// Campaigns and their jobs: plan, sync, the runnable jobs and points, one job.

namespace rheo {
namespace {

using sql::Statement;
using sql::Transaction;
using store_detail::with_now;

std::string fnv1a_hex(std::string_view text) {
  std::uint64_t hash = 14695981039346656037ull;
  for (unsigned char c : text) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out(16, '0');
  for (int i = 15; i >= 0; --i) {
    out[static_cast<std::size_t>(i)] = kHex[hash & 0xf];
    hash >>= 4;
  }
  return out;
}

/// The columns of a JobRow, by name (read_job); the spec as `spec`, or NULL AS spec.
constexpr std::string_view kJobColumns =
    "j.job_id AS job_id, j.status AS status, j.N AS N, j.P AS P, j.mu_ext AS mu_ext, "
    "j.realization AS realization, j.seed AS seed, j.spec AS spec, j.job_dir AS job_dir, "
    "j.attempts AS attempts, j.cost AS cost, j.message AS message, "
    "j.last_checkpoint_step AS last_checkpoint_step, "
    "coalesce(json_extract(j.spec, '$.mpi_ranks'), 1) AS mpi_ranks, "
    "coalesce(json_extract(j.spec, '$.run.min_steps'), 0) AS min_steps, "
    "coalesce(json_extract(j.spec, '$.run.max_steps'), 0) AS max_steps";
/// kJobColumns with the spec left out (NULL).
constexpr std::string_view kJobColumnsWithoutSpec =
    "j.job_id AS job_id, j.status AS status, j.N AS N, j.P AS P, j.mu_ext AS mu_ext, "
    "j.realization AS realization, j.seed AS seed, NULL AS spec, j.job_dir AS job_dir, "
    "j.attempts AS attempts, j.cost AS cost, j.message AS message, "
    "j.last_checkpoint_step AS last_checkpoint_step, "
    "coalesce(json_extract(j.spec, '$.mpi_ranks'), 1) AS mpi_ranks, "
    "coalesce(json_extract(j.spec, '$.run.min_steps'), 0) AS min_steps, "
    "coalesce(json_extract(j.spec, '$.run.max_steps'), 0) AS max_steps";

/// Where each JobRow field is in a statement selecting kJobColumns: resolved by name once.
struct JobColumnIndex {
  int job_id, status, N, P, mu_ext, realization, seed, spec, job_dir, attempts, cost, message,
      last_checkpoint_step, mpi_ranks, min_steps, max_steps;
  explicit JobColumnIndex(const Statement& stmt)
      : job_id(stmt.column_index("job_id")),
        status(stmt.column_index("status")),
        N(stmt.column_index("N")),
        P(stmt.column_index("P")),
        mu_ext(stmt.column_index("mu_ext")),
        realization(stmt.column_index("realization")),
        seed(stmt.column_index("seed")),
        spec(stmt.column_index("spec")),
        job_dir(stmt.column_index("job_dir")),
        attempts(stmt.column_index("attempts")),
        cost(stmt.column_index("cost")),
        message(stmt.column_index("message")),
        last_checkpoint_step(stmt.column_index("last_checkpoint_step")),
        mpi_ranks(stmt.column_index("mpi_ranks")),
        min_steps(stmt.column_index("min_steps")),
        max_steps(stmt.column_index("max_steps")) {}
};

JobRow read_job(const Statement& stmt, const JobColumnIndex& c) {
  JobRow row;
  row.job_id = stmt.text(c.job_id);
  row.status = job_status_from_string(stmt.text(c.status));
  row.N = stmt.int64(c.N);
  row.P = stmt.real(c.P);
  row.mu_ext = stmt.real(c.mu_ext);
  row.realization = static_cast<int>(stmt.int64(c.realization));
  row.seed = static_cast<std::uint32_t>(stmt.int64(c.seed));
  if (!stmt.is_null(c.spec)) row.spec = nlohmann::json::parse(stmt.text(c.spec));
  row.job_dir = stmt.text(c.job_dir);
  row.attempts = static_cast<int>(stmt.int64(c.attempts));
  row.cost = stmt.real(c.cost);
  row.message = stmt.text(c.message);
  row.has_checkpoint = !stmt.is_null(c.last_checkpoint_step);
  if (row.has_checkpoint) row.last_checkpoint_step = stmt.int64(c.last_checkpoint_step);
  row.mpi_ranks = static_cast<int>(stmt.int64(c.mpi_ranks));
  row.min_steps = stmt.int64(c.min_steps);
  row.max_steps = stmt.int64(c.max_steps);
  return row;
}

/// True when campaign CAMPAIGN_ID has at least one link (in its current job set or not).
bool has_links(sqlite3* db, std::int64_t campaign_id) {
  Statement linked(db, "SELECT EXISTS (SELECT 1 FROM campaign_jobs WHERE campaign_id = ?)");
  linked.bind(1, campaign_id);
  linked.step();
  return linked.int64(0) != 0;
}

}  // namespace

std::vector<PlanEntry> Store::plan(const Campaign& campaign) const {
  std::vector<PlanEntry> entries;
  entries.reserve(campaign.jobs.size());
  // The jobs already linked to the campaign in one scan; any other job by its key.
  struct Linked {
    std::string status;
    std::int64_t attempts = 0;
    bool in_campaign = false;
  };
  std::unordered_map<std::string, Linked> linked;
  {
    Statement scan(db(),
                   "SELECT j.job_id, j.status, j.attempts, cj.in_campaign FROM campaigns c "
                   "JOIN campaign_jobs cj ON cj.campaign_id = c.campaign_id "
                   "JOIN jobs j ON j.job_id = cj.job_id WHERE c.name = ?");
    scan.bind(1, campaign.name);
    linked.reserve(campaign.jobs.size());
    while (scan.step()) {
      linked.emplace(scan.text(0), Linked{scan.text(1), scan.int64(2), scan.int64(3) == 1});
    }
  }
  Statement stmt(db(), "SELECT status, attempts FROM jobs WHERE job_id = ?");
  for (const PlannedJob& planned : campaign.jobs) {
    PlanEntry entry{planned.job_id, PlanEntry::Kind::new_job, JobStatus::pending};
    std::optional<Linked> found;
    if (const auto it = linked.find(planned.job_id); it != linked.end()) {
      found = it->second;
      entry.linked = it->second.in_campaign;
    } else {
      stmt.bind(1, planned.job_id);
      if (stmt.step()) found = Linked{stmt.text(0), stmt.int64(1), false};
      stmt.reset();
    }
    if (found) {
      entry.status = job_status_from_string(found->status);
      const std::int64_t attempts = found->attempts;
      if (entry.status == JobStatus::failed) {
        entry.kind = PlanEntry::Kind::rerun;
      } else if (is_terminal(entry.status)) {
        entry.kind = PlanEntry::Kind::finished;
      } else if (entry.status == JobStatus::running || attempts > 0) {
        entry.kind = PlanEntry::Kind::resume;
      }
    }
    entries.push_back(entry);
  }
  return entries;
}

std::int64_t Store::sync_campaign(const Campaign& campaign,
                                  const std::filesystem::path& jobs_root) {
  Transaction tx(db());
  const std::string source = campaign.document.dump();
  Statement upsert(db(), with_now("INSERT INTO campaigns (name, file, source, hash, created_at, "
                                  "updated_at) VALUES (?, ?, ?, ?, $NOW, $NOW) "
                                  "ON CONFLICT (name) DO UPDATE SET file = excluded.file, "
                                  "source = excluded.source, hash = excluded.hash, "
                                  "updated_at = excluded.updated_at"));
  upsert.bind(1, campaign.name).bind(2, campaign.file.string()).bind(3, source);
  upsert.bind(4, fnv1a_hex(source));
  upsert.run();
  Statement id(db(), "SELECT campaign_id FROM campaigns WHERE name = ?");
  id.bind(1, campaign.name);
  id.step();
  const std::int64_t campaign_id = id.int64(0);

  if (!links_match(campaign_id, campaign)) {
    Statement unlink(db(), "UPDATE campaign_jobs SET in_campaign = 0 WHERE campaign_id = ?");
    unlink.bind(1, campaign_id).run();
    // In job_id order: the ids are hashes, and inserting them sorted fills the primary-key
    // indexes of jobs and campaign_jobs page after page instead of at random places.
    std::vector<const PlannedJob*> by_id;
    by_id.reserve(campaign.jobs.size());
    for (const PlannedJob& planned : campaign.jobs) {
      if (planned.job_id.empty()) {
        throw StoreError("campaign " + campaign.name + ": a job has no id");
      }
      by_id.push_back(&planned);
    }
    std::sort(by_id.begin(), by_id.end(),
              [](const PlannedJob* a, const PlannedJob* b) { return a->job_id < b->job_id; });
    // A campaign without links yet (a new one: the first `run` of a large campaign) counts
    // its links in memory instead of through a trigger per link.
    std::optional<store_detail::SuspendedTrigger> link_trigger;
    if (!has_links(db(), campaign_id)) link_trigger.emplace(db(), "job_counts_link");
    store_detail::CampaignJobInserter inserter(db(), campaign_id, jobs_root,
                                               link_trigger
                                                   ? store_detail::LinkCounting::in_memory
                                                   : store_detail::LinkCounting::by_trigger);
    for (const PlannedJob* planned : by_id) inserter.add(*planned);
    if (link_trigger) {
      inserter.write_link_counts();
      link_trigger->restore();
    }
  }
  Statement rerun(db(),
                  "UPDATE jobs SET status = 'pending' WHERE status = 'failed' AND job_id IN "
                  "(SELECT job_id FROM campaign_jobs WHERE campaign_id = ? AND in_campaign = 1)");
  rerun.bind(1, campaign_id).run();
  tx.commit();
  return campaign_id;
}

bool Store::links_match(std::int64_t campaign_id, const Campaign& campaign) const {
  Statement count(db(),
                  "SELECT count(*) FROM campaign_jobs WHERE campaign_id = ? AND in_campaign = 1");
  count.bind(1, campaign_id);
  count.step();
  if (count.int64(0) != static_cast<std::int64_t>(campaign.jobs.size())) return false;
  std::unordered_map<std::string, std::int64_t> linked;
  linked.reserve(campaign.jobs.size());
  Statement links(db(),
                  "SELECT job_id, state_index FROM campaign_jobs WHERE campaign_id = ? AND "
                  "in_campaign = 1");
  links.bind(1, campaign_id);
  while (links.step()) linked.emplace(links.text(0), links.int64(1));
  for (const PlannedJob& planned : campaign.jobs) {
    const auto it = linked.find(planned.job_id);
    if (it == linked.end() || it->second != static_cast<std::int64_t>(planned.state_index)) {
      return false;
    }
  }
  return true;
}

std::vector<JobRow> Store::runnable_jobs(std::int64_t campaign_id, bool with_spec) const {
  Statement stmt(db(), "SELECT " + std::string(with_spec ? kJobColumns : kJobColumnsWithoutSpec) +
                           " FROM campaign_jobs cj JOIN jobs j ON j.job_id = cj.job_id "
                           "WHERE cj.campaign_id = ? AND cj.in_campaign = 1 AND "
                           "j.status IN ('pending', 'running') ORDER BY j.cost DESC, j.job_id");
  stmt.bind(1, campaign_id);
  const JobColumnIndex columns(stmt);
  std::vector<JobRow> rows;
  while (stmt.step()) rows.push_back(read_job(stmt, columns));
  return rows;
}

std::vector<RunnablePoint> Store::runnable_points(std::int64_t campaign_id) const {
  Statement stmt(db(),
                 "SELECT P, N, mu_ext, min_steps, max_steps, sum(jobs) FROM job_counts "
                 "WHERE campaign_id = ? AND in_campaign = 1 AND status IN ('pending', 'running') "
                 "GROUP BY P, N, mu_ext, min_steps, max_steps ORDER BY P, N, mu_ext");
  stmt.bind(1, campaign_id);
  std::vector<RunnablePoint> points;
  while (stmt.step()) {
    points.push_back(
        {stmt.real(0), stmt.int64(1), stmt.real(2), stmt.int64(3), stmt.int64(4), stmt.int64(5)});
  }
  return points;
}

std::optional<JobRow> Store::job(const std::string& job_id) const {
  Statement stmt(db(), sql::kKeepPrepared,
                 "SELECT " + std::string(kJobColumns) + " FROM jobs j WHERE j.job_id = ?");
  stmt.bind(1, job_id);
  if (!stmt.step()) return std::nullopt;
  return read_job(stmt, JobColumnIndex(stmt));
}

std::optional<std::int64_t> Store::campaign_id(const std::string& name) const {
  Statement stmt(db(), "SELECT campaign_id FROM campaigns WHERE name = ?");
  stmt.bind(1, name);
  if (!stmt.step()) return std::nullopt;
  return stmt.int64(0);
}

void Store::set_job_dir(const std::string& job_id, const std::filesystem::path& dir) {
  Transaction tx(db());
  Statement open(db(), "SELECT count(*) FROM attempts WHERE job_id = ? AND ended_at IS NULL");
  open.bind(1, job_id);
  open.step();
  if (open.int64(0) > 0) {
    throw StoreError("job " + job_id + ": its directory cannot move while an attempt is open");
  }
  Statement stmt(db(), "UPDATE jobs SET job_dir = ? WHERE job_id = ?");
  stmt.bind(1, dir.string()).bind(2, job_id).run();
  tx.commit();
}

}  // namespace rheo
