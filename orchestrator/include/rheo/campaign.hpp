#pragma once
// Campaigns: a JSON file (schemas/campaign.schema.json) expanded into jobs.
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rheo/backend_settings.hpp"
#include "rheo/job_spec.hpp"
#include "rheo/util/json_splice.hpp"

namespace rheo {

/// One problem in a campaign file: where (JSON pointer, or line:column for syntax errors)
/// and what (expected vs found).
struct CampaignIssue {
  std::string where;
  std::string message;
};

/// Thrown by load_campaign; what() lists every issue as "FILE: WHERE: MESSAGE" lines.
class CampaignError : public std::runtime_error {
 public:
  CampaignError(std::string file, std::vector<CampaignIssue> issues);
  const std::string& file() const { return file_; }
  const std::vector<CampaignIssue>& issues() const { return issues_; }

 private:
  std::string file_;
  std::vector<CampaignIssue> issues_;
};

/// One simulation of a campaign. `spec` is complete except for job_dir (set by the runner).
struct PlannedJob {
  std::string job_id;           ///< identity: hash of everything that changes the physics
  std::size_t state_index = 0;  ///< index into Campaign::states
  int realization = 0;          ///< 0 .. realizations-1
  JobSpec spec;                 ///< N, P, mu_ext, seed, protocol, run
  double cost = 0;              ///< expected cost in particle-steps (job_cost), for ordering
};

/// Relative tolerance on I of a target-I state when the campaign gives none.
inline constexpr double kDefaultITolerance = 0.15;
/// Probes one target may use when the campaign gives no max_probes.
inline constexpr int kDefaultMaxProbes = 8;

/// An arrest-boundary search of a state (docs/placement.md): bisection on mu_ext between the
/// largest arrested and the smallest flowing mu_ext, REALIZATIONS runs per probe.
struct ArrestBoundarySearch {
  double tolerance = 0.005;  ///< stop when the bracket is at most this wide (in mu_ext)
  int realizations = 3;
  int max_probes = 20;
};

struct CampaignState {
  double P = 0;
  std::int64_t N = 0;
  std::vector<double> mu_ext;  ///< ascending, no duplicates (may be empty with targets)
  /// Inertial numbers to place mu_ext for (see I_target_paper), ascending.
  std::vector<double> I_target;
  double I_tolerance = kDefaultITolerance;  ///< relative, error of I included
  /// I_target is in the paper's convention (results' I_paper = I/4, the default) or the
  /// standard one (results' I).
  bool I_target_paper = true;
  int max_probes = kDefaultMaxProbes;  ///< per target
  std::optional<ArrestBoundarySearch> arrest_boundary;
  std::string where;        ///< JSON pointer of its definition ("/states/2", "/grid/0")
  int mpi_ranks = 1;        ///< ranks (cores) each of its jobs wants
  int isotropic = 0;        ///< isotropic (jamming reference) jobs at its (P, N)
  ProtocolParams protocol;  ///< effective: defaults < campaign < overrides < grid/state
  RunParams run;            ///< effective, same layering
  RunParams isotropic_run;  ///< of its isotropic jobs: run, then "isotropic": {"run": ...}
};

struct Campaign {
  std::string name;
  std::filesystem::path file;
  std::uint64_t seed = 0;
  int realizations = 1;
  nlohmann::json document;   ///< the campaign as read (after validation)
  nlohmann::json backend;    ///< the `backend` object as written ({} when absent)
  BackendSettings settings;  ///< the same, read and checked (rheo/backend_settings.hpp)
  std::vector<CampaignState> states;
  /// every simulation, in state / mu_ext / realization order; a state's isotropic jobs
  /// (JobKind::isotropic, mu_ext 0) follow its shear jobs
  std::vector<PlannedJob> jobs;
};

/// Most simulations one campaign may expand to (the paper's campaign has 1,728). A larger one
/// is refused before it is expanded ("split it into several campaigns").
inline constexpr std::size_t kMaxCampaignJobs = 100000;

/// Largest campaign file read (16 MiB); a longer file is refused without reading the rest.
inline constexpr std::size_t kMaxCampaignBytes = std::size_t{16} << 20;

/// Reads, validates (schema + semantics) and expands FILE. Throws CampaignError listing every
/// issue found; never returns a partially valid campaign. FILE must be a regular file of at
/// most kMaxCampaignBytes (a directory, FIFO or device is refused before it is read), nested
/// at most kMaxJsonDepth levels.
Campaign load_campaign(const std::filesystem::path& file);

/// Same from an in-memory document; SOURCE names it in errors.
Campaign campaign_from_json(const nlohmann::json& doc, const std::string& source);

/// Same without expanding the jobs (Campaign::jobs stays empty; the validation of the states
/// is the same): for readers of a synced campaign that need its states and settings only, such
/// as `status`, where expanding 10^5 job identities would take most of the time.
Campaign campaign_states_from_json(const nlohmann::json& doc, const std::string& source);

/// Same from the text of a campaign file (syntax errors are reported as line:column).
Campaign campaign_from_text(const std::string& text, const std::string& source);

// --- identity ---------------------------------------------------------------------------

/// The canonical document that identifies a job's physics: N, P, mu_ext, seed, the full
/// protocol and the run parameters that change what is computed or how it is classified
/// (everything in RunParams except checkpoint_interval and progress_interval_s), and the kind
/// when it is not shear (so shear jobs keep the ids they had before kinds). Neither the
/// campaign name, the realization index, mpi_ranks nor job_dir is part of it.
nlohmann::json job_identity(const JobSpec& spec);

/// 16 lowercase hex digits: a 64-bit hash (FNV-1a, then a splitmix64 finaliser) of
/// IDENTITY.dump(). Deterministic across runs, platforms and builds.
std::string job_id_from_identity(const nlohmann::json& identity);

/// job_id_from_identity(job_identity(spec)) for the shear jobs of one state that differ only in
/// mu_ext and seed, without building the document per job: the state's identity is dumped once
/// around those two values. Equal to the slow path for every mu_ext and seed (tested).
class PointIdentity {
 public:
  /// STATE_IDENTITY: job_identity of a spec of the state (any mu_ext and seed).
  explicit PointIdentity(const nlohmann::json& state_identity);
  std::string job_id(double mu_ext, std::uint32_t seed) const;

