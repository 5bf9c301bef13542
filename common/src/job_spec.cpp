#include "rheo/job_spec.hpp"

#include <fstream>
#include <sstream>

#include "rheo/json_schema.hpp"

namespace rheo::embedded {
extern const char* const job_schema;
}

namespace rheo {
namespace {

template <typename T>
void take(const nlohmann::json& obj, const char* key, T& out) {
  if (auto it = obj.find(key); it != obj.end()) out = it->get<T>();
}

void check_schema(const nlohmann::json& doc) {
  auto issues = validate_against_schema(doc, embedded::job_schema);
  if (!issues.empty()) throw SpecError(issues.front().pointer, issues.front().message);
}

}  // namespace

ProtocolParams protocol_from_json(const nlohmann::json& doc, const std::string& pointer) {
  ProtocolParams p;
  if (!doc.is_object())
    throw SpecError(pointer, "expected an object, found " + json_type_name(doc));
  take(doc, "d_min", p.d_min);
  take(doc, "d_max", p.d_max);
  take(doc, "rho_p", p.rho_p);
  take(doc, "k_n", p.k_n);
  take(doc, "gamma_n", p.gamma_n);
  take(doc, "dt", p.dt);
  take(doc, "Pdamp", p.Pdamp);
  take(doc, "drag", p.drag);
  take(doc, "phi_0", p.phi_0);
  take(doc, "ptemp", p.ptemp);
  take(doc, "neighbor_skin", p.neighbor_skin);
  if (p.d_min > p.d_max) {
    throw SpecError(pointer + "/d_min", "must be <= d_max (" + std::to_string(p.d_max) +
                                            "), found " + std::to_string(p.d_min));
  }
  return p;
}

RunParams run_from_json(const nlohmann::json& doc, const std::string& pointer) {
  RunParams r;
  if (!doc.is_object())
    throw SpecError(pointer, "expected an object, found " + json_type_name(doc));
  take(doc, "sample_interval", r.sample_interval);
  take(doc, "min_steps", r.min_steps);
  take(doc, "max_steps", r.max_steps);
  take(doc, "checkpoint_interval", r.checkpoint_interval);
  take(doc, "arrest_shear_rate", r.arrest_shear_rate);
  take(doc, "arrest_min_phi", r.arrest_min_phi);
  take(doc, "arrest_window_time", r.arrest_window_time);
  take(doc, "beta_threshold", r.beta_threshold);
  take(doc, "min_box_height", r.min_box_height);
  take(doc, "progress_interval_s", r.progress_interval_s);
  if (auto it = doc.find("steady"); it != doc.end()) {
    take(*it, "steady_to_transient", r.steady.steady_to_transient);
    take(*it, "plateau_tolerance", r.steady.plateau_tolerance);
    take(*it, "plateau_levels", r.steady.plateau_levels);
    take(*it, "min_steady_samples", r.steady.min_steady_samples);
  }
  if (auto it = doc.find("precision"); it != doc.end()) {
    take(*it, "mu_rel_err", r.precision.mu_rel_err);
    take(*it, "phi_err", r.precision.phi_err);
    take(*it, "I_rel_err", r.precision.I_rel_err);
    take(*it, "stationarity_z", r.precision.stationarity_z);
    take(*it, "min_blocks", r.precision.min_blocks);
    take(*it, "block_tau", r.precision.block_tau);
  }
  if (auto it = doc.find("jamming"); it != doc.end()) {
    take(*it, "ke_ratio", r.jamming.ke_ratio);
    take(*it, "rate", r.jamming.rate);
    take(*it, "pressure_tol", r.jamming.pressure_tol);
    take(*it, "hold_time", r.jamming.hold_time);
  }
  if (r.min_steps > r.max_steps) {
    throw SpecError(pointer + "/min_steps", "must be <= max_steps (" + std::to_string(r.max_steps) +
                                                "), found " + std::to_string(r.min_steps));
  }
  // The worker's checkpoints go through LAMMPS's `restart N` command, whose N is an int.
  constexpr std::int64_t kMaxCheckpointedSteps = 2147483647;
  if (r.checkpoint_interval > 0 && r.max_steps > kMaxCheckpointedSteps) {
    throw SpecError(pointer + "/max_steps",
                    "must be <= 2147483647 when checkpoint_interval > 0 (LAMMPS counts the "
                    "steps between restart files in an int), found " +
                        std::to_string(r.max_steps));
  }
  if (r.sample_interval > r.max_steps) {
    throw SpecError(pointer + "/sample_interval", "must be <= max_steps (" +
                                                      std::to_string(r.max_steps) + "), found " +
                                                      std::to_string(r.sample_interval));
  }
  return r;
}

JobSpec job_spec_from_json(const nlohmann::json& doc) {
  check_schema(doc);
  JobSpec s;
  take(doc, "job_id", s.job_id);
  s.N = doc.at("N").get<std::int64_t>();
  s.P = doc.at("P").get<double>();
  s.mu_ext = doc.at("mu_ext").get<double>();
  s.seed = doc.at("seed").get<std::uint32_t>();
  take(doc, "mpi_ranks", s.mpi_ranks);
  if (auto it = doc.find("kind"); it != doc.end())
    s.kind = job_kind_from_string(it->get<std::string>(), "/kind");
  if (s.kind == JobKind::isotropic && s.mu_ext != 0.0) {
    throw SpecError("/mu_ext",
                    "must be 0 for an isotropic job (no shear stress is applied), found " +
                        std::to_string(s.mu_ext));
  }
  s.job_dir = doc.at("job_dir").get<std::string>();
  if (auto it = doc.find("protocol"); it != doc.end())
    s.protocol = protocol_from_json(*it, "/protocol");
  if (auto it = doc.find("run"); it != doc.end()) s.run = run_from_json(*it, "/run");
  return s;
}

JobSpec load_job_spec(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw SpecError("", "cannot open for reading", file.string());
  std::stringstream buffer;
  buffer << in.rdbuf();
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(buffer.str());
  } catch (const nlohmann::json::parse_error& e) {
    throw SpecError("", std::string("not valid JSON: ") + e.what(), file.string());
  }
  try {
    return job_spec_from_json(doc);
  } catch (const SpecError& e) {
    throw SpecError(e.pointer(), e.message(), file.string());
  }
}

