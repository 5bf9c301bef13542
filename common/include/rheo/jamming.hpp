#pragma once
// The jamming reference (isotropic jobs): when an isotropically compressed packing counts as
// jammed, and the analysis of such a run (Z_J, phi_J and the other state variables over the
// jammed window). Shared by the worker (to stop, and for its result) and by `rheosweep
// reanalyze` (from the stored series). Pure logic; docs/physics.md, "Jamming reference".
#include <array>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "rheo/job_spec.hpp"
#include "rheo/result_event.hpp"
#include "rheo/run_analysis.hpp"

namespace rheo {

/// The three jamming measures of one sample.
struct JammingMeasures {
  double ke_ratio = 0;      ///< kinetic pressure (2/3) (N/V) ke over the target P
  double rate = 0;          ///< sqrt(2 D:D) dbar sqrt(rho_p / P), D with its trace
  double pressure_dev = 0;  ///< |measured pressure / P - 1|
};

/// JammingMeasures of series row ROW of a packing of N particles (mean diameter D, density
/// RHO_P) under target pressure P. The number density comes from the row's phi and box.
JammingMeasures jamming_measures(const SeriesValues& row, std::int64_t N, double P, double d,
                                 double rho_p);

/// Watches the samples of an isotropic run (in order) and says when it has jammed: every
/// criterion of JammingCriteria held for hold_time on end.
class JammingDetector {
 public:
  JammingDetector(const JammingCriteria& criteria, std::int64_t N, double P, double d,
                  double rho_p);

  /// Feeds the next row; true once the packing counts as jammed (stays true).
  bool observe(const SeriesValues& row);
  bool jammed() const { return jammed_; }
  /// Row index (from 0) of the first sample of the current run of samples meeting the
  /// criteria, if the latest sample meets them.
  std::optional<std::int64_t> hold_start() const { return hold_start_; }
  const JammingMeasures& last() const { return last_; }
  std::int64_t rows() const { return rows_; }

  nlohmann::json to_json() const;
  void restore(const nlohmann::json& j);

 private:
  JammingCriteria criteria_;
  std::int64_t N_;
  double P_, d_, rho_p_;
  std::int64_t rows_ = 0;
  std::optional<std::int64_t> hold_start_;
  double hold_start_time_ = 0;
  bool jammed_ = false;
  JammingMeasures last_;
};

/// Observables of the jammed window in a result's stats (the others are null).
inline constexpr std::array<std::string_view, 9> kJammingObservables{
    "Z", "phi", "pressure", "a_c", "ke", "lx", "ly", "lz", "D_trace"};

struct JammingAnalysis {
  std::string status;  ///< done (jammed) or failed (did not jam)
  std::string reason;
  bool jammed = false;
  std::int64_t rows = 0;
  std::int64_t window_start = 0;  ///< first row of the jammed window
  JammingMeasures last;           ///< at the last sample
  /// Per kJammingObservables name: mean, population variance, standard error sqrt(var/n), n.
  struct Stat {
    double mean = 0, var = 0, err = 0;
    std::int64_t n = 0;
  };
  std::map<std::string, Stat, std::less<>> stats;
};

/// Re-runs the detector over the series SCAN visits (ROWS rows) and takes the statistics of the
/// jammed window (the samples for which the criteria held up to the jamming point; the whole
/// last tenth of the run when it did not jam, for diagnosis). a_c is the anisotropy of the
/// window's mean fabric tensor.
JammingAnalysis analyse_jamming(const SeriesScan& scan, std::int64_t rows, const JobSpec& spec,
                                double mean_diameter, double rho_p);

/// ANALYSIS of an isotropic run as a result event (docs/worker-protocol.md): status, reason,
/// converged, stop = "jammed" or "max_steps", analysis_version, the window's counts, stats
/// (values for kJammingObservables, null for the flow observables) and `jamming` (the measures
/// at the last sample, SPEC's criteria); NaN becomes nullopt. The caller sets the run's own
/// fields (job_id, steps, time, wall_s, series_file), as for result_of.
ResultEvent jamming_result_of(const JammingAnalysis& analysis, const JobSpec& spec,
                              double mean_diameter);

}  // namespace rheo
