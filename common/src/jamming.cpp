#include "rheo/jamming.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "rheo/observables.hpp"

namespace rheo {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double column(const SeriesValues& row, std::string_view name) {
  return row[series_index(name)];
}

std::optional<double> finite_or_none(double v) {
  return std::isfinite(v) ? std::optional<double>(v) : std::nullopt;
}

bool meets(const JammingMeasures& m, const JammingCriteria& c) {
  return m.ke_ratio < c.ke_ratio && m.rate < c.rate && m.pressure_dev <= c.pressure_tol;
}

std::string describe(const JammingMeasures& m, const JammingCriteria& c) {
  char text[300];
  std::snprintf(text, sizeof text,
                "kinetic/target pressure %.3g (limit %.3g), box rate %.3g (limit %.3g), "
                "|P/P_target - 1| = %.3g (limit %.3g)",
                m.ke_ratio, c.ke_ratio, m.rate, c.rate, m.pressure_dev, c.pressure_tol);
  return text;
}

}  // namespace

JammingMeasures jamming_measures(const SeriesValues& row, std::int64_t N, double P, double d,
                                 double rho_p) {
  JammingMeasures m;
  const Cell cell{column(row, "lx"), column(row, "ly"), column(row, "lz"),
                  column(row, "xy"), column(row, "xz"), column(row, "yz")};
  const double density = static_cast<double>(N) / cell_volume(cell);
  m.ke_ratio = (2.0 / 3.0) * density * column(row, "ke") / P;
  const double g = column(row, "shear_rate"), tr = column(row, "D_trace");
  // 2 D:D = 2 D':D' + (tr D)^2 / 3 * 2 = g^2 + 2/3 (tr D)^2.
  m.rate = std::sqrt(g * g + (2.0 / 3.0) * tr * tr) * d * std::sqrt(rho_p / P);
  m.pressure_dev = std::fabs(column(row, "pressure") / P - 1.0);
  return m;
}

JammingDetector::JammingDetector(const JammingCriteria& criteria, std::int64_t N, double P,
                                 double d, double rho_p)
    : criteria_(criteria), N_(N), P_(P), d_(d), rho_p_(rho_p) {}

bool JammingDetector::observe(const SeriesValues& row) {
  const std::int64_t index = rows_++;
  if (jammed_) return true;
  last_ = jamming_measures(row, N_, P_, d_, rho_p_);
  const double time = column(row, "time");
  if (!meets(last_, criteria_)) {
    hold_start_.reset();
    return false;
  }
  if (!hold_start_) {
    hold_start_ = index;
    hold_start_time_ = time;
  }
  jammed_ = time - hold_start_time_ >= criteria_.hold_time;
  return jammed_;
}

nlohmann::json JammingDetector::to_json() const {
  return {{"rows", rows_},
          {"hold_start", hold_start_ ? nlohmann::json(*hold_start_) : nlohmann::json(nullptr)},
          {"hold_start_time", hold_start_time_},
          {"jammed", jammed_}};
}

void JammingDetector::restore(const nlohmann::json& j) {
  rows_ = j.at("rows").get<std::int64_t>();
  const auto& start = j.at("hold_start");
  if (start.is_null()) {
    hold_start_.reset();
  } else {
    hold_start_ = start.get<std::int64_t>();
  }
  hold_start_time_ = j.at("hold_start_time").get<double>();
  jammed_ = j.at("jammed").get<bool>();
}

