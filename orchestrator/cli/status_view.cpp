#include "status_view.hpp"

#include "rheo/util/encode.hpp"
#include "table.hpp"

namespace rheo::cli {
namespace {

using nlohmann::json;

json counts_to_json(const StatusCounts& counts) {
  json out = json::object();
  for (const JobStatus status : kJobStatuses) out[to_string(status)] = counts[status];
  return out;
}

}  // namespace

json status_to_json(const StatusSummary& summary) {
  json campaigns = json::array();
  for (const auto& c : summary.campaigns) {
    json states = json::array();
    for (const auto& s : c.states) {
      states.push_back({{"state_index", s.state_index},
                        {"P", s.P},
                        {"N", s.N},
                        {"jobs", s.jobs},
                        {"counts", counts_to_json(s.counts)}});
    }
    json running = json::array();
    for (const auto& r : c.running) {
      running.push_back({{"attempt_id", r.attempt_id},
                         {"job_id", r.job_id},
                         {"started_at", r.started_at},
                         {"host", r.host},
                         {"pid", r.pid},
                         {"executor", r.executor},
                         {"external_id", r.external_id},
                         {"last_checkpoint_step",
                          r.last_checkpoint_step ? json(*r.last_checkpoint_step) : json(nullptr)},
                         {"P", r.P},
                         {"N", r.N},
                         {"mu_ext", r.mu_ext},
                         {"realization", r.realization}});
    }
    json failures = json::array();
    for (const auto& f : c.failures) {
      failures.push_back({{"job_id", f.job_id},
                          {"P", f.P},
                          {"N", f.N},
                          {"mu_ext", f.mu_ext},
                          {"realization", f.realization},
                          {"attempts", f.attempts},
                          {"reason", f.reason}});
    }
    campaigns.push_back({{"campaign_id", c.campaign_id},
                         {"name", c.name},
                         {"file", c.file},
                         {"updated_at", c.updated_at},
                         {"jobs", c.jobs},
                         {"dropped_jobs", c.dropped_jobs},
                         {"counts", counts_to_json(c.counts)},
                         {"left", c.left},
                         {"states", std::move(states)},
                         {"running", std::move(running)},
                         {"failures", std::move(failures)}});
  }
  return {
      {"schema_version", summary.schema_version},
      {"campaigns", std::move(campaigns)},
      {"totals", {{"jobs", summary.total_jobs}, {"counts", counts_to_json(summary.total_counts)}}}};
}

void print_status(const StatusSummary& summary, const std::string& db_name, std::ostream& out) {
  if (summary.campaigns.empty()) out << db_name << ": no campaign has been run\n";
  for (const auto& c : summary.campaigns) {
    out << "campaign \"" << util::terminal_text(c.name) << "\": " << c.jobs << " jobs";
    for (const JobStatus status : kJobStatuses) {
      if (c.counts[status] != 0) out << ", " << c.counts[status] << ' ' << job_status_name(status);
    }
    if (c.dropped_jobs > 0) {
      out << " (" << c.dropped_jobs << " earlier jobs no longer in the campaign are kept)";
    }
    out << '\n';
    std::vector<std::string> header{"P", "N", "jobs"};
    for (const JobStatus status : kJobStatuses) header.push_back(to_string(status));
    Table table(header);
    for (const auto& s : c.states) {
      std::vector<std::string> row{format_g(s.P), std::to_string(s.N), std::to_string(s.jobs)};
      for (const JobStatus status : kJobStatuses) row.push_back(std::to_string(s.counts[status]));
      table.add(row);
    }
    table.print(out);
    if (!c.running.empty()) {
      out << "running:\n";
      for (const auto& r : c.running) {
        out << "  " << util::terminal_text(r.job_id) << " P=" << format_g(r.P) << " N=" << r.N
            << " mu_ext=" << format_g(r.mu_ext) << " pid " << r.pid;
        if (!r.host.empty()) out << " on " << util::terminal_text(r.host);
        out << " since " << util::terminal_text(r.started_at) << '\n';
      }
    }
    if (!c.failures.empty()) {
      out << "failures:\n";
      for (const auto& f : c.failures) {
        out << "  " << util::terminal_text(f.job_id) << " P=" << format_g(f.P) << " N=" << f.N
            << " mu_ext=" << format_g(f.mu_ext) << " r=" << f.realization << ": "
            << (f.reason.empty() ? "(no reason recorded)" : util::terminal_text(f.reason)) << '\n';
      }
    }
  }
}

}  // namespace rheo::cli
