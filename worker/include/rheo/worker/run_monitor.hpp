#pragma once
// The worker's run-length logic, free of LAMMPS: it watches every sample (arrest, box guard,
// numeric failure), keeps fixed-memory coarse series of mu, phi and I for transient detection,
// and at decision points re-scans series.csv from the transient end with the steady-state
// estimators (rheo/steady_estimator.hpp) to judge whether the precision targets are met.
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "rheo/job_spec.hpp"
#include "rheo/run_analysis.hpp"
#include "rheo/steady_state.hpp"
#include "rheo/worker/sample.hpp"

namespace rheo::worker {

enum class StopReason { none, arrested, box_guard, numeric };

struct SampleVerdict {
  StopReason stop = StopReason::none;
  std::string reason;  ///< human text when stop != none
};

/// The steady-window verdict of a decision point.
struct DecisionCheck {
  bool converged = false;  ///< targets met, stationary, steady part long enough
  std::string why_not;     ///< human text when not converged
};

class RunMonitor {
 public:
  RunMonitor(const RunParams& params, double mean_diameter);

  /// Feeds one sample (in order). Returns whether the run must stop now and why.
  SampleVerdict observe(const SeriesRow& row);

  /// First steady sample from MSER on the coarse series of mu, phi and I (the latest of the
  /// three), or nullopt while any of them is still drifting or too short.
  std::optional<std::int64_t> transient_end() const { return rheo::transient_end(coarse_); }

  std::int64_t samples() const { return samples_; }

  /// Whether STEP is a decision point: at or after min_steps and the run has grown by about
  /// 10% since the previous decision. Advances the next decision point when true.
  bool decision_due(std::int64_t step);

  /// The convergence test of a decision point on FILE (series.csv): the transient has ended,
  /// the steady part is >= steady_to_transient x transient and >= min_steady_samples, the
  /// precision targets are met with enough decorrelated blocks, and the window is stationary.
  DecisionCheck check(const std::filesystem::path& file, double rho_p) const;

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
