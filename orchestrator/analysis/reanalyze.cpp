#include "rheo/reanalyze.hpp"

#include <cmath>

#include "rheo/jamming.hpp"
#include "rheo/run_analysis.hpp"

namespace rheo {
namespace {

/// Why the worker stopped: recorded since analysis version 2, inferred before.
StopCause stop_cause_of(const ResultEvent& stored) {
  if (auto cause = stop_cause_from_string(stored.stop)) return *cause;
  if (stored.status == Classification::arrested) return StopCause::arrested;
  if (stored.status == Classification::box_guard) return StopCause::box_guard;
  return stored.converged ? StopCause::converged : StopCause::max_steps;
}

/// The worker's own reason for stopping (arrest, box guard), without the analysis's additions:
/// `stop_reason` where the record has one (even empty), else an older worker's `reason`. Read
/// from the record as stored, since the decoded event does not tell an empty field from none.
std::string stop_reason_of(const ResultEvent& stored) {
  for (const char* field : {"stop_reason", "reason"}) {
    if (stored.raw.contains(field) && stored.raw.at(field).is_string()) {
      return stored.raw.at(field).get<std::string>();
    }
  }
  return "";
}

/// The packing's mean diameter: recorded since analysis version 2; before, recovered exactly
/// from a sample's I = g d sqrt(rho_p / P).
double mean_diameter_of(const Store& store, const StoredResult& r, const ResultEvent& stored,
                        double rho_p) {
  if (stored.mean_diameter) return *stored.mean_diameter;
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

/// STORED with the fields of ANALYSIS (a result_of or jamming_result_of: every field but the
/// run's own, job_id, steps, time, wall_s and series_file, which stay STORED's). Its raw
/// object is the stored one with the new fields written over it (keys of older or newer
/// workers kept) and the fields of analysis version 1 that no analysis gives any more dropped.
ResultEvent reanalysed(const ResultEvent& stored, ResultEvent analysis) {
  analysis.job_id = stored.job_id;
  analysis.steps = stored.steps;
  analysis.time = stored.time;
  analysis.wall_s = stored.wall_s;
  analysis.series_file = stored.series_file;
  nlohmann::json raw = stored.raw;
  raw.update(encode_result_event(analysis));
  raw.erase("mean_flow");
  raw.erase("mean_abs_beta");
  analysis.raw = std::move(raw);
  return analysis;
}

/// Replaces the analysis of job JOB_ID by RESULT and counts it in SUMMARY under its status.
void store_reanalysis(Store& store, const std::string& job_id, const ResultEvent& result,
                      ReanalysisSummary& summary) {
  store.replace_analysis(job_id, result);
  ++summary.results;
  ++summary.by_status[std::string(to_string(result.status))];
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
  ResultEvent stored;
  try {
    stored = decode_result_event(r.event);
  } catch (const ResultEventError& e) {
    throw std::runtime_error(std::string("stored result: ") + e.what());
  }
  const double d = mean_diameter_of(store, r, stored, spec.protocol.rho_p);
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
    store_reanalysis(store, r.job_id, reanalysed(stored, jamming_result_of(jam, spec, d)), summary);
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
      analyse_run(stop_cause_of(stored), stop_reason_of(stored), transient_end(coarse), rows, scan,
                  spec.run, d, spec.protocol.rho_p);
  store_reanalysis(store, r.job_id,
                   reanalysed(stored, result_of(analysis, spec.run.sample_interval)), summary);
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
