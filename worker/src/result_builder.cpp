// Run: the result of a finished run, into result.json and the `result` event.
#include "result_builder.hpp"

#include <cmath>
#include <functional>
#include <string>
#include <system_error>

#include "rheo/protocol.hpp"
#include "rheo/util/atomic_file.hpp"
#include "rheo/worker/worker.hpp"
#include "run.hpp"
#include "worker_error.hpp"

namespace rheo::worker {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// util::write_file_atomically, its failure as WorkerError kind "io".
void write_file_atomically(const fs::path& file, const std::string& text) {
  try {
    util::write_file_atomically(file, text);
  } catch (const std::system_error& e) {
    throw WorkerError("io", e.what());
  }
}

}  // namespace

StopCause stop_cause_of(Classification status, bool converged) {
  return status == Classification::arrested    ? StopCause::arrested
         : status == Classification::box_guard ? StopCause::box_guard
         : converged                           ? StopCause::converged
                                               : StopCause::max_steps;
}

/// The result of an isotropic run: the jamming analysis of its series (rheo/jamming.hpp).
json Run::finish_isotropic() {
  json result;
  if (comm_.rank == 0) series_->flush();
  if (comm_.rank != 0) return result;
  const fs::path series_file = job_path(kSeriesFile);
  const JammingAnalysis analysis = analyse_jamming(
      [&series_file](std::int64_t first_row,
                     const std::function<void(const SeriesValues&)>& visit) {
        scan_series(series_file, first_row,
                    [&visit](std::int64_t, const SeriesRow& row) { visit(row); });
      },
      series_->rows(), spec_, state_.packing.mean_diameter, state_.packing.rho_p);
  return publish_result(jamming_result_of(analysis, spec_, state_.packing.mean_diameter));
}

json Run::finish(Classification status, const std::string& reason, bool converged) {
  json result;
  if (comm_.rank == 0) series_->flush();
  if (comm_.rank != 0) return result;
  const StopCause stop = stop_cause_of(status, converged);
  const fs::path series_file = job_path(kSeriesFile);
  const RunAnalysis analysis = analyse_run(
      stop, reason, monitor_->transient_end(), series_->rows(),
      [&series_file](std::int64_t first_row,
                     const std::function<void(const SeriesValues&)>& visit) {
        scan_series(series_file, first_row,
                    [&visit](std::int64_t, const SeriesRow& row) { visit(row); });
      },
      spec_.run, state_.packing.mean_diameter, state_.packing.rho_p);
  return publish_result(result_of(analysis, spec_.run.sample_interval));
}

json Run::publish_result(ResultEvent event) {
  event.job_id = spec_.job_id;
  event.steps = static_cast<std::int64_t>(last_row_[series_column("step")]);
  if (const double time = last_row_[series_column("time")]; std::isfinite(time)) event.time = time;
  event.wall_s = state_.wall_s_before + elapsed_s();
  event.series_file = kSeriesFile;
  json result = encode_result_event(event);
  write_file_atomically(job_path(kResultFile), result.dump(1) + "\n");
  emit_(EventType::result, result);
  return result;
}

}  // namespace rheo::worker
