#include "rheo/reanalyze.hpp"

#include <cmath>

#include "rheo/jamming.hpp"
#include "rheo/run_analysis.hpp"

namespace rheo {
namespace {

/// Why the worker stopped: recorded since analysis version 2, inferred before.
StopCause stop_cause_of(const StoredResult& r) {
  if (r.event.contains("stop") && r.event.at("stop").is_string()) {
    if (auto cause = stop_cause_from_string(r.event.at("stop").get<std::string>())) return *cause;
  }
  if (r.status == JobStatus::arrested) return StopCause::arrested;
  if (r.status == JobStatus::box_guard) return StopCause::box_guard;
  return r.event.value("converged", false) ? StopCause::converged : StopCause::max_steps;
}

/// The worker's own reason for stopping (arrest, box guard), without the analysis's additions.
std::string stop_reason_of(const StoredResult& r) {
  for (const char* field : {"stop_reason", "reason"}) {
    if (r.event.contains(field) && r.event.at(field).is_string()) {
      return r.event.at(field).get<std::string>();
    }
  }
  return "";
}

/// The packing's mean diameter: recorded since analysis version 2; before, recovered exactly
/// from a sample's I = g d sqrt(rho_p / P).
double mean_diameter_of(const Store& store, const StoredResult& r, double rho_p) {
  if (r.event.contains("mean_diameter") && r.event.at("mean_diameter").is_number()) {
    return r.event.at("mean_diameter").get<double>();
  }
  double d = std::nan("");
  const std::size_t I = series_index("I"), g = series_index("shear_rate"),
                    P = series_index("pressure");
  store.scan_samples(r.job_id, 0, [&](const SeriesValues& row) {
    if (std::isfinite(d)) return;
    if (row[g] > 0 && row[P] > 0 && std::isfinite(row[I]))
      d = row[I] / (row[g] * std::sqrt(rho_p / row[P]));
  });
  return std::isfinite(d) ? d : 1.0;
}

/// Replaces the analysis of job JOB_ID by EVENT and counts it in SUMMARY under STATUS.
void store_reanalysis(Store& store, const std::string& job_id, const nlohmann::json& event,
                      const std::string& status, ReanalysisSummary& summary) {
  try {
    store.replace_analysis(job_id, decode_result_event(event));
  } catch (const ResultEventError& e) {
    throw std::runtime_error(std::string("reanalysed result: ") + e.what());
  }
  ++summary.results;
  ++summary.by_status[status];
}

/// Reanalyzes the stored result R (one transaction), counting it in SUMMARY. Throws
/// StoreError when the database fails, other exceptions for bad data of this job.
void reanalyze_one(Store& store, const StoredResult& r, ReanalysisSummary& summary) {
  nlohmann::json doc = r.spec;
  doc["job_dir"] = ".";
  JobSpec spec;
  try {
    spec = job_spec_from_json(doc);
  } catch (const SpecError& e) {
    throw std::runtime_error(std::string("stored spec: ") + e.what());
  }
  const double d = mean_diameter_of(store, r, spec.protocol.rho_p);
  const SeriesScan scan = [&store, &r](std::int64_t first,
                                       const std::function<void(const SeriesValues&)>& visit) {
    store.scan_samples(r.job_id, first, visit);
  };
  if (spec.kind == JobKind::isotropic) {
    // A jamming-reference run: its own analysis (rheo/jamming.hpp), no flow classification.
    const JammingAnalysis jam = analyse_jamming(scan, static_cast<std::int64_t>(r.series_samples),
                                                spec, d, spec.protocol.rho_p);
    if (!jam.jammed) {
      summary.changes.push_back(r.job_id + ": isotropic run no longer counts as jammed (" +
                                jam.reason + "); its stored result is kept");
      return;
    }
    nlohmann::json event = r.event;
    event.update(jamming_result_fields(jam, spec, d));
    store_reanalysis(store, r.job_id, event, jam.status, summary);
    return;
  }
  std::vector<CoarseSeries> coarse(kTransientObservables.size());
  std::int64_t rows = 0;
  store.scan_samples(r.job_id, 0, [&](const SeriesValues& row) {
    for (std::size_t i = 0; i < kTransientObservables.size(); ++i) {
      coarse[i].add(row[series_index(kTransientObservables[i])]);
    }
    ++rows;
  });
  const RunAnalysis analysis =
      analyse_run(stop_cause_of(r), stop_reason_of(r), transient_end(coarse), rows, scan, spec.run,
                  d, spec.protocol.rho_p);
  nlohmann::json event = r.event;
  event.update(result_fields(analysis, spec.run.sample_interval));
  event.erase("mean_flow");
  event.erase("mean_abs_beta");
  store_reanalysis(store, r.job_id, event, analysis.status, summary);
  if (analysis.status != to_string(r.status)) {
    ++summary.status_changed;
    summary.changes.push_back(r.job_id + ": " + to_string(r.status) + " -> " + analysis.status +
                              (analysis.reason.empty() ? "" : " (" + analysis.reason + ")"));
  }
}

}  // namespace

ReanalysisSummary reanalyze(Store& store, const std::optional<std::string>& campaign,
                            bool only_stale) {
  if (campaign && !store.campaign_id(*campaign)) {
    throw StoreError("no campaign named \"" + *campaign + "\" in this database");
  }
  ReanalysisSummary summary;
  for (const StoredResult& r : store.stored_results(campaign)) {
    if (only_stale && r.analysis_version >= kAnalysisVersion) continue;
    try {
      reanalyze_one(store, r, summary);
    } catch (const StoreError&) {
      throw;  // the database failed: the run or command stops
    } catch (const std::exception& e) {
      // Bad data of one job (a cell length of 0 or inf in its series, a damaged spec): that
      // job is flagged and keeps its stored result; the others are reanalyzed.
      summary.not_reanalyzed.push_back(r.job_id + ": " + e.what());
    }
  }
  return summary;
}

}  // namespace rheo
