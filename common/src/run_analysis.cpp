#include "rheo/run_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace rheo {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double column(const SeriesValues& row, std::string_view name) {
  return row[series_index(name)];
}

/// Engineering strain of the mean flow from row 0: g of the deviatoric sum of (h_k - h_{k-1})
/// h_mid^-1 over the whole series.
double mean_flow_strain(const SeriesScan& scan) {
  Mat3 sum{};
  bool first = true;
  Cell previous;
  double time = 0;
  scan(0, [&](const SeriesValues& row) {
    const FlowSample s = flow_sample_of(row);
    if (first) {
      previous = s.cell;
      time = s.time;
      first = false;
      return;
    }
    const Cell next = unwrap_cell(previous, s.cell);
    const double dt = s.time - time;
    if (dt > 0) sum = add(sum, scale(velocity_gradient(previous, next, dt), dt));
    previous = next;
    time = s.time;
  });
  const Mat3 D = deviator(scale(add(sum, transpose(sum)), 0.5));
  return std::sqrt(2 * contract(D, D));
}

}  // namespace

FlowSample flow_sample_of(const SeriesValues& row) {
  FlowSample s;
  s.time = column(row, "time");
  s.cell = Cell{column(row, "lx"), column(row, "ly"), column(row, "lz"),
                column(row, "xy"), column(row, "xz"), column(row, "yz")};
  const double xx = column(row, "sigma_xx"), yy = column(row, "sigma_yy"),
               zz = column(row, "sigma_zz"), xy = column(row, "sigma_xy"),
               xz = column(row, "sigma_xz"), yz = column(row, "sigma_yz");
  s.sigma = Mat3{{{xx, xy, xz}, {xy, yy, yz}, {xz, yz, zz}}};
  s.phi = column(row, "phi");
  s.Z = column(row, "Z");
  s.ke = column(row, "ke");
  s.fabric = {column(row, "fabric_xx"), column(row, "fabric_yy"), column(row, "fabric_zz"),
              column(row, "fabric_xy"), column(row, "fabric_xz"), column(row, "fabric_yz")};
  return s;
}

std::optional<std::int64_t> transient_end(const std::vector<CoarseSeries>& coarse) {
  std::int64_t latest = 0;
  for (const auto& series : coarse) {
    const auto end = mser_transient_end(series.bins());
    if (!end) return std::nullopt;
    latest = std::max(latest, static_cast<std::int64_t>(*end) * series.bin_width());
  }
  return latest;
}

std::string_view to_string(StopCause cause) {
  switch (cause) {
    case StopCause::converged:
      return "converged";
    case StopCause::max_steps:
      return "max_steps";
    case StopCause::arrested:
      return "arrested";
    case StopCause::box_guard:
      return "box_guard";
  }
  return "max_steps";
}

std::optional<StopCause> stop_cause_from_string(std::string_view name) {
  for (StopCause c :
       {StopCause::converged, StopCause::max_steps, StopCause::arrested, StopCause::box_guard}) {
    if (to_string(c) == name) return c;
  }
  return std::nullopt;
}

