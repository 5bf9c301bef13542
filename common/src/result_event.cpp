#include "rheo/result_event.hpp"

#include <array>
#include <cmath>

namespace rheo {
namespace {

using nlohmann::json;

constexpr const char* kIsotropicResultKind = "isotropic";
constexpr const char* kShearResultKind = "shear";  ///< also a result without a kind

constexpr std::array<std::pair<Classification, JobStatus>, 6> kStatuses{{
    {Classification::done, JobStatus::done},
    {Classification::arrested, JobStatus::arrested},
    {Classification::non_simple_shear, JobStatus::non_simple_shear},
    {Classification::box_guard, JobStatus::box_guard},
    {Classification::not_steady, JobStatus::not_steady},
    {Classification::failed, JobStatus::failed},
}};

[[noreturn]] void fail(const std::string& pointer, const std::string& what) {
  throw ResultEventError(pointer + ": " + what);
}

/// VALUE as JSON text for a message, cut at 60 characters.
std::string found(const json& value) {
  std::string text = value.dump(-1, ' ', false, json::error_handler_t::replace);
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

[[noreturn]] void fail_found(const std::string& pointer, const std::string& expected,
                             const json& value) {
  fail(pointer, "expected " + expected + ", found " + found(value));
}

/// OBJECT[FIELD] unless absent or null.
const json* field_of(const json& object, const char* field) {
  const auto it = object.find(field);
  return it == object.end() || it->is_null() ? nullptr : &*it;
}

std::optional<double> number(const json& object, const char* field, const std::string& at) {
  const json* v = field_of(object, field);
  if (!v) return std::nullopt;
  if (!v->is_number()) fail_found(at + "/" + field, "a number", *v);
  return v->get<double>();
}

/// An integer; a float of integral value is taken too (fields no check has ever required to
/// be JSON integers: analysis_version, blocks).
std::optional<std::int64_t> integer(const json& object, const char* field, const std::string& at) {
  const json* v = field_of(object, field);
  if (!v) return std::nullopt;
  if (v->is_number_integer()) return v->get<std::int64_t>();
  if (v->is_number_float()) {
    const double d = v->get<double>();
    if (d == std::floor(d) && std::abs(d) < 9.0e18) return static_cast<std::int64_t>(d);
  }
  fail_found(at + "/" + field, "an integer", *v);
}

/// A count: a JSON integer (not 2000.0). One above 2^63 - 1 becomes negative, which the
/// result check refuses.
std::optional<std::int64_t> count(const json& object, const char* field, const std::string& at) {
  const json* v = field_of(object, field);
  if (!v) return std::nullopt;
  if (!v->is_number_integer()) fail_found(at + "/" + field, "an integer", *v);
  if (v->is_number_unsigned()) return static_cast<std::int64_t>(v->get<std::uint64_t>());
  return v->get<std::int64_t>();
}

/// A boolean, or nullopt when absent, null or of another type (older workers).
std::optional<bool> flag(const json& object, const char* field) {
  const json* v = field_of(object, field);
  if (!v || !v->is_boolean()) return std::nullopt;
  return v->get<bool>();
}

/// A string, or "" when absent or of another type.
std::string text(const json& object, const char* field) {
  const json* v = field_of(object, field);
  return v && v->is_string() ? v->get<std::string>() : "";
}

const json& required(const json& object, const char* field) {
  const auto it = object.find(field);
  if (it == object.end()) fail("", std::string("missing field '") + field + "'");
  return *it;
}

double required_number(const json& object, const char* field, const std::string& at) {
  const auto value = number(object, field, at);
  if (!value) {
    fail_found(at + "/" + field, "a number",
               object.contains(field) ? object.at(field) : json("(missing)"));
  }
  return *value;
}

/// The `jamming` object of an isotropic result.
JammingVerdict jamming_of(const json& body) {
  const auto it = body.find("jamming");
  if (it == body.end() || !it->is_object()) {
    fail_found("/jamming", "an object (the result's kind is \"isotropic\")",
               it == body.end() ? json("(missing)") : *it);
  }
  JammingVerdict v;
  v.ke_ratio = number(*it, "ke_ratio", "/jamming");
  v.rate = number(*it, "rate", "/jamming");
  v.pressure_dev = number(*it, "pressure_dev", "/jamming");
  const auto criteria = it->find("criteria");
  if (criteria == it->end() || !criteria->is_object()) {
    fail_found("/jamming/criteria", "an object",
               criteria == it->end() ? json("(missing)") : *criteria);
  }
  const std::string at = "/jamming/criteria";
  v.criteria.ke_ratio = required_number(*criteria, "ke_ratio", at);
  v.criteria.rate = required_number(*criteria, "rate", at);
  v.criteria.pressure_tol = required_number(*criteria, "pressure_tol", at);
  v.criteria.hold_time = required_number(*criteria, "hold_time", at);
  return v;
}

}  // namespace

JobStatus job_status_of(Classification classification) {
  for (const auto& [c, status] : kStatuses) {
    if (c == classification) return status;
  }
  return JobStatus::failed;
}

std::optional<Classification> parse_classification(std::string_view name) {
  const auto status = parse_job_status(name);
  if (!status) return std::nullopt;
  for (const auto& [c, s] : kStatuses) {
    if (s == *status) return c;
  }
  return std::nullopt;  // pending or running: not a worker's verdict
}

std::string_view to_string(Classification classification) {
  return job_status_name(job_status_of(classification));
}

ResultEvent decode_result_event(const json& body) {
  if (!body.is_object()) fail("", "the result is not a JSON object");
  ResultEvent r;
  if (const json* id = field_of(body, "job_id")) {
    if (!id->is_string()) fail_found("/job_id", "a string", *id);
    r.job_id = id->get<std::string>();
  }
  const json& status = required(body, "status");
  if (!status.is_string()) fail_found("/status", "a string", status);
  const auto classification = parse_classification(status.get<std::string>());
  if (!classification) {
    fail("/status", "'" + status.get<std::string>() +
                        "' is not a result (expected done, arrested, non_simple_shear, "
                        "box_guard, not_steady or failed)");
  }
  r.status = *classification;
  const json& converged = required(body, "converged");
  if (!converged.is_boolean()) fail_found("/converged", "true or false", converged);
  r.converged = converged.get<bool>();
  const auto steps = count(body, "steps", "");
  if (!steps) fail_found("/steps", "an integer", required(body, "steps"));
  r.steps = *steps;
  r.reason = text(body, "reason");
  if (r.reason.empty()) r.reason = text(body, "message");
  r.time = number(body, "time", "");
  r.wall_s = number(body, "wall_s", "");
  r.strain = number(body, "strain", "");
  r.block_samples = number(body, "block_samples", "");
  r.tau_int = number(body, "tau_int", "");
  r.shear_rate_window = number(body, "shear_rate_window", "");
  r.mean_diameter = number(body, "mean_diameter", "");
  r.analysis_version = integer(body, "analysis_version", "");
  r.transient_steps = count(body, "transient_steps", "");
  r.steady_samples = count(body, "steady_samples", "");
  r.blocks = integer(body, "blocks", "");
  r.transient_found = flag(body, "transient_found");
  r.decorrelated = flag(body, "decorrelated");
  r.targets_met = flag(body, "targets_met");
  r.stationary = flag(body, "stationary");
  r.stop = text(body, "stop");
  r.stop_reason = text(body, "stop_reason");
  r.precision_unmet = text(body, "precision_unmet");
  r.not_stationary = text(body, "not_stationary");
  if (const json* file = field_of(body, "series_file")) {
    if (!file->is_string()) fail_found("/series_file", "a file name", *file);
    r.series_file = file->get<std::string>();  // "" is kept: the result check refuses it
  }
  const json& stats = required(body, "stats");
  if (!stats.is_object()) fail_found("/stats", "an object", stats);
  for (const auto& [name, stat] : stats.items()) {
    if (stat.is_null()) continue;
    const std::string at = "/stats/" + name;
    if (!stat.is_object()) fail_found(at, "an object", stat);
    ResultStat s;
    s.mean = number(stat, "mean", at);
    s.var = number(stat, "var", at);
    s.err = number(stat, "err", at);
    s.n_eff = number(stat, "n_eff", at);
    s.tau_int = number(stat, "tau_int", at);
    s.n = count(stat, "n", at);
    s.plateau = flag(stat, "plateau");
    r.stats.emplace(name, s);
  }
  if (const auto it = body.find("disturbances"); it != body.end() && !it->is_null()) {
    try {
      r.disturbances = disturbances_from_json(*it);
    } catch (const std::runtime_error& e) {
      throw ResultEventError(e.what());
    }
  }
  if (const json* kind = field_of(body, "kind")) {
    const bool known = kind->is_string() && (kind->get<std::string>() == kIsotropicResultKind ||
                                             kind->get<std::string>() == kShearResultKind);
    if (!known) fail_found("/kind", "\"shear\" or \"isotropic\"", *kind);
    if (kind->get<std::string>() == kIsotropicResultKind) r.jamming = jamming_of(body);
  }
  r.raw = body;
  return r;
}

namespace {

template <typename T>
json or_null(const std::optional<T>& v) {
  return v ? json(*v) : json(nullptr);
}

template <typename T>
void put_if_known(json& object, const char* key, const std::optional<T>& v) {
  if (v) object[key] = *v;
}

}  // namespace

json encode_result_event(const ResultEvent& r) {
  json stats = json::object();
  for (const auto& [name, s] : r.stats) {
    stats[name] = {{"mean", or_null(s.mean)},      {"var", or_null(s.var)},
                   {"err", or_null(s.err)},        {"n", or_null(s.n)},
                   {"n_eff", or_null(s.n_eff)},    {"tau_int", or_null(s.tau_int)},
                   {"plateau", or_null(s.plateau)}};
  }
  json event = {{"job_id", r.job_id},
                {"status", std::string(to_string(r.status))},
                {"reason", r.reason},
                {"converged", r.converged},
                {"stop", r.stop},
                {"stop_reason", r.stop_reason},
                {"steps", r.steps},
                {"strain", or_null(r.strain)},
                {"block_samples", or_null(r.block_samples)},
                {"tau_int", or_null(r.tau_int)},
                {"precision_unmet", r.precision_unmet},
                {"not_stationary", r.not_stationary},
                {"shear_rate_window", or_null(r.shear_rate_window)},
                {"mean_diameter", or_null(r.mean_diameter)},
                {"series_file", r.series_file},
                {"disturbances", to_json(r.disturbances)},
                {"stats", stats}};
  // Fields the protocol has no null for (schemas/worker-event.schema.json): left out when unknown
  // (an isotropic run has no blocks, a time that is not finite is none).
  put_if_known(event, "analysis_version", r.analysis_version);
  put_if_known(event, "time", r.time);
  put_if_known(event, "wall_s", r.wall_s);
  put_if_known(event, "transient_found", r.transient_found);
  put_if_known(event, "transient_steps", r.transient_steps);
  put_if_known(event, "steady_samples", r.steady_samples);
  put_if_known(event, "blocks", r.blocks);
  put_if_known(event, "decorrelated", r.decorrelated);
  put_if_known(event, "targets_met", r.targets_met);
  put_if_known(event, "stationary", r.stationary);
  if (r.jamming) {
    event["kind"] = kIsotropicResultKind;
    event["jamming"] = {{"ke_ratio", or_null(r.jamming->ke_ratio)},
                        {"rate", or_null(r.jamming->rate)},
                        {"pressure_dev", or_null(r.jamming->pressure_dev)},
                        {"criteria", to_json(r.jamming->criteria)}};
  }
  return event;
}

}  // namespace rheo
