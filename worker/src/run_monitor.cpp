#include "rheo/worker/run_monitor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rheo/worker/series_file.hpp"

namespace rheo::worker {

RunMonitor::RunMonitor(const RunParams& params, double mean_diameter)
    : params_(params),
      mean_diameter_(mean_diameter),
      coarse_(kTransientObservables.size()),
      next_decision_step_(params.min_steps) {}

SampleVerdict RunMonitor::observe(const SeriesRow& row) {
  ++samples_;
  for (std::size_t i = 0; i < kTransientObservables.size(); ++i) {
    coarse_[i].add(row[series_column(kTransientObservables[i])]);
  }
  SampleVerdict verdict;
  const double time = row[series_column("time")];
  const double rate = row[series_column("shear_rate")];
  const double phi = row[series_column("phi")];
  if (!std::isfinite(rate) || !std::isfinite(phi)) {
    verdict.stop = StopReason::numeric;
    verdict.reason = "non-finite shear rate or volume fraction at step " +
                     std::to_string(static_cast<std::int64_t>(row[series_column("step")]));
    return verdict;
  }
  Cell cell{row[series_column("lx")], row[series_column("ly")], row[series_column("lz")],
            row[series_column("xy")], row[series_column("xz")], row[series_column("yz")]};
  const double height = min_cell_height(cell);
  if (height < params_.min_box_height * mean_diameter_) {
    verdict.stop = StopReason::box_guard;
    char text[200];
    std::snprintf(text, sizeof text,
                  "smallest box height %.4g fell below %.4g mean diameters (%.4g) at step %lld",
                  height, params_.min_box_height, params_.min_box_height * mean_diameter_,
                  static_cast<long long>(row[series_column("step")]));
    verdict.reason = text;
    return verdict;
  }
  if (phi > params_.arrest_min_phi && rate < params_.arrest_shear_rate) {
    if (!slow_since_) slow_since_ = time;
    if (time - *slow_since_ >= params_.arrest_window_time) {
      verdict.stop = StopReason::arrested;
      char text[200];
      std::snprintf(text, sizeof text,
                    "shear rate below %.3g for %.4g time units (since t = %.6g) at phi = %.4f",
                    params_.arrest_shear_rate, time - *slow_since_, *slow_since_, phi);
      verdict.reason = text;
    }
  } else {
    slow_since_.reset();
  }
  return verdict;
}

bool RunMonitor::decision_due(std::int64_t step) {
  if (step < next_decision_step_) return false;
  const auto growth = std::max<std::int64_t>(
      params_.sample_interval, static_cast<std::int64_t>(0.1 * static_cast<double>(step)));
  next_decision_step_ = step + growth;
  return true;
}

DecisionCheck RunMonitor::check(const std::filesystem::path& file, double rho_p) const {
  DecisionCheck out;
  const auto end = transient_end();
  if (!end) {
    out.why_not = "the transient has not ended";
    return out;
  }
  const std::int64_t steady = samples_ - *end;
  if (static_cast<double>(steady) <
          params_.steady.steady_to_transient * static_cast<double>(*end) ||
      steady < params_.steady.min_steady_samples) {
    out.why_not = "the steady part is shorter than the transient";
    return out;
  }
  const EstimatorResult window = estimate_steady_window(
      [&file, first = *end](const std::function<void(const FlowSample&)>& visit) {
        scan_series(file, first,
                    [&visit](std::int64_t, const SeriesRow& row) { visit(flow_sample_of(row)); });
      },
      estimator_settings(params_.precision, mean_diameter_, rho_p));
  const PrecisionVerdict verdict = judge_precision(window, params_.precision);
  out.converged = verdict.targets_met && verdict.stationary;
  out.why_not = !verdict.targets_met ? verdict.unmet : verdict.not_stationary;
  if (out.converged) {
    // A disturbance in the window is no steady flow, however precise: the run goes on (and
    // is classified not_steady if it ends with one there).
    std::vector<Disturbance> in_window;
    for (const Disturbance& d : find_disturbances(
             [&file](std::int64_t first, const std::function<void(const SeriesValues&)>&visit) {
               scan_series(file, first,
                           [&visit](std::int64_t, const SeriesRow& row) { visit(row); });
             },
             mean_diameter_)) {
      if (d.row >= *end) in_window.push_back(d);
    }
    if (!in_window.empty()) {
      out.converged = false;
      out.why_not = "disturbance(s) in the steady window: " + describe(in_window);
    }
  }
  return out;
}

nlohmann::json RunMonitor::to_json() const {
  nlohmann::json coarse = nlohmann::json::object();
  for (std::size_t i = 0; i < coarse_.size(); ++i) {
    coarse[std::string(kTransientObservables[i])] = coarse_[i].to_json();
  }
  return {{"samples", samples_},
          {"coarse", coarse},
          {"slow_since", slow_since_ ? nlohmann::json(*slow_since_) : nlohmann::json(nullptr)},
          {"next_decision_step", next_decision_step_}};
}

void RunMonitor::restore(const nlohmann::json& j) {
  samples_ = j.at("samples").get<std::int64_t>();
  for (std::size_t i = 0; i < coarse_.size(); ++i) {
    coarse_[i] = CoarseSeries::from_json(j.at("coarse").at(std::string(kTransientObservables[i])));
  }
  const auto& slow = j.at("slow_since");
  if (slow.is_null()) {
    slow_since_.reset();
  } else {
    slow_since_ = slow.get<double>();
  }
  next_decision_step_ = j.at("next_decision_step").get<std::int64_t>();
}

}  // namespace rheo::worker
