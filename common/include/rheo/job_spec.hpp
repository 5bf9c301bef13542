#pragma once
// The job specification: everything one worker run needs, written by the orchestrator as
// JOB.json into the job directory and read by rheosweep-worker. Schema: schemas/job.schema.json.
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace rheo {

/// Physical protocol of the paper (LAMMPS units lj). Defaults are the paper's values.
struct ProtocolParams {
  double d_min = 0.9;          ///< smallest diameter (uniform distribution)
  double d_max = 1.1;          ///< largest diameter
  double rho_p = 1.91;         ///< particle density
  double k_n = 1.0;            ///< normal spring constant
  double gamma_n = 0.5;        ///< normal damping (1/time, gran/hooke convention)
  double dt = 0.02;            ///< time step
  double Pdamp = 0.2256;       ///< barostat damping time
  double drag = 0.05;          ///< barostat drag factor
  double phi_0 = 0.05;         ///< initial volume fraction
  double ptemp = 1.0;          ///< barostat ptemp (sets the barostat mass)
  double neighbor_skin = 0.2;  ///< neighbor list skin
  bool operator==(const ProtocolParams&) const = default;
};

/// Steady-state criteria used by the worker to decide its own run length.
struct SteadyCriteria {
  double steady_to_transient = 1.0;  ///< steady part must be >= this x transient length
  double plateau_tolerance = 0.2;    ///< relative spread allowed among plateau block errors
  int plateau_levels = 3;            ///< consecutive blocking levels that must agree
  int min_steady_samples = 256;      ///< fewest steady samples before convergence is judged
  bool operator==(const SteadyCriteria&) const = default;
};

/// Precision targets that decide a run's length (docs/campaigns.md, `run.precision`): the
/// worker stops once every target is met with enough decorrelated blocks and the steady window
/// is stationary. A target of 0 is off.
struct PrecisionTargets {
  double mu_rel_err = 0.01;   ///< relative standard error of mu
  double phi_err = 5e-4;      ///< standard error of phi
  double I_rel_err = 0;       ///< relative standard error of I (off by default)
  double stationarity_z = 3;  ///< |tr(D)/g| and half-to-half differences within z errors
  int min_blocks = 16;        ///< decorrelated jackknife blocks needed
  double block_tau = 3;       ///< a block spans at least this many correlation times
  bool operator==(const PrecisionTargets&) const = default;
};

/// When an isotropic (jamming) run counts as jammed (docs/physics.md, "Jamming reference"): for
/// `hold_time` time units on end, the kinetic pressure (2/3) (N/V) ke is below `ke_ratio` x P,
/// the box's dimensionless strain rate sqrt(2 D:D) dbar sqrt(rho_p/P) (D with its trace) is
/// below `rate`, and the measured pressure is within a relative `pressure_tol` of P.
struct JammingCriteria {
  double ke_ratio = 1e-8;
  double rate = 1e-4;
  double pressure_tol = 1e-4;
  double hold_time = 200.0;
  bool operator==(const JammingCriteria&) const = default;
};

/// Run control: sampling, length, classification thresholds, checkpoints.
struct RunParams {
  std::int64_t sample_interval = 100;         ///< steps between samples
  std::int64_t min_steps = 10000;             ///< never stop (converged) before this
  std::int64_t max_steps = 1000000;           ///< hard upper bound; stop unconverged
  std::int64_t checkpoint_interval = 100000;  ///< steps between restart files (0: only on signal)
  double arrest_shear_rate = 1e-9;            ///< engineering shear rate below which flow arrested
  double arrest_min_phi = 0.5;                ///< arrest is judged only once the packing is dense
  double arrest_window_time = 200.0;  ///< arrest certain after this long (time units) below rate
  double beta_threshold = 0.95;       ///< steady |beta| below this: non_simple_shear
  double min_box_height = 3.0;        ///< box guard: smallest height in mean diameters
  double progress_interval_s = 1.0;   ///< seconds between progress events (at most)
  SteadyCriteria steady;
  PrecisionTargets precision;
  JammingCriteria jamming;  ///< isotropic jobs only
  bool operator==(const RunParams&) const = default;
};

/// What a job simulates. shear: stress-controlled simple shear at mu_ext (the default);
/// isotropic: the same preparation and barostat with sigma_xx = sigma_yy = sigma_zz = P and no
/// shear stress or tilt imposed, run until jammed (the jamming reference Z_J(P, N)).
enum class JobKind { shear, isotropic };
std::string to_string(JobKind kind);
/// "shear" or "isotropic"; throws SpecError otherwise (POINTER names the field).
JobKind job_kind_from_string(const std::string& name, const std::string& pointer);

struct JobSpec {
  std::string job_id;  ///< identity hash (hex), set by the orchestrator
  JobKind kind = JobKind::shear;
  std::int64_t N = 0;      ///< number of particles, >= 2
  double P = 0.0;          ///< applied pressure, > 0
  double mu_ext = 0.0;     ///< applied shear stress ratio tau_ext / P_ext, >= 0
  std::uint32_t seed = 1;  ///< RNG seed (1 .. 2^31-1, LAMMPS-compatible)
  int mpi_ranks = 1;       ///< MPI ranks the job wants (1: serial)
  ProtocolParams protocol;
  RunParams run;
  std::filesystem::path job_dir;  ///< where every file of this run goes
};

/// A specification error. what() reads "SOURCE: POINTER: MESSAGE" (empty parts left out).
/// `pointer` is the JSON pointer of the offending field ("" = the whole document).
class SpecError : public std::runtime_error {
 public:
  SpecError(std::string pointer, std::string message, const std::string& source = "")
      : std::runtime_error(format(source, pointer, message)),
        pointer_(std::move(pointer)),
        message_(std::move(message)) {}
  const std::string& pointer() const { return pointer_; }
  const std::string& message() const { return message_; }

 private:
  static std::string format(const std::string& source, const std::string& pointer,
                            const std::string& message) {
    std::string out;
    if (!source.empty()) out += source + ": ";
    if (!pointer.empty()) out += pointer + ": ";
    return out + message;
  }
  std::string pointer_;
  std::string message_;
};

inline std::string to_string(JobKind kind) {
  return kind == JobKind::isotropic ? "isotropic" : "shear";
}

inline JobKind job_kind_from_string(const std::string& name, const std::string& pointer) {
  if (name == "shear") return JobKind::shear;
  if (name == "isotropic") return JobKind::isotropic;
  throw SpecError(pointer, "expected \"shear\" or \"isotropic\", found \"" + name + "\"");
}

/// Parses and checks a job document (schema + semantic checks: N >= 2, P > 0, mu_ext >= 0
/// (0 for an isotropic job),
/// d_min <= d_max, min_steps <= max_steps, ...). Missing optional fields take the defaults above.
/// Throws SpecError naming the field. Does not touch the filesystem.
JobSpec job_spec_from_json(const nlohmann::json& doc);

/// Reads and parses FILE; errors are prefixed with the file name.
JobSpec load_job_spec(const std::filesystem::path& file);

/// Full document, every field explicit (so a JOB.json is self-describing and repeatable).
nlohmann::json to_json(const JobSpec& spec);
nlohmann::json to_json(const ProtocolParams& p);
nlohmann::json to_json(const RunParams& r);
nlohmann::json to_json(const PrecisionTargets& p);
nlohmann::json to_json(const JammingCriteria& j);
ProtocolParams protocol_from_json(const nlohmann::json& doc, const std::string& pointer);
RunParams run_from_json(const nlohmann::json& doc, const std::string& pointer);

}  // namespace rheo