RunAnalysis analyse_run(StopCause stop, const std::string& stop_reason,
                        std::optional<std::int64_t> transient, std::int64_t rows,
                        const SeriesScan& scan, const RunParams& run, double mean_diameter,
                        double rho_p) {
  RunAnalysis a;
  a.stop = stop;
  a.stop_reason = stop_reason;
  a.rows = rows;
  a.mean_diameter = mean_diameter;
  a.rho_p = rho_p;
  a.transient_found = transient.has_value() && *transient < rows;
  a.first_steady_row = a.transient_found ? *transient : rows / 2;
  a.window = estimate_steady_window(
      [&](const std::function<void(const FlowSample&)>& visit) {
        scan(a.first_steady_row, [&](const SeriesValues& row) { visit(flow_sample_of(row)); });
      },
      estimator_settings(run.precision, mean_diameter, rho_p));
  a.precision = judge_precision(a.window, run.precision);
  a.run_strain = mean_flow_strain(scan);
  a.disturbances = find_disturbances(scan, mean_diameter);
  for (const Disturbance& d : a.disturbances) {
    if (d.row >= a.first_steady_row) ++a.disturbances_in_window;
  }

  char text[400];
  if (stop == StopCause::arrested) {
    a.status = "arrested";
    a.reason = stop_reason;
    return a;
  }
  if (stop == StopCause::box_guard) {
    a.status = "box_guard";
    a.reason = stop_reason + (a.transient_found
                                  ? "; statistics are those of the steady part before the trip"
                                  : "; no end of the transient was found before the trip (the "
                                    "statistics are those of the second half)");
    return a;
  }
  if (!a.transient_found) {
    a.status = "not_steady";
    a.reason = "no end of the transient was found in " + std::to_string(rows) +
               " samples (mu, phi or I still drifting)";
    return a;
  }
  if (!a.precision.stationary) {
    a.status = "not_steady";
    a.reason = "the steady window is not stationary: " + a.precision.not_stationary;
    return a;
  }
  if (a.disturbances_in_window > 0) {
    std::vector<Disturbance> in_window;
    for (const Disturbance& d : a.disturbances) {
      if (d.row >= a.first_steady_row) in_window.push_back(d);
    }
    a.status = "not_steady";
    a.reason =
        std::to_string(a.disturbances_in_window) +
        " disturbance(s) in the steady window, which no steady flow shows: " + describe(in_window);
    return a;
  }
  const auto beta = a.window.estimates.find("beta");
  const double abs_beta = beta != a.window.estimates.end() ? std::fabs(beta->second.value) : kNaN;
  const double beta_err = beta != a.window.estimates.end() ? beta->second.err : kNaN;
  const double margin = std::isfinite(beta_err) ? beta_err : 0.0;
  if (!(run.beta_threshold - abs_beta <= margin)) {
    a.status = "non_simple_shear";
    a.converged = a.precision.targets_met;
    std::snprintf(text, sizeof text,
                  "steady mean flow has |beta| = %.4g +- %.2g, below the threshold %.4g by more "
                  "than its error",
                  abs_beta, beta_err, run.beta_threshold);
    a.reason = text;
    return a;
  }
  a.status = "done";
  a.converged = a.precision.targets_met;  // stationary, transient found: checked above
  if (!a.converged) {
    a.reason = "max_steps reached before the precision targets: " + a.precision.unmet;
  }
  return a;
}

std::vector<Disturbance> find_disturbances(const SeriesScan& scan, double mean_diameter) {
  DisturbanceDetector detector(mean_diameter);
  static constexpr std::size_t kStep = series_index("step"), kKe = series_index("ke"),
                               kPhi = series_index("phi"), kPressure = series_index("pressure");
  scan(0, [&](const SeriesValues& row) {
    detector.observe(static_cast<std::int64_t>(row[kStep]), row[kKe], row[kPhi], row[kPressure]);
  });
  return detector.events();
}

ResultEvent result_of(const RunAnalysis& a, std::int64_t sample_interval) {
  auto finite = [](double v) { return std::isfinite(v) ? std::optional<double>(v) : std::nullopt; };
  ResultEvent r;
  const auto classification = parse_classification(a.status);
  if (!classification) throw std::logic_error("analyse_run: unknown status '" + a.status + "'");
  r.status = *classification;
  r.reason = a.reason;
  r.converged = a.converged;
  r.stop = std::string(to_string(a.stop));
  r.stop_reason = a.stop_reason;
  r.analysis_version = kAnalysisVersion;
  r.strain = finite(a.run_strain);
  r.transient_found = a.transient_found;
  r.transient_steps = a.first_steady_row * sample_interval;
  r.steady_samples = a.window.intervals;
  r.blocks = a.window.blocks;
  r.block_samples = finite(a.window.block_samples);
  r.tau_int = finite(a.window.tau_int_max);
  r.decorrelated = a.window.decorrelated;
  r.targets_met = a.precision.targets_met;
  r.stationary = a.precision.stationary;
  r.precision_unmet = a.precision.unmet;
  r.not_stationary = a.precision.not_stationary;
  r.shear_rate_window = finite(a.window.shear_rate_window);
  r.disturbances = a.disturbances;
  r.mean_diameter = finite(a.mean_diameter);
  for (const auto& [name, e] : a.window.estimates) {
    r.stats[name] = ResultStat{finite(e.value),   finite(e.var), finite(e.err), finite(e.n_eff),
                               finite(e.tau_int), e.n,           e.plateau};
  }
  return r;
}

}  // namespace rheo
