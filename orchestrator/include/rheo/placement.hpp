#pragma once
// Placement: where a state's next runs go when the campaign asks for inertial numbers
// (I_target) or for the arrest boundary instead of (or besides) a mu_ext list.
// Pure: it sees the state's runs (their mu_ext, status and I) and says which jobs to create
// next and how each target stands. The runner asks it again after every result; because the
// answer depends only on the recorded runs, a restarted orchestrator continues the search
// where it stopped without repeating a finished probe. Reference: docs/placement.md.
#include <optional>
#include <string>
#include <vector>

#include "rheo/campaign.hpp"
#include "rheo/job_status.hpp"
#include "rheo/placement_role.hpp"

namespace rheo {

/// One run of a state as placement sees it.
struct PlacementRun {
  std::string job_id;
  double mu_ext = 0;
  int realization = 0;
  JobStatus status = JobStatus::pending;
  std::optional<double> I, I_err;  ///< in the state's I_target convention, when it has a result
  std::string reason;              ///< of a failed or unusable run
  PlacementRole role = PlacementRole::grid;
  double target = 0;  ///< the I target it was made for (probe, realization); 0 otherwise
};

/// How one target (or the arrest boundary) of a state stands.
struct PlacementOutcome {
  bool arrest_boundary = false;  ///< false: an I target
  double target = 0;             ///< I* of an I target; 0 for the arrest boundary
  PlacementStatus status = PlacementStatus::searching;
  std::optional<double> mu_ext;  ///< found mu_ext; for the boundary the bracket's midpoint
  /// Mean I and its error over the done realizations at mu_ext (the decision to stop used
  /// the first of them, the probe, alone).
  std::optional<double> I, I_err;
  std::optional<double> lo, hi;  ///< bracket on mu_ext (arrested/below target, above target)
  int probes = 0;                ///< finished probes of this target
  std::string reason;            ///< what it waits for, or why it cannot be reached
};

/// A job placement wants created.
struct PlacementRequest {
  double mu_ext = 0;
  int realization = 0;
  PlacementRole role = PlacementRole::probe;
  double target = 0;
};

struct StatePlacement {
  std::vector<PlacementOutcome> outcomes;  ///< one per I target, then the boundary if asked
  /// Jobs to create now, or existing jobs to link to one more target (a probe two targets
  /// share); each (mu_ext, realization, role, target) once.
  std::vector<PlacementRequest> requests;
};

/// A target bracketed by an arrested mu_ext and a flowing one (I above the target) at most
/// this far apart lies below the smallest I that flows: it is unreachable.
inline constexpr double kArrestGap = 0.002;
/// Probes are placed on this grid of mu_ext (so that job identities stay short and readable).
inline constexpr double kMuExtResolution = 1e-4;
/// Largest mu_ext a probe may use; a target not reached below it is unreachable.
inline constexpr double kMaxProbeMuExt = 2.0;

/// A number as placement's messages print it (4 significant digits).
std::string placement_number(double value);

/// First guess of mu_ext for inertial number I when a state has no run yet:
/// mu_ext = 0.1 + 0.4 I^0.45 (mu(I) of frictionless spheres, roughly).
double initial_mu_ext_guess(double I);

/// Initial guess of the arrest boundary of N particles: Peyneau and Roux's finite-size fit
/// mu_c(N) = 0.091 + 2.87 N^-1/2, quoted by the paper.
double peyneau_roux_mu_c(double N);

/// Decides the next jobs of STATE (REALIZATIONS per reached target) from its RUNS (every run of
/// the state in the campaign, any role; a job listed twice for two targets is one run).
StatePlacement place_state(const CampaignState& state, int realizations,
                           const std::vector<PlacementRun>& runs);

/// Expected number of runs placement makes for STATE (for `plan`): per I target 3 probes
/// (docs/benchmarks.md measures the real number) and REALIZATIONS-1 further realizations; for
/// the boundary, bisection from a bracket of width 0.2 down to its tolerance, each probe
/// search.realizations runs.
int expected_placement_runs(const CampaignState& state, int realizations);

}  // namespace rheo
