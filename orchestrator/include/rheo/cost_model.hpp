#pragma once
// The cost model behind `plan --db` and `status`: what the rest of a campaign will cost, from
// this machine's speed and the steps the campaign's own finished runs needed, not from
// max_steps alone (docs/placement.md, "Cost model").
//
// - Speed: particle-steps per core-second = sum(N x steps) / sum(wall_s x ranks) over the
//   finished runs; kParticleStepsPerCoreSecond when there is none.
// - Steps of a run that has not finished: the steps finished runs needed, by P and I. Its I is
//   interpolated on the finished runs of its state (linear in I^0.45 against mu_ext), or from
//   the initial guess mu_ext = 0.1 + 0.4 I_paper^0.45 when the state has none; then
//   ln(steps) is fitted linearly in ln(I) over the done runs at its P. When its P has fewer
//   than two distinct I: ln(steps) linear in ln(I) and ln(P) over the done runs when they
//   span two pressures or more; else the strain the runs needed is fitted (ln(strain) linear
//   in ln(I)) and turned into steps at its P: steps = strain K / (I sqrt(P)), K the median of
//   steps I sqrt(P) / strain over the finished runs (time scales grow as P^-1/2, so steps do
//   not carry over between pressures and strains do, at the least). A mu_ext at or below the
//   state's largest arrested mu_ext costs the median steps of the arrested runs. Always within
//   [min_steps, max_steps]; max_steps when nothing has finished.
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rheo/campaign.hpp"
#include "rheo/store.hpp"

namespace rheo {

class CostModel {
 public:
  explicit CostModel(std::vector<CostSample> finished);

  double particle_steps_per_core_second() const { return speed_; }
  /// Runs the speed was calibrated on (0: the built-in default).
  std::size_t calibration_runs() const { return calibration_runs_; }
  std::size_t finished_runs() const { return finished_.size(); }

  /// Expected I (standard convention) at MU_EXT in state (P, N); nullopt when it arrests.
  std::optional<double> expected_I(double P, std::int64_t N, double mu_ext) const;
  /// Expected steps of a run at (P, N, MU_EXT), within [MIN_STEPS, MAX_STEPS].
  double expected_steps(double P, std::int64_t N, double mu_ext, std::int64_t min_steps,
                        std::int64_t max_steps) const;
  /// Expected steps of a flowing run at inertial number I (standard) and pressure P.
  double expected_steps_at_I(double P, double I, std::int64_t min_steps,
                             std::int64_t max_steps) const;

 private:
  /// ln(steps) = first + second ln(I).
  using LineFit = std::pair<double, double>;
  /// The done runs at one pressure, in ln(I), ln(steps).
  struct AtPressure {
    std::optional<LineFit> fit;
    double first_ln_steps = 0;  ///< of the first such run
  };
  /// The finished runs of one (P, N) state, for expected_I.
  struct OfState {
    std::vector<std::pair<double, double>> flowing;  ///< (mu_ext, I^0.45), sorted
    double largest_arrested = -1;
  };

  std::vector<CostSample> finished_;
  double speed_;
  std::size_t calibration_runs_ = 0;
  // Fitted once from finished_ (a status at 10^4 finished runs and 10^4 points would refit
  // them 10^4 times): the calls below only evaluate them.
  std::map<double, AtPressure> by_pressure_;
  std::map<std::pair<double, std::int64_t>, OfState> by_state_;
  std::optional<std::array<double, 3>> in_I_and_P_fit_;
  std::optional<LineFit> strain_fit_;
  std::optional<double> first_ln_strain_;
  std::optional<double> median_steps_per_strain_unit_;
  std::optional<LineFit> all_fit_;
  std::optional<double> first_ln_steps_;
  std::optional<double> median_arrested_steps_;
};

/// What is left of a campaign.
struct CostEstimate {
  std::size_t jobs = 0;                 ///< runnable jobs (pending or running)
  double placement_runs = 0;            ///< runs placement is expected to add
  double particle_steps = 0;            ///< of both
  double core_seconds = 0;              ///< particle_steps x ranks / speed
  double upper_bound_core_seconds = 0;  ///< the same at max_steps for every run
};

/// JOBS alike jobs still to run, as the cost model sees them.
struct RemainingJob {
  double P = 0;
  std::int64_t N = 0;
  double mu_ext = 0;
  std::int64_t min_steps = 0, max_steps = 0;
  std::int64_t jobs = 1;
};
/// The job of a campaign (its typed spec).
RemainingJob remaining_job(const PlannedJob& job);
/// The jobs of a runnable point (the defaults where the spec has no step range).
RemainingJob remaining_job(const RunnablePoint& point);

/// Remaining cost of CAMPAIGN: RUNNABLE jobs, and for each I target or boundary that is still
/// searching (PLACEMENTS; none recorded means not started), the runs expected_placement_runs
/// counts less the probes already made.
CostEstimate estimate_remaining(const Campaign& campaign, const CostModel& model,
                                const std::vector<RemainingJob>& runnable,
                                const std::vector<PlacementRecord>& placements);

/// "3.2 core-hours" / "41 core-minutes".
std::string format_core_time(double core_seconds);

}  // namespace rheo
