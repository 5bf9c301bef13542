#pragma once
// Steady-state estimators of a sheared packing (docs/physics.md, "Steady-state estimators").
//
// Headline values are a ratio of means: every flow observable (shear rate, I, mu, N1/P, N0/P,
// beta, tau, N1, N0, tr(D)/g) is its formula applied to the time-averaged velocity gradient
// L_bar = sum_k (h_k - h_{k-1}) h_mid^-1 / T over consecutive unwrapped cells and to the
// time-averaged stress sigma_bar, with the deviatoric D' = D - tr(D)/3 1 in place of D. State
// variables (phi, Z, pressure, ke, box lengths) are time averages; a_c is the anisotropy of the
// time-averaged fabric tensor. Per-sample formulas stay in series.csv, never in the headline.
//
// Standard errors: a jackknife over B contiguous blocks (16 <= B <= 32, even) of the sums,
// leaving one block out of sum L dt, sum dt, sum sigma dt, ... and recomputing the value. The
// block length is at least block_tau x the largest integrated correlation time of the key
// observables, each from Flyvbjerg-Petersen blocking of its linearised series
// u_k = grad f . (y_k - y_bar) (a central directional difference of f).
//
// Fluctuations (the paper's Delta, a population variance over the steady samples):
//   pressure, phi, Z, ke, lx, ly, lz, D_trace: per-sample values;
//   a_c: per-sample anisotropy of the per-sample fabric;
//   tau, N1, N0: each stress sample projected on the FIXED mean-flow tensors (D_bar', W_bar):
//     tau_k = sigma_k : D' / g, N1_k = sigma_k : (D'W - WD') / (2 gdot^2),
//     N0_k = -3/(2 gdot^2) sigma_k : dev(D'^2) (their mean is the headline value);
//   mu, N1_P, N0_P: those projections over the mean pressure;
//   shear_rate: g_k = 2 D_k : D' / g over one sample interval (the window, in time units, is
//     EstimatorResult::shear_rate_window); gdot_paper = g_k / 2; I, I_paper from g_k at P_bar;
//   beta, trD_g: the variance of the linearised series.
// Pure logic, no I/O. Memory is O(bins), independent of the series length.
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "rheo/job_spec.hpp"
#include "rheo/observables.hpp"

namespace rheo {

/// One sample of a run as the estimators need it.
struct FlowSample {
  double time = 0;
  Cell cell;                       ///< box as LAMMPS had it (flips are undone here)
  Mat3 sigma{};                    ///< Cauchy stress, tension positive
  double phi = 0, Z = 0, ke = 0;   ///< volume fraction, coordination, kinetic energy/particle
  std::array<double, 6> fabric{};  ///< fabric tensor xx yy zz xy xz yz
};

/// Visits the samples of the steady window in time order. The estimator calls it twice; both
/// calls must visit the same samples.
using FlowSampleSource = std::function<void(const std::function<void(const FlowSample&)>&)>;

struct EstimatorSettings {
  double mean_diameter = 1.0;
  double rho_p = 1.91;
  int min_blocks = 16;   ///< fewer decorrelated blocks than this: not decorrelated
  int max_blocks = 32;   ///< at most this many jackknife blocks
  double block_tau = 3;  ///< a block spans at least this many integrated correlation times
  /// Observables whose correlation times set the block length and must be decorrelated: those
  /// with precision targets (estimator_settings); empty means kKeyObservables.
  std::vector<std::string> gating;
};

/// The settings a run's precision targets imply.
EstimatorSettings estimator_settings(const PrecisionTargets& targets, double mean_diameter,
                                     double rho_p);

/// One observable's steady-state statistics.
struct Estimate {
  double value = 0;      ///< headline value (NaN if undefined, e.g. mu of an arrested run)
  double err = 0;        ///< jackknife standard error
  double var = 0;        ///< fluctuation Delta (population variance; see the header comment)
  std::int64_t n = 0;    ///< sample intervals in the window
  double n_eff = 0;      ///< effective independent samples: var(u) / err^2 of the linearised u
  double tau_int = 0;    ///< integrated correlation time of u, in samples (FP blocking)
  bool plateau = false;  ///< the blocking errors of u reached a plateau
};

/// Estimates of a window, and of its two halves (for the stationarity check).
struct EstimatorResult {
  std::map<std::string, Estimate> estimates;  ///< by observable name (kStatObservables)
  std::map<std::string, Estimate> first_half, second_half;  ///< value and err only
  std::int64_t intervals = 0;                               ///< sample intervals in the window
  int blocks = 0;                                           ///< jackknife blocks used
  double block_samples = 0;                                 ///< mean samples per block
  double tau_int_max = 0;          ///< largest tau_int of the gating observables
  double decorrelated_blocks = 0;  ///< intervals / (block_tau x tau_int_max)
  int required_blocks = 16;        ///< EstimatorSettings::min_blocks
  bool key_plateaus = false;     ///< every gating observable's blocking met the optimal-block rule
  std::string gating;            ///< the gating observables, comma-separated
  bool decorrelated = false;     ///< blocks >= min_blocks, each >= block_tau x tau_int_max, and
                                 ///< every gating observable's blocking reached a plateau
  double shear_rate_window = 0;  ///< time of one sample interval (the shear-rate Delta window)
  double duration = 0;           ///< time spanned by the window
  double strain = 0;             ///< g_bar x duration: engineering strain of the mean flow
  Mat3 mean_L{};                 ///< L_bar
  Mat3 mean_sigma{};             ///< sigma_bar
};

/// Observables whose correlation times set the block length when no precision target names any.
inline constexpr std::array<const char*, 3> kKeyObservables{"I", "mu", "phi"};

/// The estimators over the samples SOURCE visits (>= 3 samples for any estimate; with fewer
/// every value is NaN and intervals says how many there were).
EstimatorResult estimate_steady_window(const FlowSampleSource& source,
                                       const EstimatorSettings& settings);

/// Headline values of a set of time-averaged quantities (exposed for tests): L_bar and
/// sigma_bar give the flow observables, the rest are passed through.
struct MeanState {
  Mat3 L{};
  Mat3 sigma{};
  double phi = 0, Z = 0, ke = 0, lx = 0, ly = 0, lz = 0;
  std::array<double, 6> fabric{};
};
std::map<std::string, double> headline_values(const MeanState& mean, double mean_diameter,
                                              double rho_p);

struct PrecisionVerdict {
  bool targets_met = false;    ///< every target met, blocks decorrelated
  bool stationary = false;     ///< tr(D)/g and the halves agree within stationarity_z errors
  std::string unmet;           ///< what is missing, human text ("" when targets_met)
  std::string not_stationary;  ///< why the window is not stationary ("" when stationary)
};

/// Whether RESULT meets TARGETS and is stationary.
PrecisionVerdict judge_precision(const EstimatorResult& result, const PrecisionTargets& targets);

}  // namespace rheo