JammingAnalysis analyse_jamming(const SeriesScan& scan, std::int64_t rows, const JobSpec& spec,
                                double mean_diameter, double rho_p) {
  JammingAnalysis a;
  a.rows = rows;
  JammingDetector detector(spec.run.jamming, spec.N, spec.P, mean_diameter, rho_p);
  std::int64_t jammed_at = -1;
  scan(0, [&](const SeriesValues& row) {
    if (jammed_at >= 0) return;
    if (detector.observe(row)) jammed_at = detector.rows() - 1;
  });
  a.jammed = jammed_at >= 0;
  a.last = detector.last();
  std::int64_t last_row = rows - 1;
  if (a.jammed) {
    a.window_start = *detector.hold_start();
    last_row = jammed_at;
    a.status = "done";
  } else {
    a.window_start = rows - std::max<std::int64_t>(1, rows / 10);
    a.status = "failed";
    a.reason = "did not jam in " + std::to_string(rows) + " samples (run.max_steps " +
               std::to_string(spec.run.max_steps) +
               "); at the end: " + describe(a.last, spec.run.jamming);
  }
  // Welford over the window for every observable; the fabric tensor is averaged for a_c.
  struct Acc {
    std::int64_t n = 0;
    double mean = 0, m2 = 0;
    void add(double x) {
      ++n;
      const double delta = x - mean;
      mean += delta / static_cast<double>(n);
      m2 += delta * (x - mean);
    }
  };
  std::map<std::string, Acc, std::less<>> acc;
  std::array<double, 6> fabric{};
  std::int64_t index = 0, n_fabric = 0;
  const std::array<std::string_view, 6> fabric_columns{"fabric_xx", "fabric_yy", "fabric_zz",
                                                       "fabric_xy", "fabric_xz", "fabric_yz"};
  scan(a.window_start, [&](const SeriesValues& row) {
    const std::int64_t i = a.window_start + index++;
    if (i > last_row) return;
    for (std::string_view name : kJammingObservables) {
      if (name == "a_c") continue;
      acc[std::string(name)].add(column(row, name));
    }
    acc["a_c_sample"].add(column(row, "a_c"));
    for (std::size_t k = 0; k < 6; ++k) fabric[k] += column(row, fabric_columns[k]);
    ++n_fabric;
  });
  for (std::string_view name : kJammingObservables) {
    JammingAnalysis::Stat s;
    if (name == "a_c") {
      const Acc& per_sample = acc["a_c_sample"];
      s.n = per_sample.n;
      if (n_fabric > 0) {
        const double k = 1.0 / static_cast<double>(n_fabric);
        const Mat3 mean{{{fabric[0] * k, fabric[3] * k, fabric[4] * k},
                         {fabric[3] * k, fabric[1] * k, fabric[5] * k},
                         {fabric[4] * k, fabric[5] * k, fabric[2] * k}}};
        s.mean = fabric_anisotropy(mean);
      } else {
        s.mean = kNaN;
      }
      s.var = per_sample.n > 0 ? per_sample.m2 / static_cast<double>(per_sample.n) : kNaN;
    } else {
      const Acc& x = acc[std::string(name)];
      s.n = x.n;
      s.mean = x.n > 0 ? x.mean : kNaN;
      s.var = x.n > 0 ? x.m2 / static_cast<double>(x.n) : kNaN;
    }
    s.err = s.n > 0 ? std::sqrt(s.var / static_cast<double>(s.n)) : kNaN;
    a.stats.emplace(std::string(name), s);
  }
  return a;
}

ResultEvent jamming_result_of(const JammingAnalysis& a, const JobSpec& spec, double mean_diameter) {
  ResultEvent r;
  const auto classification = parse_classification(a.status);
  if (!classification) throw std::logic_error("analyse_jamming: unknown status '" + a.status + "'");
  r.status = *classification;
  r.reason = a.reason;
  r.converged = a.jammed;
  r.stop = a.jammed ? "jammed" : "max_steps";
  r.stop_reason = a.jammed ? "" : a.reason;
  r.analysis_version = kAnalysisVersion;
  r.transient_found = a.jammed;
  r.transient_steps = a.window_start * spec.run.sample_interval;
  r.steady_samples = a.jammed ? a.rows - a.window_start : 0;
  r.mean_diameter = finite_or_none(mean_diameter);
  // Every observable of a shear result is present; those of a flow (I, mu, ...) are null.
  for (std::string_view name : kStatObservables) {
    ResultStat stat;
    stat.n = 0;
    stat.plateau = false;
    if (const auto it = a.stats.find(name); it != a.stats.end()) {
      stat.mean = finite_or_none(it->second.mean);
      stat.var = finite_or_none(it->second.var);
      stat.err = finite_or_none(it->second.err);
      stat.n = it->second.n;
      stat.n_eff = finite_or_none(static_cast<double>(it->second.n));
    }
    r.stats.emplace(std::string(name), stat);
  }
  r.jamming = JammingVerdict{finite_or_none(a.last.ke_ratio), finite_or_none(a.last.rate),
                             finite_or_none(a.last.pressure_dev), spec.run.jamming};
  return r;
}

}  // namespace rheo
