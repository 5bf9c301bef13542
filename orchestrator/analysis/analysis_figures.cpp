// analysis_figures: the figures of a campaign's analysis: the rheology, the per-point
// observables, Z - Z_J, the fluctuation scaling and the fit parameters.
#include <algorithm>
#include <cmath>
#include <map>

#include "cell_text.hpp"
#include "report_figures.hpp"
#include "rheo/util/encode.hpp"
#include "state_groups.hpp"

namespace rheo::analysis_detail {
namespace {

// The paper's hard-sphere limit of Z - Z_J: -2.592 (P^-1/2 I)^0.2861 (its Supplemental).
constexpr double kPaperZhatHardA = -2.592;
constexpr double kPaperZhatHardAlpha = 0.2861;

struct StateKey {
  double P;
  long long N;
};

// The points of each (P, N) state, in P then N order.
std::vector<std::pair<StateKey, std::vector<const PointRow*>>> by_state(
    const std::vector<PointRow>& points) {
  std::vector<RheologyPoint> fit_points;
  fit_points.reserve(points.size());
  for (const auto& p : points) fit_points.push_back(p.fit);
  std::vector<std::pair<StateKey, std::vector<const PointRow*>>> out;
  for (const auto& grp : group_by_state(fit_points)) {
    std::vector<const PointRow*> rows;
    for (std::size_t i : grp.indices) rows.push_back(&points[i]);
    std::sort(rows.begin(), rows.end(),
              [](const PointRow* a, const PointRow* b) { return a->fit.I < b->fit.I; });
    out.push_back({{grp.P, grp.N}, rows});
  }
  return out;
}

const StateFit* pooled_fit(const std::vector<StateFit>& fits) {
  for (const StateFit& f : fits)
    if (f.pooled) return &f;
  return nullptr;
}

std::string curve_block(const PowerLawFit& pl, double sign, double lo, double hi, bool shifted) {
  std::string out;
  for (int k = 0; k < 60; ++k) {
    const double I = std::exp(std::log(lo) + (std::log(hi) - std::log(lo)) * k / 59.0);
    const double term = pl.A * std::pow(I, pl.alpha);
    out += data_number(I) + " " + data_number(shifted ? term : pl.c + sign * term) + "\n";
  }
  return out;
}

// mu(I) or phi(I) with fitted curves; SHIFTED: mu - mu_c or phi_c - phi on log-log axes.
Figure rheology_figure(const std::string& name, const CampaignAnalysis& a, const FigureStyles& st,
                       bool is_mu, bool shifted, const std::string& I_label) {
  Figure f;
  f.name = name;
  const std::string y = is_mu ? "μ" : "φ";
  const std::string yc = is_mu ? "μ_c" : "φ_c";
  f.title = shifted ? (is_mu ? y + " - " + yc : yc + " - " + y) + " vs " + I_label
                    : y + "(" + I_label + ")";
  Panel p;
  p.setup = "set logscale x\nset format x '10^{%T}'\nset xlabel " + util::gnuplot_string(I_label) +
            "\nset ylabel " +
            util::gnuplot_string(shifted ? (is_mu ? y + " - " + yc : yc + " - " + y) : y) + "\n";
  if (shifted) p.setup += "set logscale y\nset format y '10^{%T}'\n";
  const double sign = is_mu ? 1.0 : -1.0;
  for (const auto& [key, rows] : by_state(a.points)) {
    const StateFit* fit = find_state_fit(a.free_fits, key.P, key.N);
    const PowerLawFit* pl = fit ? (is_mu ? &fit->mu : &fit->phi) : nullptr;
    if (shifted && !(pl && pl->ok)) continue;
    for (int usable = 1; usable >= 0; --usable) {
      std::string block;
      for (const PointRow* r : rows) {
        if (r->fit.usable != (usable == 1)) continue;
        const double v = is_mu ? r->fit.mu : r->fit.phi;
        const double e = is_mu ? r->fit.mu_err : r->fit.phi_err;
        // The I axis is logarithmic: I <= 0 cannot be drawn (write_report says how many).
        if (!(r->fit.I > 0) || !std::isfinite(r->fit.I) || !std::isfinite(v)) continue;
        double yv = v;
        if (shifted) {
          yv = is_mu ? v - pl->c : pl->c - v;
          if (!(yv > 0) || !(r->fit.I > 0)) continue;
        }
        block += data_number(r->fit.I) + " " + data_number(yv) + " " +
                 data_number(std::isfinite(r->fit.I_err) ? r->fit.I_err : 0) + " " +
                 data_number(std::isfinite(e) ? e : 0) + "\n";
      }
      if (block.empty()) continue;
      const int b = f.add_block(block);
      p.clauses.push_back(f.at(b) + " using 1:2:3:4 with xyerrorbars lc rgb '" + st.color(key.N) +
                          "' pt " + std::to_string(st.point(key.P, usable == 1)) + " ps 0.8 " +
                          (usable ? "title " + util::gnuplot_string(state_label(key.P, key.N))
                                  : std::string("notitle")));
    }
    if (pl && pl->ok && (!shifted || pl->A > 0)) {
      const int b = f.add_block(curve_block(*pl, sign, fit->I_min, fit->I_max, shifted));
      p.clauses.push_back(f.at(b) + " using 1:2 with lines lc rgb '" + st.color(key.N) +
                          "' lw 1.2 notitle");
    }
  }
  if (const StateFit* pooled = pooled_fit(a.free_fits)) {
    const PowerLawFit& pl = is_mu ? pooled->mu : pooled->phi;
    if (pl.ok && !shifted) {
      const int b = f.add_block(curve_block(pl, sign, pooled->I_min, pooled->I_max, false));
      p.clauses.push_back(
          f.at(b) + " using 1:2 with lines lc rgb 'black' dt 2 lw 2 title " +
          util::gnuplot_string("pooled P < " +
                               finite_g(a.options.fit.pooled_P_max.value_or(pooled->P), 3)));
    }
  }
  if (!shifted && !p.clauses.empty()) {
    p.setup += "set arrow from " + data_number(a.options.fit.I_min) + ", graph 0 to " +
               data_number(a.options.fit.I_min) + ", graph 1 nohead dt 3 lc rgb 'gray40'\n";
    p.setup += "set arrow from " + data_number(a.options.fit.I_max) + ", graph 0 to " +
               data_number(a.options.fit.I_max) + ", graph 1 nohead dt 3 lc rgb 'gray40'\n";
  }
  f.panels.push_back(p);
  f.caption = shifted ? "Shifted by each state's fitted critical value (alpha free); only states "
                        "with an ok fit and points above it. Lines: A I<sup>&alpha;</sup>."
                      : "Points: mean over realizations, error bars: their standard errors; open "
                        "symbols: unusable points (a realization arrested, left simple shear or "
                        "did not finish). Lines: per-state fits over the fit window (dotted); "
                        "dashed black: pooled fit.";
  return f;
}

// Y(I) of a per-point observable with error bars (N1/P, N0/P, Z).
Figure observable_figure(const std::string& name, const std::string& title,
                         const std::string& ylabel, const CampaignAnalysis& a,
                         const FigureStyles& st, double PointRow::*value, double PointRow::*error,
                         const std::string& I_label) {
  Figure f;
  f.name = name;
  f.title = title;
  Panel p;
  p.setup = "set logscale x\nset format x '10^{%T}'\nset xlabel " + util::gnuplot_string(I_label) +
            "\nset ylabel " + util::gnuplot_string(ylabel) + "\n";
  for (const auto& [key, rows] : by_state(a.points)) {
    for (int usable = 1; usable >= 0; --usable) {
      std::string block;
      for (const PointRow* r : rows) {
        if (r->fit.usable != (usable == 1)) continue;
        const double v = r->*value, e = r->*error;
        if (!(r->fit.I > 0) || !std::isfinite(v)) continue;
        block += data_number(r->fit.I) + " " + data_number(v) + " " +
                 data_number(std::isfinite(e) ? e : 0) + "\n";
      }
      if (block.empty()) continue;
      const int b = f.add_block(block);
      p.clauses.push_back(f.at(b) + " using 1:2:3 with yerrorbars lc rgb '" + st.color(key.N) +
                          "' pt " + std::to_string(st.point(key.P, usable == 1)) + " ps 0.8 " +
                          (usable ? "title " + util::gnuplot_string(state_label(key.P, key.N))
                                  : std::string("notitle")));
    }
  }
  f.panels.push_back(p);
  f.caption = "Mean over realizations with standard errors; open symbols: unusable points.";
  return f;
}

// Each state's Z_J as a dashed line across the I range of its points (on the Z vs I figure).
void add_jamming_lines(Figure& f, const CampaignAnalysis& a, const FigureStyles& st) {
  Panel& p = f.panels.back();
  for (const auto& [key, rows] : by_state(a.points)) {
    // An init-capture, not the binding itself: clang 14 (clang-tidy) cannot capture bindings.
    const auto j = std::find_if(a.jamming.begin(), a.jamming.end(), [&state = key](const auto& r) {
      return r.N == state.N && same_pressure(r.P, state.P);
    });
    if (j == a.jamming.end() || !std::isfinite(j->Z_J)) continue;
    double lo = 0, hi = 0;
    for (const PointRow* r : rows) {
      if (!(r->fit.I > 0)) continue;
      lo = lo > 0 ? std::min(lo, r->fit.I) : r->fit.I;
      hi = std::max(hi, r->fit.I);
    }
    if (!(lo > 0)) continue;
    const int b = f.add_block(data_number(lo) + " " + data_number(j->Z_J) + "\n" + data_number(hi) +
                              " " + data_number(j->Z_J) + "\n");
    p.clauses.push_back(f.at(b) + " using 1:2 with lines lc rgb '" + st.color(key.N) +
                        "' dt 2 lw 1.2 notitle");
  }
  f.caption += " Dashed: each state's jamming reference Z_J (isotropic jobs; the jamming table).";
}

// Z - Z_J(P, N) against P^-1/2 I with the per-state fits A_Z x^alpha_Z and the paper's
// hard-sphere limit.
Figure zhat_figure(const CampaignAnalysis& a, const FigureStyles& st, const std::string& I_label) {
  Figure f;
  f.name = "Zhat";
  f.title = "Z - Z_J vs P^{-1/2} " + I_label;
  Panel p;
  p.setup = "set logscale x\nset format x '10^{%T}'\nset xlabel " +
            util::gnuplot_string("P^{-1/2} " + I_label) + "\nset ylabel 'Z - Z_J'\n";
  double lo = 0, hi = 0;
  for (const auto& [key, rows] : by_state(a.points)) {
    const auto z = std::find_if(
        a.zhat_fits.begin(), a.zhat_fits.end(),
        [&state = key](const ZhatFit& r) { return r.N == state.N && same_pressure(r.P, state.P); });
    if (z == a.zhat_fits.end() || !std::isfinite(z->Z_J)) continue;
    for (int usable = 1; usable >= 0; --usable) {
      std::string block;
      for (const PointRow* r : rows) {
        if (r->fit.usable != (usable == 1) || !(r->fit.I > 0) || !std::isfinite(r->Z)) continue;
        const double x = zhat_x(key.P, r->fit.I);
        lo = lo > 0 ? std::min(lo, x) : x;
        hi = std::max(hi, x);
        block += data_number(x) + " " + data_number(r->Z - z->Z_J) + " " +
                 data_number(std::isfinite(r->Z_err) ? r->Z_err : 0) + "\n";
      }
      if (block.empty()) continue;
      p.clauses.push_back(f.at(f.add_block(block)) + " using 1:2:3 with yerrorbars lc rgb '" +
                          st.color(key.N) + "' pt " + std::to_string(st.point(key.P, usable == 1)) +
                          " ps 0.8 " +
                          (usable ? "title " + util::gnuplot_string(state_label(key.P, key.N))
                                  : std::string("notitle")));
    }
    if (z->ok) {
      std::string curve;
      for (int k = 0; k < 60; ++k) {
        const double x =
            std::exp(std::log(z->x_min) + (std::log(z->x_max) - std::log(z->x_min)) * k / 59.0);
        curve += data_number(x) + " " + data_number(z->fit.A * std::pow(x, z->fit.alpha)) + "\n";
      }
      p.clauses.push_back(f.at(f.add_block(curve)) + " using 1:2 with lines lc rgb '" +
                          st.color(key.N) + "' lw 1.2 notitle");
    }
  }
  if (hi > 0) {
    std::string curve;
    for (int k = 0; k < 60; ++k) {
      const double x = std::exp(std::log(lo) + (std::log(hi) - std::log(lo)) * k / 59.0);
      curve += data_number(x) + " " +
               data_number(kPaperZhatHardA * std::pow(x, kPaperZhatHardAlpha)) + "\n";
    }
    p.clauses.push_back(f.at(f.add_block(curve)) +
                        " using 1:2 with lines lc rgb 'black' dt 2 lw 1.5 title "
                        "'paper, P → 0: -2.592 x^{0.2861}'");
  }
  f.panels.push_back(p);
  f.caption =
      "The distance of Z from each state's jamming reference Z_J(P, N) against the "
      "pressure-scaled inertial number (the paper's Z-hat). Lines: per-state fits A_Z "
      "(P<sup>-1/2</sup> I)<sup>alpha_Z</sup>; dashed black: the paper's hard-sphere limit. "
      "States without isotropic jobs are left out.";
  return f;
}

Figure fluctuation_figure(const ScalingExponents& ex, const CampaignAnalysis& a,
                          const FigureStyles& st, const std::string& I_label) {
  Figure f;
  f.name = "variance_" + ex.property;
  const std::string lab = ex.label == "shear rate" ? "shear rate" : ex.label;
  f.title = "Δ" + lab + " normalised: N^{" + finite_g(ex.a, 3) + "} P^{" + finite_g(ex.b, 3) +
            "} Δ vs P^{" + finite_g(ex.c, 3) + "} " + I_label;
  if (ex.label == "phi") f.title = "Δφ normalised";
  if (ex.label == "tau") f.title = "Δτ normalised";
  Panel p;
  p.setup = "set logscale xy\nset format x '10^{%T}'\nset format y '10^{%T}'\nset xlabel " +
            util::gnuplot_string("P^{" + finite_g(ex.c, 3) + "} " + I_label) + "\nset ylabel " +
            util::gnuplot_string("N^{" + finite_g(ex.a, 3) + "} P^{" + finite_g(ex.b, 3) + "} Δ") +
            "\n";
  const auto it = a.fluctuation_points.find(ex.property);
  double xmin = INFINITY, xmax = 0;
  if (it != a.fluctuation_points.end()) {
    std::map<std::pair<double, long long>, std::pair<std::string, std::string>> blocks;
    std::vector<std::pair<double, long long>> order;
    for (const auto& fp : it->second) {
      const double x = scaled_x(fp, ex), y = scaled_y(fp, ex);
      if (!(x > 0) || !(y > 0) || !std::isfinite(x) || !std::isfinite(y)) continue;
      const std::pair<double, long long> key{fp.P, fp.N};
      if (!blocks.count(key)) order.push_back(key);
      (fp.usable ? blocks[key].first : blocks[key].second) +=
          data_number(x) + " " + data_number(y) + "\n";
      if (fp.usable || a.options.fluctuations.include_unusable) {
        xmin = std::min(xmin, x);
        xmax = std::max(xmax, x);
      }
    }
    std::sort(order.begin(), order.end());
    for (const auto& key : order) {
      const auto& [good, bad] = blocks[key];
      if (!good.empty())
        p.clauses.push_back(f.at(f.add_block(good)) + " using 1:2 with points lc rgb '" +
                            st.color(key.second) + "' pt " +
                            std::to_string(st.point(key.first, true)) + " ps 0.8 title " +
                            util::gnuplot_string(state_label(key.first, key.second)));
      if (!bad.empty())
        p.clauses.push_back(f.at(f.add_block(bad)) + " using 1:2 with points lc rgb '" +
                            st.color(key.second) + "' pt " +
                            std::to_string(st.point(key.first, false)) + " ps 0.8 notitle");
    }
  }
  for (const auto& fit : a.fluctuation_fits) {
    if (fit.property != ex.property || !fit.ok || !(xmax > 0)) continue;
    // The fitted x range: points with I in [I_lo, I_hi).
    double lo = INFINITY, hi = 0;
    for (const auto& fp : it->second) {
      if (!(fp.I >= fit.I_lo && fp.I < fit.I_hi)) continue;
      if (!fp.usable && !a.options.fluctuations.include_unusable) continue;
      const double x = scaled_x(fp, ex);
      if (x > 0 && std::isfinite(x) && scaled_y(fp, ex) > 0) {
        lo = std::min(lo, x);
        hi = std::max(hi, x);
      }
    }
    if (!(hi > lo)) continue;
    std::string block;
    for (int k = 0; k < 2; ++k) {
      const double x = k ? hi : lo;
      block += data_number(x) + " " +
               data_number(std::pow(10.0, fit.log10_K) * std::pow(x, fit.d)) + "\n";
    }
    const std::string dt = fit.range == "all" ? "1" : fit.range == "low" ? "4" : "2";
    p.clauses.push_back(f.at(f.add_block(block)) + " using 1:2 with lines lc rgb 'black' lw 2 dt " +
                        dt + " title " +
                        util::gnuplot_string(fit.range + ": d = " + finite_g(fit.d, 3) + " +/- " +
                                             finite_g(fit.d_err, 2)));
  }
  f.panels.push_back(p);
  f.caption = "Variance &Delta; of " + util::html_escape(ex.label) +
              " (mean over done realizations of the steady-state variance), normalised with "
              "the paper's a = " +
              finite_g(ex.a) + ", b = " + finite_g(ex.b) + ", c = " + finite_g(ex.c) +
              "; black lines: power-law fits (solid: whole range, dash-dotted: low, dashed: "
              "high range); open symbols: unusable points (not fitted).";
  return f;
}

Figure fit_parameter_figure(const CampaignAnalysis& a, const FigureStyles& st) {
  Figure f;
  f.name = "fit_parameters";
  f.title = "fit parameters vs N (α free)";
  f.width = 1200;
  f.height = 760;
  f.rows = 2;
  f.cols = 3;
  struct Param {
    const char* label;
    bool mu;
    int which;
  };
  const Param params[] = {{"μ_c", true, 0},  {"A_μ", true, 1},  {"α_μ", true, 2},
                          {"φ_c", false, 0}, {"A_φ", false, 1}, {"α_φ", false, 2}};
  for (const Param& prm : params) {
    Panel p;
    p.setup = "set logscale x\nset xlabel 'N'\nset ylabel " + util::gnuplot_string(prm.label) +
              "\nset key inside top right font ',7'\nset offsets graph 0.05, graph 0.05, graph "
              "0.05, graph 0.05\n";
    for (double P : st.Ps) {
      std::string block;
      for (const StateFit& sf : a.free_fits) {
        if (sf.pooled || !same_pressure(sf.P, P)) continue;
        const PowerLawFit& pl = prm.mu ? sf.mu : sf.phi;
        if (!pl.ok) continue;
        const double v = prm.which == 0 ? pl.c : prm.which == 1 ? pl.A : pl.alpha;
        const double e = prm.which == 0 ? pl.c_err : prm.which == 1 ? pl.A_err : pl.alpha_err;
        block += std::to_string(sf.N) + " " + data_number(v) + " " + data_number(e) + "\n";
      }
      if (block.empty()) continue;
      p.clauses.push_back(f.at(f.add_block(block)) + " using 1:2:3 with yerrorlines lc rgb '" +
                          st.pressure_color(P) + "' pt " + std::to_string(st.point(P)) + " title " +
                          util::gnuplot_string("P=" + finite_g(P, 3)));
    }
    f.panels.push_back(p);
  }
  f.caption =
      "Per-state fit parameters (alpha free) with their 1-sigma errors, one curve per "
      "pressure (symbol shape as in the other figures).";
  return f;
}

}  // namespace

std::vector<Figure> analysis_figures(const CampaignAnalysis& a, const FigureStyles& st,
                                     const std::string& I_label) {
  std::vector<Figure> figures;
  figures.push_back(rheology_figure("mu_I", a, st, true, false, I_label));
  figures.push_back(rheology_figure("phi_I", a, st, false, false, I_label));
  figures.push_back(rheology_figure("mu_shifted", a, st, true, true, I_label));
  figures.push_back(rheology_figure("phi_shifted", a, st, false, true, I_label));
  figures.push_back(observable_figure("N1_P_I", "N_1/P vs " + I_label, "N_1/P", a, st,
                                      &PointRow::N1_P, &PointRow::N1_P_err, I_label));
  figures.push_back(observable_figure("N0_P_I", "N_0/P vs " + I_label, "N_0/P", a, st,
                                      &PointRow::N0_P, &PointRow::N0_P_err, I_label));
  figures.push_back(observable_figure("Z_I", "Z vs " + I_label, "Z", a, st, &PointRow::Z,
                                      &PointRow::Z_err, I_label));
  add_jamming_lines(figures.back(), a, st);
  figures.push_back(zhat_figure(a, st, I_label));
  for (const auto& ex : paper_scaling_exponents())
    figures.push_back(fluctuation_figure(ex, a, st, I_label));
  figures.push_back(fit_parameter_figure(a, st));
  return figures;
}

std::string unplotted_points_warning(const CampaignAnalysis& a) {
  std::size_t unplotted = 0;
  for (const auto& p : a.points) unplotted += !(p.fit.I > 0);
  if (unplotted == 0) return "";
  return std::to_string(unplotted) + " point" + (unplotted == 1 ? "" : "s") +
         " with I <= 0 (or not a number) are left out of the figures' logarithmic I axes; the "
         "points table lists them";
}

}  // namespace rheo::analysis_detail