 private:
  util::JsonSplice identity_;  ///< open at mu_ext and seed
};

/// Seed of realization REALIZATION at (P, N, mu_ext) of a campaign seeded CAMPAIGN_SEED, in
/// 1 .. 2^31-1. SALT is bumped by expansion only when two realizations of one point collide.
std::uint32_t derive_seed(std::uint64_t campaign_seed, double P, std::int64_t N, double mu_ext,
                          int realization, std::uint32_t salt = 0);

/// Whether any state places its runs itself (I_target or arrest_boundary).
bool has_placement(const Campaign& campaign);

/// The job of realization REALIZATION at MU_EXT of state STATE_INDEX, exactly as the expansion
/// would make it for a mu_ext list (same identity, seed and cost): placement (target-I probes,
/// arrest-boundary probes) creates its jobs with this. Throws std::out_of_range for a bad
/// state index and std::invalid_argument for a negative realization or mu_ext.
PlannedJob planned_job(const Campaign& campaign, std::size_t state_index, double mu_ext,
                       int realization);

/// Expected cost of a job in particle-steps: N x max_steps (an upper bound: the worker stops
/// earlier when steady or arrested). Used to run the longest jobs first.
double job_cost(const JobSpec& spec);

/// Particle-steps per core-second of this model on one core (docs/physics.md); turns
/// costs into core-hours in plan_summary.
inline constexpr double kParticleStepsPerCoreSecond = 8e6;

/// What `plan` adds to a campaign without a database: per state its jobs, their cost and the
/// runs placement is expected to make, and the totals. Pure; see docs/campaigns.md.
struct PlanSummary {
  struct State {                      ///< of Campaign::states[i]
    std::size_t jobs = 0;             ///< its jobs in Campaign::jobs
    double cost = 0;                  ///< their job_cost
    int expected_placement_runs = 0;  ///< expected_placement_runs (rheo/placement.hpp)
  };
  std::vector<State> states;          ///< one per Campaign::states, in order
  double total_cost = 0;              ///< of Campaign::jobs
  int expected_placement_runs = 0;    ///< of every state
  double placement_cost = 0;          ///< of those runs at N x max_steps each
  double core_hours_upper_bound = 0;  ///< (total_cost + placement_cost) at the built-in speed
};

PlanSummary summarize_plan(const Campaign& campaign);

/// The `plan --json` document of CAMPAIGN and its SUMMARY: per state (P, N, mu_ext, jobs, cost,
/// run bounds, placement) and totals (states, jobs, cost, core-hour upper bound).
nlohmann::json plan_summary_to_json(const Campaign& campaign, const PlanSummary& summary);

/// plan_summary_to_json(campaign, summarize_plan(campaign)).
nlohmann::json plan_summary(const Campaign& campaign);

}  // namespace rheo
