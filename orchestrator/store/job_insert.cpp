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

CampaignJobInserter::CampaignJobInserter(sqlite3* db, std::int64_t campaign_id,
                                         std::filesystem::path jobs_root)
    : insert_job_(db, with_now("INSERT INTO jobs (job_id, N, P, mu_ext, realization, seed, spec, "
                               "job_dir, status, cost, created_at, kind) VALUES "
                               "(?, ?, ?, ?, ?, ?, ?, ?, 'pending', ?, $NOW, ?) "
                               "ON CONFLICT (job_id) DO NOTHING")),
      link_(db,
            "INSERT INTO campaign_jobs (campaign_id, job_id, state_index, in_campaign) "
            "VALUES (?, ?, ?, 1) ON CONFLICT (campaign_id, job_id) DO UPDATE SET "
            "in_campaign = 1, state_index = excluded.state_index"),
      campaign_id_(campaign_id),
      jobs_root_(std::move(jobs_root)) {}

std::string CampaignJobInserter::spec_document(const PlannedJob& planned) {
  const JobSpec& spec = planned.spec;
  const auto key = std::make_pair(planned.state_index, static_cast<int>(spec.kind));
  auto it = documents_.find(key);
  if (it == documents_.end()) {
    nlohmann::json document = to_json(spec);
    document.erase("job_dir");
    it = documents_.emplace(key, util::JsonSplice(document, {"job_id", "mu_ext", "seed"})).first;
  }
  return it->second.fill({planned.job_id, spec.mu_ext, spec.seed});
}

void CampaignJobInserter::add(const PlannedJob& planned) {
  const JobSpec& spec = planned.spec;
  insert_job_.bind(1, planned.job_id)
      .bind(2, spec.N)
      .bind(3, spec.P)
      .bind(4, spec.mu_ext)
      .bind(5, planned.realization)
      .bind(6, static_cast<std::int64_t>(spec.seed))
      .bind(7, spec_document(planned))
      .bind(8, (jobs_root_ / planned.job_id).string())
      .bind(9, planned.cost)
      .bind(10, to_string(spec.kind));
  insert_job_.run();
  link_.bind(1, campaign_id_)
      .bind(2, planned.job_id)
      .bind(3, static_cast<std::int64_t>(planned.state_index));
  link_.run();
}

}  // namespace store_detail

}  // namespace rheo
