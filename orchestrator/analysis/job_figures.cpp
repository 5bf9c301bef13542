// The figures of the campaign's jobs: time series, status maps and the arrest boundary.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include "cell_text.hpp"
#include "report_figures.hpp"
#include "rheo/placement_role.hpp"
#include "rheo/util/encode.hpp"
#include "state_groups.hpp"

namespace rheo::analysis_detail {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const char* status_color(JobStatus s) {
  switch (s) {
    case JobStatus::done:
      return "#2ca02c";
    case JobStatus::arrested:
      return "#1f77b4";
    case JobStatus::non_simple_shear:
      return "#ff7f0e";
    case JobStatus::not_steady:
      return "#9467bd";
    case JobStatus::box_guard:
      return "#8c564b";
    case JobStatus::failed:
      return "#d62728";
    default:
      return "#7f7f7f";
  }
}

// done runs that did not converge (stopped at max_steps) are shown as not_steady.
std::optional<JobStatus> status_class(const RunRow& r) {
  if (r.job_status == JobStatus::done && !r.converged) return JobStatus::not_steady;
  return r.job_status;
}

}  // namespace

Figure series_figure(const JobSeries& series, const FigureStyles& st, const std::string& I_label) {
  const RunRow& r = series.run;
  const std::vector<SeriesSample>& samples = series.samples;
  Figure f;
  f.name = "series_" + r.job_id;
  f.title = "job " + r.job_id + ": " + state_label(r.P, r.N) + " μ_{ext}=" + finite_g(r.mu_ext, 4) +
            " r=" + std::to_string(r.realization) + " (" + r.status + ")";
  f.width = 900;
  f.height = 900;
  f.rows = 4;
  std::string block;
  const std::size_t stride = std::max<std::size_t>(1, samples.size() / 4000);
  for (std::size_t k = 0; k < samples.size(); k += stride) {
    const SeriesSample& s = samples[k];
    block += data_number(s.time) + " " + data_number(s.I) + " " + data_number(s.mu) + " " +
             data_number(s.phi) + " " + data_number(s.Z) + "\n";
  }
  if (samples.empty()) {
    for (int k = 0; k < 4; ++k) f.panels.emplace_back();
  } else {
    const int b = f.add_block(block);
    const char* labels[] = {"", "μ", "φ", "Z"};
    // I on a logarithmic axis only when some sample has I > 0 (else gnuplot fails: "all
    // points y value undefined").
    bool positive_I = false;
    for (const SeriesSample& s : samples) positive_I = positive_I || s.I > 0;
    for (int k = 0; k < 4; ++k) {
      Panel p;
      p.setup = "unset key\nset xlabel 't'\nset ylabel " +
                util::gnuplot_string(k == 0 ? I_label : std::string(labels[k])) + "\n" +
                (k == 0 && positive_I ? "set logscale y\nset format y '10^{%T}'\n" : "");
      p.clauses.push_back(f.at(b) + " using 1:" + std::to_string(k + 2) + " with lines lc rgb '" +
                          st.color(r.N) + "'");
      f.panels.push_back(p);
    }
  }
  f.caption =
      "Time series from the samples table (" + std::to_string(samples.size()) + " samples).";
  return f;
}

