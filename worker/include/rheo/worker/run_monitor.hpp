#pragma once
// The worker's run-length and classification logic, free of LAMMPS: it watches every sample
// (arrest, box guard, numeric failure), keeps fixed-memory coarse series of mu, phi and I for
// transient detection, and at decision points re-scans series.csv from the transient end with
// streaming block averaging to judge whether the blocking errors have reached a plateau.
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "rheo/job_spec.hpp"
#include "rheo/steady_state.hpp"
#include "rheo/worker/sample.hpp"

namespace rheo::worker {

/// Observables whose blocking errors must plateau (and whose transients are detected).
inline constexpr std::array<std::string_view, 3> kConvergenceObservables{"mu", "phi", "I"};

enum class StopReason { none, arrested, box_guard, numeric };

struct SampleVerdict {
  StopReason stop = StopReason::none;
  std::string reason;  ///< human text when stop != none
};

/// Statistics over the steady part of series.csv.
struct SteadyAnalysis {
  std::int64_t first_row = 0;                ///< first steady sample (row index)
  std::int64_t rows = 0;                     ///< steady samples analysed
  std::map<std::string, SteadyStats> stats;  ///< by observable name
  double mean_abs_beta = 0;                  ///< mean of |beta| over the steady part (NaN if none)
  /// Observables of the mean flow over the whole steady part: L from the unwrapped cells at its
  /// first and last sample, sigma the mean Cauchy stress. Sample-to-sample box noise (barostat
  /// oscillations, small N) makes per-sample beta and mu noisy and |beta| biased below 1; the
  /// mean flow is what the run's deformation actually was. NaN with fewer than 2 samples.
  FlowObservables mean_flow{};
  double mean_flow_shear_rate = 0;  ///< engineering shear rate g of the mean flow
  bool plateaus_reached = false;    ///< all kConvergenceObservables have a plateau
};

/// Scans FILE from FIRST_ROW and computes SteadyStats for every name in NAMES (streaming,
/// O(log n) memory per observable), the mean |beta| and the mean-flow observables (MEAN_DIAMETER
/// and RHO_P enter its inertial number).
SteadyAnalysis analyse_steady_part(const std::filesystem::path& file, std::int64_t first_row,
                                   const std::vector<std::string>& names,
                                   const SteadyCriteria& criteria, double mean_diameter,
                                   double rho_p);

class RunMonitor {
 public:
  RunMonitor(const RunParams& params, double mean_diameter);

  /// Feeds one sample (in order). Returns whether the run must stop now and why.
  SampleVerdict observe(const SeriesRow& row);

  /// First steady sample from MSER on the coarse series of mu, phi and I (the latest of the
  /// three), or nullopt while any of them is still drifting or too short.
  std::optional<std::int64_t> transient_end() const;

  std::int64_t samples() const { return samples_; }

  /// Whether STEP is a decision point: at or after min_steps and the run has grown by about
  /// 10% since the previous decision. Advances the next decision point when true.
  bool decision_due(std::int64_t step);

  /// The convergence test of a decision point on FILE (series.csv) with ROWS rows: the transient
  /// has ended, the steady part is >= steady_to_transient x transient and >= min_steady_samples,
  /// and the blocking errors of mu, phi and I have plateaued.
  bool converged(const std::filesystem::path& file) const;

  nlohmann::json to_json() const;
  void restore(const nlohmann::json& j);

 private:
  RunParams params_;
  double mean_diameter_;
  std::int64_t samples_ = 0;
  std::vector<CoarseSeries> coarse_;  ///< one per kConvergenceObservables entry
  std::optional<double> slow_since_;  ///< time since which the shear rate is below threshold
  std::int64_t next_decision_step_ = 0;
};

}  // namespace rheo::worker
