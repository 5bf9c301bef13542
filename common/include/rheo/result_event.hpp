#pragma once
// The `result` event of the worker protocol as a typed value: the one decoding of its fields
// (docs/worker-protocol.md, "result"), used wherever the orchestrator reads a result (a worker's
// line, a result.json left in a job directory, a reanalysis) before anything is stored.
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "rheo/disturbance.hpp"
#include "rheo/job_files.hpp"
#include "rheo/job_spec.hpp"
#include "rheo/job_status.hpp"

namespace rheo {

/// A worker's verdict on its run: the five result classifications, or `failed` (a numeric
/// failure the worker detected itself). The names are the job-status names (job_status.hpp).
enum class Classification { done, arrested, non_simple_shear, box_guard, not_steady, failed };

/// The job status a classification gives the job.
JobStatus job_status_of(Classification classification);
/// The classification named NAME ("done", ..., "failed"), or nullopt for any other text.
std::optional<Classification> parse_classification(std::string_view name);
std::string_view to_string(Classification classification);

/// One observable's steady-state statistics (`stats.<name>`); absent or null values are nullopt.
struct ResultStat {
  std::optional<double> mean, var, err, n_eff, tau_int;
  std::optional<std::int64_t> n;
  std::optional<bool> plateau;
  bool operator==(const ResultStat&) const = default;
};

/// The jamming verdict of an isotropic run (`jamming` of its result, docs/worker-protocol.md): the
/// measures at the last sample (nullopt: not finite) and the criteria they were held against.
struct JammingVerdict {
  std::optional<double> ke_ratio, rate, pressure_dev;
  JammingCriteria criteria;
  bool operator==(const JammingVerdict&) const = default;
};

/// A decoded `result` event. Optional fields are nullopt when absent or null (older workers
/// send fewer fields; a NaN is sent as null).
struct ResultEvent {
  std::string job_id;  ///< "" when the event names none
  Classification status = Classification::done;
  std::string reason;  ///< `reason` (an older worker's `message` when `reason` is empty)
  bool converged = false;
  std::int64_t steps = 0;
  std::optional<double> time, wall_s, strain, block_samples, tau_int, shear_rate_window,
      mean_diameter;
  std::optional<std::int64_t> analysis_version, transient_steps, steady_samples, blocks;
  std::optional<bool> transient_found, decorrelated, targets_met, stationary;
  std::string stop, stop_reason, precision_unmet, not_stationary;
  std::string series_file = kSeriesFile;    ///< relative to the job directory
  std::map<std::string, ResultStat> stats;  ///< by observable name; a null entry is absent
  std::vector<Disturbance> disturbances;    ///< `disturbances` (absent: none found or older worker)
  /// Set for the result of an isotropic job (`kind: "isotropic"` with its `jamming` object);
  /// nullopt for a shear result (`kind` absent or "shear").
  std::optional<JammingVerdict> jamming;
  /// The event object as received (kept verbatim in results.raw).
  nlohmann::json raw;
};

/// A `result` object that is not one; what() starts with the JSON pointer of the bad field,
/// e.g. "/stats/mu/mean: expected a number".
class ResultEventError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Decodes a result event (with or without "v" and "event"; the object of result.json is
/// the same). Required: status (a classification), converged (boolean), steps (integer),
/// stats (object). steps, transient_steps, steady_samples and every stat's n are JSON
/// integers (2000.0 is not one); series_file, when present, a string; kind, when present,
/// "shear" or "isotropic", and for "isotropic" jamming an object of numbers or nulls with its
/// criteria. Throws
/// ResultEventError for a missing or mistyped field, naming it, what was expected and what
/// was found, e.g. "/stats/mu/mean: expected a number, found \"high\"". Values are not judged
/// here (a negative count, a mean of 1e300): result_check.hpp does that.
ResultEvent decode_result_event(const nlohmann::json& body);

/// The wire object of RESULT (docs/worker-protocol.md, without "v" and "event", which
/// encode_event adds): every field, nullopt as null where the protocol allows null and left out
/// where it does not (time, wall_s, the counts and flags), every stat with all its values, and
/// for an isotropic result `kind` and `jamming`. What the worker prints and writes to
/// result.json.
nlohmann::json encode_result_event(const ResultEvent& result);

}  // namespace rheo