std::vector<Figure> status_figures(const std::vector<RunRow>& runs, const FigureStyles& st) {
  std::vector<Figure> figures;
  for (double P : st.Ps) {
    Figure f;
    f.name = "status_P" + std::to_string(st.p_index(P));
    f.title = "status map at P = " + finite_g(P, 3);
    f.width = 760;
    f.height = 520;
    Panel p;
    p.setup =
        "set logscale x\nset xlabel 'N'\nset ylabel 'μ_{ext}'\n"
        "set offsets graph 0.08, graph 0.08, graph 0.08, graph 0.08\n";
    std::map<JobStatus, std::string> blocks;
    for (const RunRow& r : runs) {
      if (!same_pressure(r.P, P) || !r.shear) continue;
      const std::optional<JobStatus> shown = status_class(r);
      if (!shown) continue;  // a status that is none (a crafted database): not plotted
      const double jitter = 1.0 + 0.06 * (r.realization - 1);
      blocks[*shown] +=
          data_number(static_cast<double>(r.N) * jitter) + " " + data_number(r.mu_ext) + "\n";
    }
    for (JobStatus s :
         {JobStatus::done, JobStatus::arrested, JobStatus::non_simple_shear, JobStatus::not_steady,
          JobStatus::box_guard, JobStatus::failed, JobStatus::pending, JobStatus::running}) {
      const auto it = blocks.find(s);
      if (it == blocks.end()) continue;
      const std::string name(to_string(s));
      p.clauses.push_back(f.at(f.add_block(it->second)) + " using 1:2 with points lc rgb '" +
                          status_color(s) + "' pt 7 ps 1.1 title " + util::gnuplot_string(name) +
                          " noenhanced");
    }
    f.panels.push_back(p);
    f.caption =
        "Every run at this pressure (realizations side by side). not_steady: done but "
        "stopped at max_steps before its steady-state criteria held.";
    figures.push_back(f);
  }
  return figures;
}

std::vector<Figure> arrest_boundary_figures(const std::vector<PlacementRecord>& targets) {
  // mu_c,arrest(N) per pressure beside Peyneau and Roux's fit 0.091 + 2.87 N^-1/2.
  Figure f;
  f.name = "arrest_boundary";
  f.title = "arrest boundary μ_{c,arrest} vs N";
  f.width = 760;
  f.height = 520;
  Panel p;
  p.setup =
      "set logscale x\nset xlabel 'N'\nset ylabel 'μ_{c,arrest}'\n"
      "set offsets graph 0.08, graph 0.08, graph 0.1, graph 0.1\n";
  std::map<double, std::string> by_P;
  double N_min = 0, N_max = 0;
  for (const PlacementRecord& r : targets) {
    if (r.kind != kArrestBoundaryKind || r.status != PlacementStatus::reached) continue;
    const auto N = static_cast<double>(r.N);
    by_P[r.P] += data_number(N) + " " + data_number(r.mu_ext.value_or(kNaN)) + " " +
                 data_number(r.lo.value_or(kNaN)) + " " + data_number(r.hi.value_or(kNaN)) + "\n";
    N_min = N_min == 0 ? N : std::min(N_min, N);
    N_max = std::max(N_max, N);
  }
  if (by_P.empty()) return {};
  for (const auto& [P, block] : by_P) {
    p.clauses.push_back(f.at(f.add_block(block)) +
                        " using 1:2:3:4 with yerrorbars pt 7 ps 1.1 title " +
                        util::gnuplot_string("P = " + finite_g(P, 3)));
  }
  std::string curve;
  const double lo = 0.7 * N_min, hi = 1.4 * N_max;
  for (int k = 0; k <= 40; ++k) {
    const double N = lo * std::pow(hi / lo, k / 40.0);
    curve += data_number(N) + " " + data_number(0.091 + 2.87 / std::sqrt(N)) + "\n";
  }
  p.clauses.push_back(f.at(f.add_block(curve)) +
                      " using 1:2 with lines lc rgb '#555555' dt 2 title "
                      "'Peyneau-Roux 0.091 + 2.87 N^{-1/2}'");
  f.panels.push_back(p);
  f.caption =
      "Bisection of the arrest boundary (<code>arrest_boundary</code> states): the midpoint of "
      "the final bracket [largest arrested, smallest flowing mu_ext] with the bracket as "
      "error bar; a mu_ext is arrested when any realization arrests. Dashed: the finite-size "
      "fit of Peyneau and Roux that the paper quotes.";
  return {f};
}

}  // namespace rheo::analysis_detail
