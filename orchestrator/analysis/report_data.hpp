#pragma once
// Internal to the report: what it shows, read from a database opened read-only into typed
// rows, before anything is drawn or written.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rheo/analysis_db.hpp"
#include "rheo/job_status.hpp"
#include "rheo/report.hpp"
#include "rheo/store.hpp"

namespace rheo::analysis_detail {

/// One current job of the campaign (a row of `runs`, with its result's analysis version).
struct RunRow {
  std::string job_id, status, reason, kind = "shear";  ///< status, kind: as the database has them
  std::optional<JobStatus> job_status;                 ///< status, when it is one
  bool shear = true;                                   ///< kind is JobKind::shear
  bool converged = true;            ///< false: done but stopped at max_steps (runs.converged = 0)
  double P = 0, mu_ext = 0, I = 0;  ///< I in the analysis' convention
  long long N = 0;
  int realization = 0;
  std::string analysis_version;  ///< of its result; empty for open and failed jobs
};

/// One sample of a job's time series (the `samples` table; NaN where it has no number).
struct SeriesSample {
  double time = 0, I = 0, mu = 0, phi = 0, Z = 0;  ///< I in the analysis' convention
};

/// The time series of one job the report draws.
struct JobSeries {
  RunRow run;
  std::vector<SeriesSample> samples;  ///< in step order
};

struct ReportData {
  std::string campaign;
  CampaignAnalysis analysis;
  std::vector<RunRow> runs;                      ///< in (P, N, mu_ext, realization) order
  std::map<std::string, int> status_counts;      ///< jobs per status word
  std::map<std::string, int> analysis_versions;  ///< results per analysis version
  std::int64_t open_jobs = 0;                    ///< pending or running
  std::vector<JobSeries> series;                 ///< read_series
  std::vector<PlacementRecord> targets;          ///< read_targets
};

/// The campaign (OPTIONS.campaign, else the database's only one), its analysis and its
/// current jobs. Throws std::invalid_argument when there is no such campaign, none or several
/// without OPTIONS.campaign; StoreError on database errors.
ReportData read_report_data(const Store& store, const ReportOptions& options);

/// The time series of OPTIONS.series_jobs (std::invalid_argument for a job not in the
/// campaign), else per (P, N) state the done run whose I is nearest the paper's I ~ 5e-3 (2e-2
/// in the standard convention), at most OPTIONS.max_series of them, in (P, N) order. A job
/// whose id is not a plain file name, or without samples, is noted in WARNINGS; the first is
/// left out.
std::vector<JobSeries> read_series(const Store& store, const ReportData& data,
                                   const ReportOptions& options,
                                   std::vector<std::string>& warnings);

/// The campaign's I targets and arrest boundaries (the `targets` view), in (kind, P, N,
/// target) order.
std::vector<PlacementRecord> read_targets(const Store& store, const std::string& campaign);

}  // namespace rheo::analysis_detail
