#include "rheo/worker/run_monitor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rheo/worker/series_file.hpp"

namespace rheo::worker {

SteadyAnalysis analyse_steady_part(const std::filesystem::path& file, std::int64_t first_row,
                                   const std::vector<std::string>& names,
                                   const SteadyCriteria& criteria, double mean_diameter,
                                   double rho_p) {
  std::vector<std::size_t> columns;
  columns.reserve(names.size());
  for (const auto& name : names) columns.push_back(series_column(name));
  std::vector<BlockAverager> blocks(names.size());
  RunningMoments abs_beta;
  const std::size_t beta_column = series_column("beta");
  static constexpr std::array<std::string_view, 6> kSigma{"sigma_xx", "sigma_yy", "sigma_zz",
                                                          "sigma_xy", "sigma_xz", "sigma_yz"};
  std::array<RunningMoments, 6> sigma;
  Cell first_cell, unwrapped;
  double first_time = 0, last_time = 0;
  SteadyAnalysis out;
  out.first_row = first_row;
  auto cell_of = [](const SeriesRow& row) {
    return Cell{row[series_column("lx")], row[series_column("ly")], row[series_column("lz")],
                row[series_column("xy")], row[series_column("xz")], row[series_column("yz")]};
  };
  scan_series(file, first_row, [&](std::int64_t, const SeriesRow& row) {
    for (std::size_t i = 0; i < columns.size(); ++i) blocks[i].add(row[columns[i]]);
    abs_beta.add(std::fabs(row[beta_column]));
    for (std::size_t i = 0; i < kSigma.size(); ++i) sigma[i].add(row[series_column(kSigma[i])]);
    if (out.rows == 0) {
      first_cell = unwrapped = cell_of(row);
      first_time = row[series_column("time")];
    } else {
      unwrapped = unwrap_cell(unwrapped, cell_of(row));
    }
    last_time = row[series_column("time")];
    ++out.rows;
  });
  const double nan = std::numeric_limits<double>::quiet_NaN();
  out.mean_flow = FlowObservables{nan, nan, nan, nan, nan, nan, nan};
  out.mean_flow_shear_rate = nan;
  if (out.rows >= 2 && last_time > first_time) {
    const RateDecomposition rates =
        decompose(velocity_gradient(first_cell, unwrapped, last_time - first_time));
    const Mat3 mean_sigma =
        stress_from_lammps_pressure(-sigma[0].mean(), -sigma[1].mean(), -sigma[2].mean(),
                                    -sigma[3].mean(), -sigma[4].mean(), -sigma[5].mean());
    out.mean_flow = flow_observables(mean_sigma, rates, mean_diameter, rho_p);
    out.mean_flow_shear_rate = rates.g;
  }
  out.mean_abs_beta =
      abs_beta.count() > 0 ? abs_beta.mean() : std::numeric_limits<double>::quiet_NaN();
  bool all_plateaus = true;
  for (std::size_t i = 0; i < names.size(); ++i) {
    SteadyStats s;
    s.samples = blocks[i].count();
    if (s.samples > 0) {
      s.mean = blocks[i].mean();
      s.variance = blocks[i].variance();
      const PlateauResult plateau = detect_plateau(
          blocks[i].levels(), s.variance, criteria.plateau_levels, criteria.plateau_tolerance);
      s.std_error = plateau.error;
      s.n_effective = plateau.n_effective;
      s.plateau = plateau.found;
    } else {
      s.mean = s.variance = s.std_error = std::numeric_limits<double>::quiet_NaN();
    }
    if (std::find(kConvergenceObservables.begin(), kConvergenceObservables.end(), names[i]) !=
            kConvergenceObservables.end() &&
        !s.plateau) {
      all_plateaus = false;
    }
    out.stats[names[i]] = s;
  }
  for (auto name : kConvergenceObservables) {
    if (out.stats.find(std::string(name)) == out.stats.end()) all_plateaus = false;
  }
  out.plateaus_reached = all_plateaus;
  return out;
}

RunMonitor::RunMonitor(const RunParams& params, double mean_diameter)
    : params_(params),
      mean_diameter_(mean_diameter),
      coarse_(kConvergenceObservables.size()),
      next_decision_step_(params.min_steps) {}

SampleVerdict RunMonitor::observe(const SeriesRow& row) {
  ++samples_;
  for (std::size_t i = 0; i < kConvergenceObservables.size(); ++i) {
    coarse_[i].add(row[series_column(kConvergenceObservables[i])]);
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

std::optional<std::int64_t> RunMonitor::transient_end() const {
  std::int64_t latest = 0;
  for (const auto& series : coarse_) {
    const auto end = mser_transient_end(series.bins());
    if (!end) return std::nullopt;
    latest = std::max(latest, static_cast<std::int64_t>(*end) * series.bin_width());
  }
  return latest;
}

bool RunMonitor::decision_due(std::int64_t step) {
  if (step < next_decision_step_) return false;
  const auto growth = std::max<std::int64_t>(
      params_.sample_interval, static_cast<std::int64_t>(0.1 * static_cast<double>(step)));
  next_decision_step_ = step + growth;
  return true;
}

bool RunMonitor::converged(const std::filesystem::path& file) const {
  const auto end = transient_end();
  if (!end) return false;
  const std::int64_t steady = samples_ - *end;
  if (static_cast<double>(steady) <
      params_.steady.steady_to_transient * static_cast<double>(*end)) {
    return false;
  }
  if (steady < params_.steady.min_steady_samples) return false;
  std::vector<std::string> names(kConvergenceObservables.begin(), kConvergenceObservables.end());
  return analyse_steady_part(file, *end, names, params_.steady, mean_diameter_, 1.0)
      .plateaus_reached;
}

nlohmann::json RunMonitor::to_json() const {
  nlohmann::json coarse = nlohmann::json::object();
  for (std::size_t i = 0; i < coarse_.size(); ++i) {
    coarse[std::string(kConvergenceObservables[i])] = coarse_[i].to_json();
  }
  return {{"samples", samples_},
          {"coarse", coarse},
          {"slow_since", slow_since_ ? nlohmann::json(*slow_since_) : nlohmann::json(nullptr)},
          {"next_decision_step", next_decision_step_}};
}

void RunMonitor::restore(const nlohmann::json& j) {
  samples_ = j.at("samples").get<std::int64_t>();
  for (std::size_t i = 0; i < coarse_.size(); ++i) {
    coarse_[i] =
        CoarseSeries::from_json(j.at("coarse").at(std::string(kConvergenceObservables[i])));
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
