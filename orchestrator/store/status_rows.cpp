#include <map>

#include "rheo/store.hpp"
#include "sqlite.hpp"

// The status summary: counts per campaign and state, running attempts, failures.

namespace rheo {

using sql::Statement;

StatusSummary Store::status() const {
  const sql::ReadSnapshot snapshot(db());  // counts, running and failures from one state
  StatusSummary summary;
  summary.schema_version = schema_version();

  std::map<std::int64_t, std::size_t> index_of_campaign;
  Statement list(db(),
                 "SELECT campaign_id, name, file, updated_at, "
                 "(SELECT coalesce(sum(jobs), 0) FROM job_counts k "
                 "WHERE k.campaign_id = c.campaign_id AND k.in_campaign = 0) AS dropped_jobs "
                 "FROM campaigns c ORDER BY campaign_id");
  {
    const int id = list.column_index("campaign_id"), name = list.column_index("name"),
              file = list.column_index("file"), updated_at = list.column_index("updated_at"),
              dropped_jobs = list.column_index("dropped_jobs");
    while (list.step()) {
      index_of_campaign[list.int64(id)] = summary.campaigns.size();
      StatusSummary::Campaign& campaign = summary.campaigns.emplace_back();
      campaign.campaign_id = list.int64(id);
      campaign.name = list.text(name);
      campaign.file = list.text(file);
      campaign.updated_at = list.text(updated_at);
      campaign.dropped_jobs = list.int64(dropped_jobs);
    }
  }
  auto campaign_of = [&](std::int64_t id) -> StatusSummary::Campaign& {
    return summary.campaigns[index_of_campaign.at(id)];
  };

  // The trigger-kept counts (db/migrations/007_counts.sql), not a join over every job.
  Statement counts(db(),
                   "SELECT campaign_id, state_index, P, N, status, sum(jobs) AS jobs "
                   "FROM job_counts WHERE in_campaign = 1 "
                   "GROUP BY campaign_id, state_index, P, N, status "
                   "ORDER BY campaign_id, state_index, P, N");
  const int count_campaign = counts.column_index("campaign_id"),
            count_state = counts.column_index("state_index"), count_P = counts.column_index("P"),
            count_N = counts.column_index("N"), count_status = counts.column_index("status"),
            count_jobs = counts.column_index("jobs");
  while (counts.step()) {
    auto& campaign = campaign_of(counts.int64(count_campaign));
    const std::int64_t state_index = counts.int64(count_state);
    const double P = counts.real(count_P);
    const std::int64_t N = counts.int64(count_N);
    if (campaign.states.empty() || campaign.states.back().state_index != state_index ||
        campaign.states.back().P != P || campaign.states.back().N != N) {
      campaign.states.push_back({state_index, P, N, 0, {}});
    }
    const JobStatus status = job_status_from_string(counts.text(count_status));
    const std::int64_t n = counts.int64(count_jobs);
    auto& state = campaign.states.back();
    state.jobs += n;
    state.counts[status] += n;
    campaign.jobs += n;
    campaign.counts[status] += n;
    if (!is_terminal(status)) campaign.left += n;
  }

  Statement all(db(), "SELECT status, count(*) AS jobs FROM jobs GROUP BY status");
  const int all_status = all.column_index("status"), all_jobs = all.column_index("jobs");
  while (all.step()) {
    summary.total_counts[job_status_from_string(all.text(all_status))] = all.int64(all_jobs);
    summary.total_jobs += all.int64(all_jobs);
  }

  Statement running(db(),
                    "SELECT cj.campaign_id AS campaign_id, a.attempt_id AS attempt_id, "
                    "a.job_id AS job_id, a.started_at AS started_at, a.host AS host, "
                    "a.pid AS pid, a.executor AS executor, a.external_id AS external_id, "
                    "a.last_checkpoint_step AS last_checkpoint_step, j.P AS P, j.N AS N, "
                    "j.mu_ext AS mu_ext, j.realization AS realization FROM attempts a "
                    "JOIN jobs j ON j.job_id = a.job_id "
                    "JOIN campaign_jobs cj ON cj.job_id = a.job_id AND cj.in_campaign = 1 "
                    "WHERE a.ended_at IS NULL ORDER BY a.attempt_id");
  {
    const int campaign_id = running.column_index("campaign_id"),
              attempt_id = running.column_index("attempt_id"),
              job_id = running.column_index("job_id"),
              started_at = running.column_index("started_at"), host = running.column_index("host"),
              pid = running.column_index("pid"), executor = running.column_index("executor"),
              external_id = running.column_index("external_id"),
              checkpoint = running.column_index("last_checkpoint_step"),
              P = running.column_index("P"), N = running.column_index("N"),
              mu_ext = running.column_index("mu_ext"),
              realization = running.column_index("realization");
    while (running.step()) {
      StatusSummary::Running entry;
      entry.attempt_id = running.int64(attempt_id);
      entry.job_id = running.text(job_id);
      entry.started_at = running.text(started_at);
      entry.host = running.text(host);
      entry.pid = running.int64(pid);
      entry.executor = running.text(executor);
      entry.external_id = running.text(external_id);
      if (!running.is_null(checkpoint)) entry.last_checkpoint_step = running.int64(checkpoint);
      entry.P = running.real(P);
      entry.N = running.int64(N);
      entry.mu_ext = running.real(mu_ext);
      entry.realization = running.int64(realization);
      campaign_of(running.int64(campaign_id)).running.push_back(std::move(entry));
    }
  }

  Statement failures(db(),
                     "SELECT cj.campaign_id AS campaign_id, j.job_id AS job_id, j.P AS P, "
                     "j.N AS N, j.mu_ext AS mu_ext, j.realization AS realization, "
                     "j.attempts AS attempts, j.message AS message FROM jobs j "
                     "JOIN campaign_jobs cj ON cj.job_id = j.job_id AND cj.in_campaign = 1 "
                     "WHERE j.status = 'failed' ORDER BY cj.campaign_id, j.P, j.N, "
                     "j.mu_ext, j.realization");
  {
    const int campaign_id = failures.column_index("campaign_id"),
              job_id = failures.column_index("job_id"), P = failures.column_index("P"),
              N = failures.column_index("N"), mu_ext = failures.column_index("mu_ext"),
              realization = failures.column_index("realization"),
              attempts = failures.column_index("attempts"),
              message = failures.column_index("message");
    while (failures.step()) {
      campaign_of(failures.int64(campaign_id))
          .failures.push_back({failures.text(job_id), failures.real(P), failures.int64(N),
                               failures.real(mu_ext), failures.int64(realization),
                               failures.int64(attempts), failures.text(message)});
    }
  }
  return summary;
}

}  // namespace rheo
