#pragma once
// A finished run's analysis, shared by the worker (at its end) and by `rheosweep reanalyze`
// (from the stored series): transient end, steady-window estimators, precision verdict and the
// run's classification. Pure logic: the caller supplies the series through a scan function.
#include <array>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rheo/disturbance.hpp"
#include "rheo/job_spec.hpp"
#include "rheo/result_event.hpp"
#include "rheo/series_format.hpp"
#include "rheo/steady_estimator.hpp"
#include "rheo/steady_state.hpp"

namespace rheo {

/// Version of the analysis that produced a result (results.analysis_version). 1: per-sample
/// means (before the estimators of docs/physics.md); 2: ratio-of-means estimators.
inline constexpr int kAnalysisVersion = 2;

/// One series.csv row, in kSeriesColumns order.
using SeriesValues = std::array<double, kSeriesColumns.size()>;

/// Index of NAME in kSeriesColumns (kSeriesColumns.size() if absent).
constexpr std::size_t series_index(std::string_view name) {
  for (std::size_t i = 0; i < kSeriesColumns.size(); ++i) {
    if (kSeriesColumns[i] == name) return i;
  }
  return kSeriesColumns.size();
}

/// The estimator's view of a series row.
FlowSample flow_sample_of(const SeriesValues& row);

/// Observables whose coarse series locate the end of the transient (MSER on each; the latest).
inline constexpr std::array<std::string_view, 3> kTransientObservables{"mu", "phi", "I"};

/// The first steady sample from the coarse series of kTransientObservables (in that order):
/// the latest MSER truncation point, or nullopt while any is still drifting or too short.
std::optional<std::int64_t> transient_end(const std::vector<CoarseSeries>& coarse);

/// Why the worker stopped its run.
enum class StopCause { converged, max_steps, arrested, box_guard };
std::string_view to_string(StopCause cause);
std::optional<StopCause> stop_cause_from_string(std::string_view name);

/// Calls VISIT for each row of the series from FIRST_ROW on, in order (may be called repeatedly).
using SeriesScan =
    std::function<void(std::int64_t first_row, const std::function<void(const SeriesValues&)>&)>;

struct RunAnalysis {
  std::string status;  ///< done, arrested, non_simple_shear, box_guard, not_steady
  std::string reason;
  bool converged = false;  ///< steady (done or non_simple_shear) and the precision targets met
  bool transient_found = false;  ///< MSER found the end of the transient
  std::int64_t first_steady_row = 0;
  std::int64_t rows = 0;
  StopCause stop = StopCause::max_steps;
  std::string stop_reason;     ///< the worker's reason for stopping (arrest, box guard)
  EstimatorResult window;      ///< estimators over the steady window
  PrecisionVerdict precision;  ///< of the window
  double run_strain = 0;       ///< engineering strain of the mean flow over the whole run
  std::vector<Disturbance> disturbances;    ///< of the whole run (rheo/disturbance.hpp)
  std::int64_t disturbances_in_window = 0;  ///< of them, in the steady window
  double mean_diameter = 0, rho_p = 0;
};

/// The analysis of a run whose series SCAN visits (ROWS rows). STOP and STOP_REASON are the
/// worker's (arrest and box-guard reasons are kept). TRANSIENT is the first steady row when
/// known. Classification:
///   arrested -> arrested; box_guard -> box_guard with the statistics of the steady part before
///   the trip (reason says so); otherwise not_steady when no transient end was found or the
///   window is not stationary, or a disturbance (rheo/disturbance.hpp) lies in the steady
///   window (the reason names them); then non_simple_shear when the threshold exceeds |beta| by
///   more than beta's standard error; else done. converged: done or non_simple_shear with every
///   precision target met (a max_steps run can meet them at its end).
/// Without a transient end, the second half of the series stands in for the steady window.
/// Disturbances are found over the whole series and reported in every classification.
RunAnalysis analyse_run(StopCause stop, const std::string& stop_reason,
                        std::optional<std::int64_t> transient, std::int64_t rows,
                        const SeriesScan& scan, const RunParams& run, double mean_diameter,
                        double rho_p);

/// ANALYSIS as a result event (rheo/result_event.hpp): classification, reason, converged,
/// stop, the analysis fields and stats; NaN becomes nullopt. The caller sets the run's own
/// fields (job_id, steps, time, wall_s, series_file).
ResultEvent result_of(const RunAnalysis& analysis, std::int64_t sample_interval);

/// The disturbances of the series SCAN visits (all rows).
std::vector<Disturbance> find_disturbances(const SeriesScan& scan, double mean_diameter);

}  // namespace rheo
