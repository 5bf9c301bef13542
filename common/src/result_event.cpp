#include "rheo/result_event.hpp"

#include <array>
#include <cmath>

namespace rheo {
namespace {

using nlohmann::json;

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

/// OBJECT[FIELD] unless absent or null.
const json* field_of(const json& object, const char* field) {
  const auto it = object.find(field);
  return it == object.end() || it->is_null() ? nullptr : &*it;
}

std::optional<double> number(const json& object, const char* field, const std::string& at) {
  const json* v = field_of(object, field);
  if (!v) return std::nullopt;
  if (!v->is_number()) fail(at + "/" + field, "expected a number");
  return v->get<double>();
}

std::optional<std::int64_t> integer(const json& object, const char* field, const std::string& at) {
  const json* v = field_of(object, field);
  if (!v) return std::nullopt;
  if (v->is_number_integer()) return v->get<std::int64_t>();
  if (v->is_number_float()) {
    const double d = v->get<double>();
    if (d == std::floor(d) && std::abs(d) < 9.0e18) return static_cast<std::int64_t>(d);
  }
  fail(at + "/" + field, "expected an integer");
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
    if (!id->is_string()) fail("/job_id", "expected a string");
    r.job_id = id->get<std::string>();
  }
  const json& status = required(body, "status");
  if (!status.is_string()) fail("/status", "expected a string");
  const auto classification = parse_classification(status.get<std::string>());
  if (!classification) {
    fail("/status", "'" + status.get<std::string>() +
                        "' is not a result (expected done, arrested, non_simple_shear, "
                        "box_guard, not_steady or failed)");
  }
  r.status = *classification;
  const json& converged = required(body, "converged");
  if (!converged.is_boolean()) fail("/converged", "expected true or false");
  r.converged = converged.get<bool>();
  required(body, "steps");
  const auto steps = integer(body, "steps", "");
  if (!steps) fail("/steps", "expected an integer");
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
  r.transient_steps = integer(body, "transient_steps", "");
  r.steady_samples = integer(body, "steady_samples", "");
  r.blocks = integer(body, "blocks", "");
  r.transient_found = flag(body, "transient_found");
  r.decorrelated = flag(body, "decorrelated");
  r.targets_met = flag(body, "targets_met");
  r.stationary = flag(body, "stationary");
  r.stop = text(body, "stop");
  r.stop_reason = text(body, "stop_reason");
  r.precision_unmet = text(body, "precision_unmet");
  r.not_stationary = text(body, "not_stationary");
  if (const std::string file = text(body, "series_file"); !file.empty()) r.series_file = file;
  const json& stats = required(body, "stats");
  if (!stats.is_object()) fail("/stats", "expected an object");
  for (const auto& [name, stat] : stats.items()) {
    if (stat.is_null()) continue;
    const std::string at = "/stats/" + name;
    if (!stat.is_object()) fail(at, "expected an object");
    ResultStat s;
    s.mean = number(stat, "mean", at);
    s.var = number(stat, "var", at);
    s.err = number(stat, "err", at);
    s.n_eff = number(stat, "n_eff", at);
    s.tau_int = number(stat, "tau_int", at);
    s.n = integer(stat, "n", at);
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
  r.raw = body;
  return r;
}

namespace {

template <typename T>
json or_null(const std::optional<T>& v) {
  return v ? json(*v) : json(nullptr);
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
  return {{"job_id", r.job_id},
          {"status", std::string(to_string(r.status))},
          {"reason", r.reason},
          {"converged", r.converged},
          {"stop", r.stop},
          {"stop_reason", r.stop_reason},
          {"analysis_version", or_null(r.analysis_version)},
          {"steps", r.steps},
          {"time", or_null(r.time)},
          {"strain", or_null(r.strain)},
          {"transient_found", or_null(r.transient_found)},
          {"transient_steps", or_null(r.transient_steps)},
          {"steady_samples", or_null(r.steady_samples)},
          {"blocks", or_null(r.blocks)},
          {"block_samples", or_null(r.block_samples)},
          {"tau_int", or_null(r.tau_int)},
          {"decorrelated", or_null(r.decorrelated)},
          {"targets_met", or_null(r.targets_met)},
          {"stationary", or_null(r.stationary)},
          {"precision_unmet", r.precision_unmet},
          {"not_stationary", r.not_stationary},
          {"shear_rate_window", or_null(r.shear_rate_window)},
          {"mean_diameter", or_null(r.mean_diameter)},
          {"wall_s", or_null(r.wall_s)},
          {"series_file", r.series_file},
          {"disturbances", to_json(r.disturbances)},
          {"stats", stats}};
}

}  // namespace rheo