nlohmann::json to_json(const ProtocolParams& p) {
  return {{"d_min", p.d_min},
          {"d_max", p.d_max},
          {"rho_p", p.rho_p},
          {"k_n", p.k_n},
          {"gamma_n", p.gamma_n},
          {"dt", p.dt},
          {"Pdamp", p.Pdamp},
          {"drag", p.drag},
          {"phi_0", p.phi_0},
          {"ptemp", p.ptemp},
          {"neighbor_skin", p.neighbor_skin}};
}

nlohmann::json to_json(const PrecisionTargets& p) {
  return {{"mu_rel_err", p.mu_rel_err}, {"phi_err", p.phi_err},
          {"I_rel_err", p.I_rel_err},   {"stationarity_z", p.stationarity_z},
          {"min_blocks", p.min_blocks}, {"block_tau", p.block_tau}};
}

nlohmann::json to_json(const JammingCriteria& j) {
  return {{"ke_ratio", j.ke_ratio},
          {"rate", j.rate},
          {"pressure_tol", j.pressure_tol},
          {"hold_time", j.hold_time}};
}

nlohmann::json to_json(const RunParams& r) {
  return {{"sample_interval", r.sample_interval},
          {"min_steps", r.min_steps},
          {"max_steps", r.max_steps},
          {"checkpoint_interval", r.checkpoint_interval},
          {"arrest_shear_rate", r.arrest_shear_rate},
          {"arrest_min_phi", r.arrest_min_phi},
          {"arrest_window_time", r.arrest_window_time},
          {"beta_threshold", r.beta_threshold},
          {"min_box_height", r.min_box_height},
          {"progress_interval_s", r.progress_interval_s},
          {"steady",
           {{"steady_to_transient", r.steady.steady_to_transient},
            {"plateau_tolerance", r.steady.plateau_tolerance},
            {"plateau_levels", r.steady.plateau_levels},
            {"min_steady_samples", r.steady.min_steady_samples}}},
          {"precision", to_json(r.precision)},
          {"jamming", to_json(r.jamming)}};
}

nlohmann::json to_json(const JobSpec& s) {
  return {{"schema", "rheosweep.job/1"},
          {"job_id", s.job_id},
          {"kind", to_string(s.kind)},
          {"N", s.N},
          {"P", s.P},
          {"mu_ext", s.mu_ext},
          {"seed", s.seed},
          {"mpi_ranks", s.mpi_ranks},
          {"job_dir", s.job_dir.string()},
          {"protocol", to_json(s.protocol)},
          {"run", to_json(s.run)}};
}

}  // namespace rheo
