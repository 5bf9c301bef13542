#include "job_insert.hpp"

#include "rheo/store.hpp"

namespace rheo {

namespace store_detail {

std::string with_now(std::string_view sql) {
  std::string out(sql);
  for (std::size_t at = out.find("$NOW"); at != std::string::npos; at = out.find("$NOW")) {
    out.replace(at, 4, kNow);
  }
  return out;
}

SuspendedTrigger::SuspendedTrigger(sqlite3* db, std::string name)
    : db_(db), name_(std::move(name)) {
  sql::Statement find(db, "SELECT sql FROM sqlite_master WHERE type = 'trigger' AND name = ?");
  find.bind(1, name_);
  if (!find.step() || find.is_null(0)) {
    throw StoreError("the database has no trigger " + name_ + " (the schema was edited)");
  }
  sql_ = find.text(0);
  sql::exec(db, "DROP TRIGGER " + name_);
}

void SuspendedTrigger::restore() {
  sql::exec(db_, sql_);
}

CampaignJobInserter::CampaignJobInserter(sqlite3* db, std::int64_t campaign_id,
                                         std::filesystem::path jobs_root, LinkCounting counting)
    : db_(db),
      insert_job_(db, with_now("INSERT INTO jobs (job_id, N, P, mu_ext, realization, seed, spec, "
                               "job_dir, status, cost, created_at, kind) VALUES "
                               "(?, ?, ?, ?, ?, ?, ?, ?, 'pending', ?, $NOW, ?) "
                               "ON CONFLICT (job_id) DO NOTHING")),
      // Counted in memory, a link must be new: a second link of one job to a campaign without
      // links (impossible: job ids are unique in a campaign) fails instead of being miscounted.
      link_(db, counting == LinkCounting::in_memory
                    ? "INSERT INTO campaign_jobs (campaign_id, job_id, state_index, in_campaign) "
                      "VALUES (?, ?, ?, 1)"
                    : "INSERT INTO campaign_jobs (campaign_id, job_id, state_index, in_campaign) "
                      "VALUES (?, ?, ?, 1) ON CONFLICT (campaign_id, job_id) DO UPDATE SET "
                      "in_campaign = 1, state_index = excluded.state_index"),
      campaign_id_(campaign_id),
      jobs_root_(std::move(jobs_root)),
      counting_(counting) {}

const CampaignJobInserter::StateDocument& CampaignJobInserter::state_document(
    const PlannedJob& planned) {
  const JobSpec& spec = planned.spec;
  const auto key = std::make_pair(planned.state_index, static_cast<int>(spec.kind));
  auto it = documents_.find(key);
  if (it == documents_.end()) {
    nlohmann::json document = to_json(spec);
    document.erase("job_dir");
    it = documents_
             .emplace(key, StateDocument{util::JsonSplice(document, {"job_id", "mu_ext", "seed"}),
                                         spec.run.min_steps, spec.run.max_steps})
             .first;
  }
  return it->second;
}

void CampaignJobInserter::add(const PlannedJob& planned) {
  const JobSpec& spec = planned.spec;
  const StateDocument& stored = state_document(planned);  // the spec a new row gets
  insert_job_.bind(1, planned.job_id)
      .bind(2, spec.N)
      .bind(3, spec.P)
      .bind(4, spec.mu_ext)
      .bind(5, planned.realization)
      .bind(6, static_cast<std::int64_t>(spec.seed))
      .bind(7, stored.splice.fill({planned.job_id, spec.mu_ext, spec.seed}))
      .bind(8, (jobs_root_ / planned.job_id).string())
      .bind(9, planned.cost)
      .bind(10, to_string(spec.kind));
  insert_job_.run();
  if (counting_ == LinkCounting::in_memory) {
    // A new row has the values just bound; a job another campaign inserted keeps its own.
    CountKey key;
    if (sql::changes(db_) == 1) {
      key = CountKey{static_cast<std::int64_t>(planned.state_index),
                     spec.P,
                     spec.N,
                     spec.mu_ext,
                     stored.min_steps,
                     stored.max_steps,
                     "pending"};
    } else {
      key = existing_job_key(planned.job_id, planned.state_index);
    }
    ++link_counts_[std::move(key)];
  }
  link_.bind(1, campaign_id_)
      .bind(2, planned.job_id)
      .bind(3, static_cast<std::int64_t>(planned.state_index));
  link_.run();
}

CampaignJobInserter::CountKey CampaignJobInserter::existing_job_key(const std::string& job_id,
                                                                    std::size_t state_index) {
  // The values job_counts_link reads (db/migrations/007_counts.sql).
  sql::Statement row(db_,
                     "SELECT P, N, mu_ext, coalesce(json_extract(spec, '$.run.min_steps'), 0), "
                     "coalesce(json_extract(spec, '$.run.max_steps'), 0), status FROM jobs "
                     "WHERE job_id = ?");
  row.bind(1, job_id);
  if (!row.step()) throw StoreError("job " + job_id + ": not in the database after its insert");
  return CountKey{static_cast<std::int64_t>(state_index),
                  row.real(0),
                  row.int64(1),
                  row.real(2),
                  row.int64(3),
                  row.int64(4),
                  row.text(5)};
}

void CampaignJobInserter::write_link_counts() {
  sql::Statement insert(
      db_,
      "INSERT INTO job_counts (campaign_id, state_index, in_campaign, P, N, mu_ext, min_steps, "
      "max_steps, status, jobs) VALUES (?, ?, 1, ?, ?, ?, ?, ?, ?, ?) "
      "ON CONFLICT (campaign_id, state_index, in_campaign, P, N, mu_ext, min_steps, max_steps, "
      "status) DO UPDATE SET jobs = jobs + excluded.jobs");
  for (const auto& [key, jobs] : link_counts_) {
    insert.bind(1, campaign_id_)
        .bind(2, key.state_index)
        .bind(3, key.P)
        .bind(4, key.N)
        .bind(5, key.mu_ext)
        .bind(6, key.min_steps)
        .bind(7, key.max_steps)
        .bind(8, key.status)
        .bind(9, jobs);
    insert.run();
  }
  link_counts_.clear();
}

}  // namespace store_detail

}  // namespace rheo
