// read_report_data, read_series, read_targets: the report's rows from the database.
#include "report_data.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <tuple>

#include "report_folder.hpp"
#include "rheo/job_spec.hpp"
#include "rheo/util/encode.hpp"

namespace rheo::analysis_detail {
namespace {

std::string choose_campaign(const Store& store, const ReportOptions& o) {
  const auto names = store.campaign_names();
  if (o.campaign) {
    if (std::find(names.begin(), names.end(), *o.campaign) == names.end())
      throw std::invalid_argument(o.db.string() + ": no campaign named \"" + *o.campaign + "\"");
    return *o.campaign;
  }
  if (names.size() == 1) return names[0];
  if (names.empty()) throw std::invalid_argument(o.db.string() + ": no campaign has been run");
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  throw std::invalid_argument(o.db.string() + " has several campaigns (" + list +
                              "): choose one with --campaign NAME");
}

/// The campaign's current jobs, counted into DATA's status, version and open-job tallies.
void read_runs(const Store& store, IConvention convention, ReportData& data) {
  for (const CampaignRunRow& r : store.campaign_runs(data.campaign)) {
    RunRow run;
    run.job_id = r.job_id;
    run.P = r.P;
    run.N = r.N;
    run.mu_ext = r.mu_ext;
    run.realization = r.realization;
    run.status = to_string(r.status);
    run.job_status = r.status;
    run.reason = r.reason;
    run.converged = r.converged.value_or(true);
    run.I = in_convention(convention, r.I, r.I_paper);
    run.kind = to_string(r.kind);
    run.shear = r.kind == JobKind::shear;
    const bool open_job =
        run.job_status == JobStatus::pending || run.job_status == JobStatus::running;
    if (!open_job && run.job_status != JobStatus::failed && r.analysis_version) {
      run.analysis_version = std::to_string(*r.analysis_version);
    }
    if (!run.analysis_version.empty()) ++data.analysis_versions[run.analysis_version];
    ++data.status_counts[run.status];
    if (open_job) ++data.open_jobs;
    data.runs.push_back(run);
  }
}

/// The runs whose series the report draws (see read_series), before their samples are read.
std::vector<const RunRow*> series_runs(const ReportData& data, const ReportOptions& o) {
  std::vector<const RunRow*> series;
  if (!o.series_jobs.empty()) {
    for (const auto& id : o.series_jobs) {
      const RunRow* found = nullptr;
      for (const auto& r : data.runs)
        if (r.job_id == id) found = &r;
      if (!found)
        throw std::invalid_argument("--series " + id + ": no such job in campaign \"" +
                                    data.campaign + "\"");
      series.push_back(found);
    }
    return series;
  }
  const double target = o.analysis.convention == IConvention::paper ? 5e-3 : 2e-2;
  std::map<std::pair<double, long long>, const RunRow*> best;
  for (const auto& r : data.runs) {
    if (r.job_status != JobStatus::done || !(r.I > 0)) continue;
    auto& b = best[{r.P, r.N}];
    if (!b || std::abs(std::log(r.I / target)) < std::abs(std::log(b->I / target))) b = &r;
  }
  std::vector<const RunRow*> cands;
  cands.reserve(best.size());
  for (const auto& [k, r] : best) cands.push_back(r);
  std::sort(cands.begin(), cands.end(), [&](const RunRow* x, const RunRow* y) {
    return std::abs(std::log(x->I / target)) < std::abs(std::log(y->I / target));
  });
  for (std::size_t k = 0; k < cands.size() && static_cast<int>(k) < o.max_series; ++k)
    series.push_back(cands[k]);
  std::sort(series.begin(), series.end(), [](const RunRow* x, const RunRow* y) {
    return std::tie(x->P, x->N) < std::tie(y->P, y->N);
  });
  return series;
}

}  // namespace

ReportData read_report_data(const Store& store, const ReportOptions& options) {
  ReportData data;
  data.campaign = choose_campaign(store, options);
  data.analysis = analyse_campaign(store, data.campaign, options.analysis);
  read_runs(store, options.analysis.convention, data);
  return data;
}

std::vector<JobSeries> read_series(const Store& store, const ReportData& data,
                                   const ReportOptions& options,
                                   std::vector<std::string>& warnings) {
  const IConvention convention = options.analysis.convention;
  std::vector<JobSeries> out;
  for (const RunRow* r : series_runs(data, options)) {
    // The job id becomes a file name in OUT: one read from a crafted database ("../../x", a
    // newline) is left out with a warning.
    if (!is_plain_file_name(r->job_id)) {
      warnings.push_back("job id " + util::printable(r->job_id) +
                         " is not a plain file name (letters, digits, '.', '_', '-'): "
                         "its time series is left out");
      continue;
    }
    const auto samples = store.job_samples(r->job_id);
    JobSeries s;
    s.run = *r;
    s.samples.reserve(samples.size());
    for (const JobSample& sample : samples) {
      s.samples.push_back({sample.time,
                           convention == IConvention::paper ? sample.I_paper : sample.I, sample.mu,
                           sample.phi, sample.Z});
    }
    if (s.samples.empty()) warnings.push_back("job " + r->job_id + " has no imported time series");
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<PlacementRecord> read_targets(const Store& store, const std::string& campaign) {
  std::vector<PlacementRecord> targets;
  if (const auto id = store.campaign_id(campaign)) targets = store.placements(*id);
  std::stable_sort(
      targets.begin(), targets.end(), [](const PlacementRecord& x, const PlacementRecord& y) {
        return std::tie(x.kind, x.P, x.N, x.target) < std::tie(y.kind, y.P, y.N, y.target);
      });
  return targets;
}

}  // namespace rheo::analysis_detail
