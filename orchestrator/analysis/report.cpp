// write_report: the static report folder (index.html, gnuplot figures as SVG and PNG, CSV
// tables) of one campaign, from a database opened read-only.
#include "rheo/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "gnuplot_script.hpp"
#include "rheo/output_file.hpp"
#include "rheo/store.hpp"
#include "rheo/util/encode.hpp"
#include "rheo/version.hpp"
#include "state_groups.hpp"

namespace rheo {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The paper's hard-sphere limit of Z - Z_J: -2.592 (P^-1/2 I)^0.2861 (its Supplemental).
constexpr double kPaperZhatHardA = -2.592;
constexpr double kPaperZhatHardAlpha = 0.2861;

const char* const kColors[] = {"#17becf", "#d62728", "#ff7f0e", "#1f77b4", "#e377c2",
                               "#2ca02c", "#9467bd", "#8c564b", "#7f7f7f", "#bcbd22"};
// Filled point types (circle, square, diamond, triangle, inverted triangle, pentagon); the
// open variant of each is one less.
const int kFilledPointTypes[] = {7, 5, 13, 9, 11, 15};

std::string g(double v, int digits = 12) {
  if (!std::isfinite(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string dat(double v) {
  if (!std::isfinite(v)) return "NaN";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string html_escape(const std::string& s) {
  return util::html_escape(s);
}

std::string csv_cell(const std::string& s) {
  return util::csv_field(s);
}

// Titles and labels: control characters replaced (a newline would start a gnuplot command).
std::string gp_quote(const std::string& s) {
  return util::gnuplot_string(s);
}

/// Whether NAME can be a file name in the report folder as it is: 1 to 128 of [A-Za-z0-9._-],
/// not starting with '.'.
bool is_plain_file_name(const std::string& name) {
  if (name.empty() || name.size() > 128 || name.front() == '.') return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
           c == '_' || c == '-';
  });
}

/// The marker of a folder `report` wrote: a later report may replace its files.
constexpr const char* kReportMarker = ".rheosweep-report";

/// Writes one output file of the report: never onto the database (or its companions), and in
/// one rename, so a symbolic link at the name is replaced, not written through.
void write_file(const fs::path& path, const std::string& text, const fs::path& db) {
  refuse_database_output(path, db);
  replace_output_file(path, text);
}

/// Refuses OUT unless it is absent, an empty folder or a folder an earlier report wrote: the
/// report's files (points.csv, index.html, ...) would replace same-named files of the user's.
void refuse_foreign_folder(const fs::path& out) {
  std::error_code ec;
  const auto status = fs::symlink_status(out, ec);
  if (ec || !fs::exists(status)) return;
  if (!fs::is_directory(fs::status(out, ec)))
    throw OutputRefused("--out " + out.string() + ": exists and is not a folder");
  if (fs::exists(out / kReportMarker, ec)) return;
  {
    // A report of a rheosweep from before the marker: its index.html says what it is.
    std::ifstream index(out / "index.html", std::ios::binary);
    std::string head(512, '\0');
    index.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<std::size_t>(index.gcount()));
    if (head.rfind("<!DOCTYPE html>", 0) == 0 &&
        head.find("<title>rheosweep report: ") != std::string::npos)
      return;
  }
  if (fs::directory_iterator(out, ec) == fs::directory_iterator()) return;  // empty
  throw OutputRefused("--out " + out.string() +
                      ": is a folder with files that no `rheosweep report` wrote (no " +
                      kReportMarker +
                      " in it); expected a new or empty folder, or an earlier report's: its "
                      "files of the same names would be replaced");
}

double num(const json& cell) {
  return cell.is_number() ? cell.get<double>() : kNaN;
}

std::string str(const json& cell) {
  if (cell.is_string()) return cell.get<std::string>();
  if (cell.is_null()) return "";
  return cell.dump();
}

// --- tables ---------------------------------------------------------------------------------

struct Table {
  std::string name;  // file stem: NAME.csv
  std::string title;
  std::string caption;  // HTML
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;  // raw CSV values
  std::vector<std::vector<std::string>> html;  // display cells (escaped HTML); empty: rows
  bool show_html = true;
};

std::string table_csv(const Table& t) {
  std::string out;
  for (std::size_t k = 0; k < t.columns.size(); ++k) out += (k ? "," : "") + csv_cell(t.columns[k]);
  out += "\n";
  for (const auto& r : t.rows) {
    for (std::size_t k = 0; k < r.size(); ++k) out += (k ? "," : "") + csv_cell(r[k]);
    out += "\n";
  }
  return out;
}

std::string pm(double v, double e) {
  if (!std::isfinite(v)) return "&ndash;";
  std::string s = g(v, 4);
  if (std::isfinite(e) && e > 0) s += " &plusmn; " + g(e, 2);
  return s;
}

// --- figures --------------------------------------------------------------------------------

struct Panel {
  std::string setup;                 // gnuplot commands before plot
  std::vector<std::string> clauses;  // "data index K using ... with ..." pieces
};

struct Figure {
  std::string name, title, caption;
  int width = 900, height = 620;
  int rows = 1, cols = 1;
  std::string data;  // blocks separated by two blank lines
  int blocks = 0;
  std::vector<Panel> panels;

  int add_block(const std::string& text) {
    data += "# block " + std::to_string(blocks) + "\n" + text + "\n\n";
    return blocks++;
  }
  std::string at(int block) const { return "data index " + std::to_string(block); }
};

std::string figure_script(const Figure& f) {
  std::ostringstream body;
  if (f.panels.size() > 1)
    body << "set multiplot layout " << f.rows << "," << f.cols << " title " << gp_quote(f.title)
         << "\n";
  for (const Panel& p : f.panels) {
    body << "reset\nset encoding utf8\nset grid lc rgb '#dddddd'\nset key outside right top "
            "box opaque font ',8' spacing 0.9\nset bars small\n";
    if (f.panels.size() == 1) body << "set title " << gp_quote(f.title) << "\n";
    body << p.setup;
    if (p.clauses.empty()) {
      body << "unset logscale\nunset arrow\nset format x '%g'\nset format y '%g'\nunset "
              "xtics\nunset ytics\nset xrange [0:1]\nset yrange [0:1]\nunset key\n"
              "set label 'no data' at graph 0.5, graph 0.5 center\nplot 2 notitle\n";
    } else {
      body << "plot ";
      for (std::size_t k = 0; k < p.clauses.size(); ++k)
        body << (k ? ", \\\n     " : "") << p.clauses[k];
      body << "\n";
    }
  }
  if (f.panels.size() > 1) body << "unset multiplot\n";
  std::ostringstream s;
  s << "# " << util::gnuplot_comment(f.title) << " (rheosweep report). Run: gnuplot "
    << util::gnuplot_comment(f.name) << ".gp (writes the .svg and .png next to it)\n"
    << "script_dir = ''\n"
    << "if (exists('ARG0') && strlen(ARG0) > 0) {\n"
    << "  do for [k = strlen(ARG0):1:-1] {\n"
    << "    if (script_dir eq '' && ARG0[k:k] eq '/') { script_dir = ARG0[1:k] }\n"
    << "  }\n}\n"
    << "data = script_dir." << util::gnuplot_exact_string(f.name + ".dat", "figure file") << "\n"
    << "set terminal svg size " << f.width << "," << f.height
    << " enhanced font 'Sans,11' background rgb 'white'\n"
    << "set output script_dir." << util::gnuplot_exact_string(f.name + ".svg", "figure file")
    << "\n"
    << body.str() << "set output\n"
    << "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
    << "  set terminal pngcairo size " << f.width << "," << f.height
    << " enhanced font 'Sans,10' background rgb 'white'\n"
    << "} else {\n  set terminal png size " << f.width << "," << f.height << "\n}\n"
    << "set output script_dir." << util::gnuplot_exact_string(f.name + ".png", "figure file")
    << "\n"
    << body.str() << "set output\n";
  return s.str();
}

// --- the campaign's data --------------------------------------------------------------------

struct RunRow {
  std::string job_id, status, reason, kind = "shear";  ///< status, kind: as the database has them
  std::optional<JobStatus> job_status;                 ///< status, when it is one
  bool shear = true;                                   ///< kind is JobKind::shear
  double P = 0, mu_ext = 0, I = 0;
  long long N = 0;
  int realization = 0;
  std::string analysis_version;
};

struct Styles {
  std::vector<double> Ps;
  std::vector<long long> Ns;
  std::size_t p_index(double P) const {
    for (std::size_t k = 0; k < Ps.size(); ++k)
      if (analysis_detail::same_pressure(Ps[k], P)) return k;
    return 0;
  }
  std::size_t n_index(long long N) const {
    for (std::size_t k = 0; k < Ns.size(); ++k)
      if (Ns[k] == N) return k;
    return 0;
  }
  std::string color(long long N) const { return kColors[n_index(N) % std::size(kColors)]; }
  int point(double P, bool filled = true) const {
    const int pt = kFilledPointTypes[p_index(P) % std::size(kFilledPointTypes)];
    return filled ? pt : pt - 1;
  }
  void add(double P, long long N) {
    bool seen = false;
    for (double q : Ps) seen = seen || analysis_detail::same_pressure(q, P);
    if (!seen) Ps.push_back(P);
    if (std::find(Ns.begin(), Ns.end(), N) == Ns.end()) Ns.push_back(N);
  }
  void sort() {
    std::sort(Ps.begin(), Ps.end());
    std::sort(Ns.begin(), Ns.end());
  }
};

std::string state_label(double P, long long N) {
  return "P=" + g(P, 3) + " N=" + std::to_string(N);
}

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
  for (const auto& grp : analysis_detail::group_by_state(fit_points)) {
    std::vector<const PointRow*> rows;
    for (std::size_t i : grp.indices) rows.push_back(&points[i]);
    std::sort(rows.begin(), rows.end(),
              [](const PointRow* a, const PointRow* b) { return a->fit.I < b->fit.I; });
    out.push_back({{grp.P, grp.N}, rows});
  }
  return out;
}

const StateFit* find_fit(const std::vector<StateFit>& fits, double P, long long N) {
  for (const StateFit& f : fits)
    if (!f.pooled && f.N == N && analysis_detail::same_pressure(f.P, P)) return &f;
  return nullptr;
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
    out += dat(I) + " " + dat(shifted ? term : pl.c + sign * term) + "\n";
  }
  return out;
}

// mu(I) or phi(I) with fitted curves; SHIFTED: mu - mu_c or phi_c - phi on log-log axes.
Figure rheology_figure(const std::string& name, const CampaignAnalysis& a, const Styles& st,
                       bool is_mu, bool shifted, const std::string& I_label) {
  Figure f;
  f.name = name;
  const std::string y = is_mu ? "μ" : "φ";
  const std::string yc = is_mu ? "μ_c" : "φ_c";
  f.title = shifted ? (is_mu ? y + " - " + yc : yc + " - " + y) + " vs " + I_label
                    : y + "(" + I_label + ")";
  Panel p;
  p.setup = "set logscale x\nset format x '10^{%T}'\nset xlabel " + gp_quote(I_label) +
            "\nset ylabel " + gp_quote(shifted ? (is_mu ? y + " - " + yc : yc + " - " + y) : y) +
            "\n";
  if (shifted) p.setup += "set logscale y\nset format y '10^{%T}'\n";
  const double sign = is_mu ? 1.0 : -1.0;
  for (const auto& [key, rows] : by_state(a.points)) {
    const StateFit* fit = find_fit(a.free_fits, key.P, key.N);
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
        block += dat(r->fit.I) + " " + dat(yv) + " " +
                 dat(std::isfinite(r->fit.I_err) ? r->fit.I_err : 0) + " " +
                 dat(std::isfinite(e) ? e : 0) + "\n";
      }
      if (block.empty()) continue;
      const int b = f.add_block(block);
      p.clauses.push_back(
          f.at(b) + " using 1:2:3:4 with xyerrorbars lc rgb '" + st.color(key.N) + "' pt " +
          std::to_string(st.point(key.P, usable == 1)) + " ps 0.8 " +
          (usable ? "title " + gp_quote(state_label(key.P, key.N)) : std::string("notitle")));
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
          gp_quote("pooled P < " + g(a.options.fit.pooled_P_max.value_or(pooled->P), 3)));
    }
  }
  if (!shifted && !p.clauses.empty()) {
    p.setup += "set arrow from " + dat(a.options.fit.I_min) + ", graph 0 to " +
               dat(a.options.fit.I_min) + ", graph 1 nohead dt 3 lc rgb 'gray40'\n";
    p.setup += "set arrow from " + dat(a.options.fit.I_max) + ", graph 0 to " +
               dat(a.options.fit.I_max) + ", graph 1 nohead dt 3 lc rgb 'gray40'\n";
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
                         const std::string& ylabel, const CampaignAnalysis& a, const Styles& st,
                         double PointRow::*value, double PointRow::*error,
                         const std::string& I_label) {
  Figure f;
  f.name = name;
  f.title = title;
  Panel p;
  p.setup = "set logscale x\nset format x '10^{%T}'\nset xlabel " + gp_quote(I_label) +
            "\nset ylabel " + gp_quote(ylabel) + "\n";
  for (const auto& [key, rows] : by_state(a.points)) {
    for (int usable = 1; usable >= 0; --usable) {
      std::string block;
      for (const PointRow* r : rows) {
        if (r->fit.usable != (usable == 1)) continue;
        const double v = r->*value, e = r->*error;
        if (!(r->fit.I > 0) || !std::isfinite(v)) continue;
        block += dat(r->fit.I) + " " + dat(v) + " " + dat(std::isfinite(e) ? e : 0) + "\n";
      }
      if (block.empty()) continue;
      const int b = f.add_block(block);
      p.clauses.push_back(
          f.at(b) + " using 1:2:3 with yerrorbars lc rgb '" + st.color(key.N) + "' pt " +
          std::to_string(st.point(key.P, usable == 1)) + " ps 0.8 " +
          (usable ? "title " + gp_quote(state_label(key.P, key.N)) : std::string("notitle")));
    }
  }
  f.panels.push_back(p);
  f.caption = "Mean over realizations with standard errors; open symbols: unusable points.";
  return f;
}

// Each state's Z_J as a dashed line across the I range of its points (on the Z vs I figure).
void add_jamming_lines(Figure& f, const CampaignAnalysis& a, const Styles& st) {
  Panel& p = f.panels.back();
  for (const auto& [key, rows] : by_state(a.points)) {
    // An init-capture, not the binding itself: clang 14 (clang-tidy) cannot capture bindings.
    const auto j = std::find_if(a.jamming.begin(), a.jamming.end(), [&state = key](const auto& r) {
      return r.N == state.N && analysis_detail::same_pressure(r.P, state.P);
    });
    if (j == a.jamming.end() || !std::isfinite(j->Z_J)) continue;
    double lo = 0, hi = 0;
    for (const PointRow* r : rows) {
      if (!(r->fit.I > 0)) continue;
      lo = lo > 0 ? std::min(lo, r->fit.I) : r->fit.I;
      hi = std::max(hi, r->fit.I);
    }
    if (!(lo > 0)) continue;
    const int b =
        f.add_block(dat(lo) + " " + dat(j->Z_J) + "\n" + dat(hi) + " " + dat(j->Z_J) + "\n");
    p.clauses.push_back(f.at(b) + " using 1:2 with lines lc rgb '" + st.color(key.N) +
                        "' dt 2 lw 1.2 notitle");
  }
  f.caption += " Dashed: each state's jamming reference Z_J (isotropic jobs; the jamming table).";
}

// Z - Z_J(P, N) against P^-1/2 I with the per-state fits A_Z x^alpha_Z and the paper's
// hard-sphere limit.
Figure zhat_figure(const CampaignAnalysis& a, const Styles& st, const std::string& I_label) {
  Figure f;
  f.name = "Zhat";
  f.title = "Z - Z_J vs P^{-1/2} " + I_label;
  Panel p;
  p.setup = "set logscale x\nset format x '10^{%T}'\nset xlabel " +
            gp_quote("P^{-1/2} " + I_label) + "\nset ylabel 'Z - Z_J'\n";
  double lo = 0, hi = 0;
  for (const auto& [key, rows] : by_state(a.points)) {
    const auto z =
        std::find_if(a.zhat_fits.begin(), a.zhat_fits.end(), [&state = key](const ZhatFit& r) {
          return r.N == state.N && analysis_detail::same_pressure(r.P, state.P);
        });
    if (z == a.zhat_fits.end() || !std::isfinite(z->Z_J)) continue;
    for (int usable = 1; usable >= 0; --usable) {
      std::string block;
      for (const PointRow* r : rows) {
        if (r->fit.usable != (usable == 1) || !(r->fit.I > 0) || !std::isfinite(r->Z)) continue;
        const double x = zhat_x(key.P, r->fit.I);
        lo = lo > 0 ? std::min(lo, x) : x;
        hi = std::max(hi, x);
        block += dat(x) + " " + dat(r->Z - z->Z_J) + " " +
                 dat(std::isfinite(r->Z_err) ? r->Z_err : 0) + "\n";
      }
      if (block.empty()) continue;
      p.clauses.push_back(
          f.at(f.add_block(block)) + " using 1:2:3 with yerrorbars lc rgb '" + st.color(key.N) +
          "' pt " + std::to_string(st.point(key.P, usable == 1)) + " ps 0.8 " +
          (usable ? "title " + gp_quote(state_label(key.P, key.N)) : std::string("notitle")));
    }
    if (z->ok) {
      std::string curve;
      for (int k = 0; k < 60; ++k) {
        const double x =
            std::exp(std::log(z->x_min) + (std::log(z->x_max) - std::log(z->x_min)) * k / 59.0);
        curve += dat(x) + " " + dat(z->fit.A * std::pow(x, z->fit.alpha)) + "\n";
      }
      p.clauses.push_back(f.at(f.add_block(curve)) + " using 1:2 with lines lc rgb '" +
                          st.color(key.N) + "' lw 1.2 notitle");
    }
  }
  if (hi > 0) {
    std::string curve;
    for (int k = 0; k < 60; ++k) {
      const double x = std::exp(std::log(lo) + (std::log(hi) - std::log(lo)) * k / 59.0);
      curve += dat(x) + " " + dat(kPaperZhatHardA * std::pow(x, kPaperZhatHardAlpha)) + "\n";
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

Figure fluctuation_figure(const ScalingExponents& ex, const CampaignAnalysis& a, const Styles& st,
                          const std::string& I_label) {
  Figure f;
  f.name = "variance_" + ex.property;
  const std::string lab = ex.label == "shear rate" ? "shear rate" : ex.label;
  f.title = "Δ" + lab + " normalised: N^{" + g(ex.a, 3) + "} P^{" + g(ex.b, 3) + "} Δ vs P^{" +
            g(ex.c, 3) + "} " + I_label;
  if (ex.label == "phi") f.title = "Δφ normalised";
  if (ex.label == "tau") f.title = "Δτ normalised";
  Panel p;
  p.setup = "set logscale xy\nset format x '10^{%T}'\nset format y '10^{%T}'\nset xlabel " +
            gp_quote("P^{" + g(ex.c, 3) + "} " + I_label) + "\nset ylabel " +
            gp_quote("N^{" + g(ex.a, 3) + "} P^{" + g(ex.b, 3) + "} Δ") + "\n";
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
      (fp.usable ? blocks[key].first : blocks[key].second) += dat(x) + " " + dat(y) + "\n";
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
                            gp_quote(state_label(key.first, key.second)));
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
      block += dat(x) + " " + dat(std::pow(10.0, fit.log10_K) * std::pow(x, fit.d)) + "\n";
    }
    const std::string dt = fit.range == "all" ? "1" : fit.range == "low" ? "4" : "2";
    p.clauses.push_back(f.at(f.add_block(block)) + " using 1:2 with lines lc rgb 'black' lw 2 dt " +
                        dt + " title " +
                        gp_quote(fit.range + ": d = " + g(fit.d, 3) + " +/- " + g(fit.d_err, 2)));
  }
  f.panels.push_back(p);
  f.caption = "Variance &Delta; of " + html_escape(ex.label) +
              " (mean over done realizations of the steady-state variance), normalised with "
              "the paper's a = " +
              g(ex.a) + ", b = " + g(ex.b) + ", c = " + g(ex.c) +
              "; black lines: power-law fits (solid: whole range, dash-dotted: low, dashed: "
              "high range); open symbols: unusable points (not fitted).";
  return f;
}

Figure fit_parameter_figure(const CampaignAnalysis& a, const Styles& st) {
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
    p.setup = "set logscale x\nset xlabel 'N'\nset ylabel " + gp_quote(prm.label) +
              "\nset key inside top right font ',7'\nset offsets graph 0.05, graph 0.05, graph "
              "0.05, graph 0.05\n";
    for (double P : st.Ps) {
      std::string block;
      for (const StateFit& sf : a.free_fits) {
        if (sf.pooled || !analysis_detail::same_pressure(sf.P, P)) continue;
        const PowerLawFit& pl = prm.mu ? sf.mu : sf.phi;
        if (!pl.ok) continue;
        const double v = prm.which == 0 ? pl.c : prm.which == 1 ? pl.A : pl.alpha;
        const double e = prm.which == 0 ? pl.c_err : prm.which == 1 ? pl.A_err : pl.alpha_err;
        block += std::to_string(sf.N) + " " + dat(v) + " " + dat(e) + "\n";
      }
      if (block.empty()) continue;
      p.clauses.push_back(f.at(f.add_block(block)) + " using 1:2:3 with yerrorlines lc rgb '" +
                          std::string(kColors[st.p_index(P) % std::size(kColors)]) + "' pt " +
                          std::to_string(st.point(P)) + " title " + gp_quote("P=" + g(P, 3)));
    }
    f.panels.push_back(p);
  }
  f.caption =
      "Per-state fit parameters (alpha free) with their 1-sigma errors, one curve per "
      "pressure (symbol shape as in the other figures).";
  return f;
}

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
std::optional<JobStatus> status_class(const RunRow& r, bool converged) {
  if (r.job_status == JobStatus::done && !converged) return JobStatus::not_steady;
  return r.job_status;
}

}  // namespace

ReportSummary write_report(const ReportOptions& o) {
  if (!fs::exists(o.db)) throw StoreError(o.db.string() + ": no such database");
  auto store = Store::open(o.db, Store::Mode::read_only);
  ReportSummary summary;
  const auto names = campaign_names(*store);
  if (o.campaign) {
    if (std::find(names.begin(), names.end(), *o.campaign) == names.end())
      throw std::invalid_argument(o.db.string() + ": no campaign named \"" + *o.campaign + "\"");
    summary.campaign = *o.campaign;
  } else if (names.size() == 1) {
    summary.campaign = names[0];
  } else if (names.empty()) {
    throw std::invalid_argument(o.db.string() + ": no campaign has been run");
  } else {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw std::invalid_argument(o.db.string() + " has several campaigns (" + list +
                                "): choose one with --campaign NAME");
  }
  const std::string campaign = summary.campaign;
  const std::string qc = sql_quote(campaign);
  const CampaignAnalysis a = analyse_campaign(*store, campaign, o.analysis);
  const std::string icol = i_column(o.analysis.convention);
  const std::string I_label = o.analysis.convention == IConvention::paper ? "I_{paper}" : "I";

  // Jobs of the campaign (current job set).
  const auto result_columns = store->query("SELECT * FROM results LIMIT 0").columns;
  const bool has_version = std::find(result_columns.begin(), result_columns.end(),
                                     "analysis_version") != result_columns.end();
  const auto job_rows = store->query(
      "SELECT r.job_id, r.P, r.N, r.mu_ext, r.realization, r.status, r.reason, r.converged, r.\"" +
      icol + "\", " + (has_version ? std::string("res.analysis_version") : std::string("NULL")) +
      ", r.kind" + " FROM runs r " +
      (has_version ? "LEFT JOIN results res ON res.job_id = r.job_id " : "") +
      // Membership from campaign_jobs: runs.campaign names one campaign per job (the newest),
      // so a campaign whose jobs a later one shares would list none.
      "WHERE r.job_id IN (SELECT cj.job_id FROM campaign_jobs cj JOIN campaigns c USING "
      "(campaign_id) WHERE c.name = " +
      qc +
      " AND cj.in_campaign = 1) ORDER BY r.P, r.N, r.mu_ext, "
      "r.realization");
  std::vector<RunRow> runs;
  std::map<std::string, int> counts;
  std::map<std::string, int> versions;
  std::vector<bool> converged;
  for (const auto& r : job_rows.rows) {
    RunRow run;
    run.job_id = str(r[0]);
    run.P = num(r[1]);
    run.N = r[2].is_number() ? r[2].get<long long>() : 0;
    run.mu_ext = num(r[3]);
    run.realization = r[4].is_number() ? r[4].get<int>() : 0;
    run.status = str(r[5]);
    run.job_status = parse_job_status(run.status);
    run.reason = str(r[6]);
    converged.push_back(!r[7].is_number() || r[7].get<double>() != 0);
    run.I = num(r[8]);
    if (r[10].is_string()) run.kind = r[10].get<std::string>();
    run.shear = run.kind == to_string(JobKind::shear);
    const bool open_job =
        run.job_status == JobStatus::pending || run.job_status == JobStatus::running;
    if (!open_job && run.job_status != JobStatus::failed) {
      run.analysis_version = has_version ? str(r[9]) : "1";
    }
    if (!run.analysis_version.empty()) ++versions[run.analysis_version];
    ++counts[run.status];
    if (open_job) ++summary.open_jobs;
    runs.push_back(run);
  }

  Styles st;
  for (const auto& p : a.points) st.add(p.fit.P, p.fit.N);
  for (const auto& r : runs) st.add(r.P, r.N);
  st.sort();

  std::error_code ec;
  refuse_foreign_folder(o.out);
  {
    // A database in the folder under a name the report writes (points.csv, index.html, a
    // figure's file): refused before anything is written, not midway.
    const std::string ext = o.db.extension().string();
    const bool report_name = ext == ".csv" || ext == ".gp" || ext == ".dat" || ext == ".svg" ||
                             ext == ".png" || ext == ".html" || ext == ".log" ||
                             o.db.filename() == kReportMarker;
    if (report_name && fs::equivalent(fs::absolute(o.db).parent_path(), o.out, ec))
      throw OutputRefused("--out " + o.out.string() + ": would replace " + o.db.string() +
                          ", which is the database; expected a folder without it");
  }
  fs::create_directories(o.out, ec);
  if (ec) throw std::runtime_error(o.out.string() + ": cannot create directory: " + ec.message());
  write_file(o.out / kReportMarker,
             "A report folder written by `rheosweep report`; a later report replaces its files.\n",
             o.db);
  // Until the real index.html replaces it (last, in one rename), the folder says that it is
  // incomplete: a report killed midway is not taken for a finished one.
  write_file(o.out / "index.html",
             "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
             "<title>rheosweep report: incomplete</title>\n</head>\n<body>\n<p id=\"incomplete\">"
             "This report is incomplete: it is being written, or its writing was interrupted. "
             "Run <code>rheosweep report</code> again.</p>\n</body>\n</html>\n",
             o.db);

  // --- figures ---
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

  // Time series: the chosen jobs, else per state the done run nearest the paper's I ~ 5e-3.
  std::vector<const RunRow*> series;
  if (!o.series_jobs.empty()) {
    for (const auto& id : o.series_jobs) {
      const RunRow* found = nullptr;
      for (const auto& r : runs)
        if (r.job_id == id) found = &r;
      if (!found)
        throw std::invalid_argument("--series " + id + ": no such job in campaign \"" + campaign +
                                    "\"");
      series.push_back(found);
    }
  } else {
    const double target = o.analysis.convention == IConvention::paper ? 5e-3 : 2e-2;
    std::map<std::pair<double, long long>, const RunRow*> best;
    for (const auto& r : runs) {
      if (r.job_status != JobStatus::done || !(r.I > 0)) continue;
      auto& b = best[{r.P, r.N}];
      if (!b || std::abs(std::log(r.I / target)) < std::abs(std::log(b->I / target))) b = &r;
    }
    std::vector<const RunRow*> cands;
    cands.reserve(best.size());
    for (const auto& [k, r] : best) cands.push_back(r);
    std::sort(cands.begin(), cands.end(), [&](const RunRow* x, const RunRow* y) {
      return std::abs(std::log(x->I / target)) < std::abs(std::log(y->I / target));
    });
    for (std::size_t k = 0; k < cands.size() && static_cast<int>(k) < o.max_series; ++k)
      series.push_back(cands[k]);
    std::sort(series.begin(), series.end(), [](const RunRow* x, const RunRow* y) {
      return std::tie(x->P, x->N) < std::tie(y->P, y->N);
    });
  }
  for (const RunRow* r : series) {
    // The job id becomes a file name in OUT: one read from a crafted database ("../../x", a
    // newline) is left out with a warning.
    if (!is_plain_file_name(r->job_id)) {
      summary.warnings.push_back("job id " + util::printable(r->job_id) +
                                 " is not a plain file name (letters, digits, '.', '_', '-'): "
                                 "its time series is left out");
      continue;
    }
    const auto rows =
        store->query("SELECT time, \"" + icol + "\", mu, phi, Z FROM samples WHERE job_id = " +
                     sql_quote(r->job_id) + " ORDER BY step");
    Figure f;
    f.name = "series_" + r->job_id;
    f.title = "job " + r->job_id + ": " + state_label(r->P, r->N) + " μ_{ext}=" + g(r->mu_ext, 4) +
              " r=" + std::to_string(r->realization) + " (" + r->status + ")";
    f.width = 900;
    f.height = 900;
    f.rows = 4;
    std::string block;
    const std::size_t stride = std::max<std::size_t>(1, rows.rows.size() / 4000);
    for (std::size_t k = 0; k < rows.rows.size(); k += stride) {
      const auto& s = rows.rows[k];
      block += dat(num(s[0])) + " " + dat(num(s[1])) + " " + dat(num(s[2])) + " " + dat(num(s[3])) +
               " " + dat(num(s[4])) + "\n";
    }
    if (rows.rows.empty()) {
      summary.warnings.push_back("job " + r->job_id + " has no imported time series");
      for (int k = 0; k < 4; ++k) f.panels.push_back({});
    } else {
      const int b = f.add_block(block);
      const char* labels[] = {"", "μ", "φ", "Z"};
      // I on a logarithmic axis only when some sample has I > 0 (else gnuplot fails: "all
      // points y value undefined").
      bool positive_I = false;
      for (const auto& sample : rows.rows) positive_I = positive_I || num(sample[1]) > 0;
      for (int k = 0; k < 4; ++k) {
        Panel p;
        p.setup = "unset key\nset xlabel 't'\nset ylabel " +
                  gp_quote(k == 0 ? I_label : std::string(labels[k])) + "\n" +
                  (k == 0 && positive_I ? "set logscale y\nset format y '10^{%T}'\n" : "");
        p.clauses.push_back(f.at(b) + " using 1:" + std::to_string(k + 2) + " with lines lc rgb '" +
                            st.color(r->N) + "'");
        f.panels.push_back(p);
      }
    }
    f.caption =
        "Time series from the samples table (" + std::to_string(rows.rows.size()) + " samples).";
    figures.push_back(f);
  }

  // Status maps, one per pressure.
  for (double P : st.Ps) {
    Figure f;
    f.name = "status_P" + std::to_string(st.p_index(P));
    f.title = "status map at P = " + g(P, 3);
    f.width = 760;
    f.height = 520;
    Panel p;
    p.setup =
        "set logscale x\nset xlabel 'N'\nset ylabel 'μ_{ext}'\n"
        "set offsets graph 0.08, graph 0.08, graph 0.08, graph 0.08\n";
    std::map<JobStatus, std::string> blocks;
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const RunRow& r = runs[k];
      if (!analysis_detail::same_pressure(r.P, P) || !r.shear) continue;
      const std::optional<JobStatus> shown = status_class(r, converged[k]);
      if (!shown) continue;  // a status that is none (a crafted database): not plotted
      const double jitter = 1.0 + 0.06 * (r.realization - 1);
      blocks[*shown] += dat(static_cast<double>(r.N) * jitter) + " " + dat(r.mu_ext) + "\n";
    }
    for (JobStatus s :
         {JobStatus::done, JobStatus::arrested, JobStatus::non_simple_shear, JobStatus::not_steady,
          JobStatus::box_guard, JobStatus::failed, JobStatus::pending, JobStatus::running}) {
      const auto it = blocks.find(s);
      if (it == blocks.end()) continue;
      const std::string name(to_string(s));
      p.clauses.push_back(f.at(f.add_block(it->second)) + " using 1:2 with points lc rgb '" +
                          status_color(s) + "' pt 7 ps 1.1 title " + gp_quote(name) +
                          " noenhanced");
    }
    f.panels.push_back(p);
    f.caption =
        "Every run at this pressure (realizations side by side). not_steady: done but "
        "stopped at max_steps before its steady-state criteria held.";
    figures.push_back(f);
  }

  // Placement (docs/placement.md): the I targets and arrest boundaries of the campaign.
  // The targets view's rows, typed (Store::placements), in (kind, P, N, target) order.
  std::vector<PlacementRecord> targets;
  if (const auto id = store->campaign_id(campaign)) targets = store->placements(*id);
  std::stable_sort(
      targets.begin(), targets.end(), [](const PlacementRecord& x, const PlacementRecord& y) {
        return std::tie(x.kind, x.P, x.N, x.target) < std::tie(y.kind, y.P, y.N, y.target);
      });
  {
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
      by_P[r.P] += dat(N) + " " + dat(r.mu_ext.value_or(kNaN)) + " " + dat(r.lo.value_or(kNaN)) +
                   " " + dat(r.hi.value_or(kNaN)) + "\n";
      N_min = N_min == 0 ? N : std::min(N_min, N);
      N_max = std::max(N_max, N);
    }
    for (const auto& [P, block] : by_P) {
      p.clauses.push_back(f.at(f.add_block(block)) +
                          " using 1:2:3:4 with yerrorbars pt 7 ps 1.1 title " +
                          gp_quote("P = " + g(P, 3)));
    }
    if (!by_P.empty()) {
      std::string curve;
      const double lo = 0.7 * N_min, hi = 1.4 * N_max;
      for (int k = 0; k <= 40; ++k) {
        const double N = lo * std::pow(hi / lo, k / 40.0);
        curve += dat(N) + " " + dat(0.091 + 2.87 / std::sqrt(N)) + "\n";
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
      figures.push_back(f);
    }
  }

  bool gnuplot_ok = true;
  const fs::path gnuplot_log = fs::absolute(o.out / "gnuplot.log");
  refuse_database_output(gnuplot_log, o.db);
  fs::remove(gnuplot_log, ec);
  for (const Figure& f : figures) {
    write_file(o.out / (f.name + ".dat"), f.data.empty() ? "# no data\n" : f.data, o.db);
    // gnuplot opens its outputs by name: one left as a symlink would be written through.
    for (const char* ext : {".svg", ".png"}) {
      refuse_database_output(o.out / (f.name + ext), o.db);
      fs::remove(o.out / (f.name + ext), ec);
    }
    const fs::path script = o.out / (f.name + ".gp");
    write_file(script, figure_script(f), o.db);
    if (!gnuplot_ok) continue;
    try {
      if (!analysis_detail::run_gnuplot_script(fs::absolute(script), gnuplot_log)) {
        gnuplot_ok = false;
        summary.warnings.push_back(
            "gnuplot is not on PATH (Debian: gnuplot-nox): figures were not rendered; run "
            "`gnuplot NAME.gp` in " +
            o.out.string() + " later");
      }
    } catch (const std::runtime_error& e) {
      // A figure gnuplot cannot draw costs that figure, not the report.
      summary.failed_figures.push_back(f.name);
      summary.warnings.push_back(std::string(e.what()) + ": figure " + f.name + " is not rendered");
    }
  }
  {
    std::size_t unplotted = 0;
    for (const auto& p : a.points) unplotted += !(p.fit.I > 0);
    if (unplotted > 0)
      summary.warnings.push_back(std::to_string(unplotted) + " point" +
                                 (unplotted == 1 ? "" : "s") +
                                 " with I <= 0 (or not a number) are left out of the figures' "
                                 "logarithmic I axes; the points table lists them");
  }
  summary.gnuplot = gnuplot_ok;
  summary.figures = static_cast<int>(figures.size());

  // --- tables ---
  std::vector<Table> tables;
  {
    Table t;
    t.name = "fits";
    t.title = "Power-law fits per state";
    t.caption =
        "mu(I) = mu_c + A_mu I<sup>alpha_mu</sup> and phi(I) = phi_c - A_phi "
        "I<sup>alpha_phi</sup>, I = " +
        html_escape(icol) + " in " + g(o.analysis.fit.I_min) + " &lt; I &lt; " +
        g(o.analysis.fit.I_max) +
        ", usable points only, weighted by 1/err<sup>2</sup>. variant free: alpha_mu "
        "fitted; fixed: alpha_mu = " +
        g(o.analysis.fixed_alpha_mu) + ". The same columns as the <code>fits</code> view.";
    t.columns = {"variant",       "P",      "N",         "pooled",   "n_points",     "mu_c",
                 "mu_c_err",      "A_mu",   "A_mu_err",  "alpha_mu", "alpha_mu_err", "R2_mu",
                 "chi2_mu",       "phi_c",  "phi_c_err", "A_phi",    "A_phi_err",    "alpha_phi",
                 "alpha_phi_err", "R2_phi", "chi2_phi",  "message"};
    for (const char* variant : {"free", "fixed"}) {
      const auto& fits = std::string(variant) == "free" ? a.free_fits : a.fixed_fits;
      for (const StateFit& f : fits) {
        auto v = [](const PowerLawFit& pl, double x) { return pl.ok ? g(x) : std::string(); };
        std::string message;
        if (!f.mu.message.empty()) message += "mu: " + f.mu.message;
        if (!f.phi.message.empty())
          message += (message.empty() ? "" : "; ") + ("phi: " + f.phi.message);
        t.rows.push_back({variant,
                          g(f.P),
                          f.pooled ? "" : std::to_string(f.N),
                          f.pooled ? "1" : "0",
                          std::to_string(f.n_points),
                          v(f.mu, f.mu.c),
                          v(f.mu, f.mu.c_err),
                          v(f.mu, f.mu.A),
                          v(f.mu, f.mu.A_err),
                          v(f.mu, f.mu.alpha),
                          f.mu.alpha_fixed ? "" : v(f.mu, f.mu.alpha_err),
                          v(f.mu, f.mu.r2),
                          v(f.mu, f.mu.chi2_per_dof),
                          v(f.phi, f.phi.c),
                          v(f.phi, f.phi.c_err),
                          v(f.phi, f.phi.A),
                          v(f.phi, f.phi.A_err),
                          v(f.phi, f.phi.alpha),
                          v(f.phi, f.phi.alpha_err),
                          v(f.phi, f.phi.r2),
                          v(f.phi, f.phi.chi2_per_dof),
                          message});
        auto both = [](const PowerLawFit& pl, double x, double e) {
          return pl.ok ? pm(x, e) : std::string("&ndash;");
        };
        t.html.push_back(
            {variant,
             f.pooled ? "pooled P &lt; " + g(o.analysis.fit.pooled_P_max.value_or(f.P), 3)
                      : g(f.P, 3),
             f.pooled ? "all" : std::to_string(f.N), std::to_string(f.n_points),
             both(f.mu, f.mu.c, f.mu.c_err), both(f.mu, f.mu.A, f.mu.A_err),
             f.mu.alpha_fixed ? g(f.mu.alpha, 3) + " (fixed)"
                              : both(f.mu, f.mu.alpha, f.mu.alpha_err),
             f.mu.ok ? g(f.mu.r2, 4) : "&ndash;", both(f.phi, f.phi.c, f.phi.c_err),
             both(f.phi, f.phi.A, f.phi.A_err), both(f.phi, f.phi.alpha, f.phi.alpha_err),
             f.phi.ok ? g(f.phi.r2, 4) : "&ndash;", html_escape(message)});
      }
    }
    tables.push_back(t);
  }
  {
    Table t;
    t.name = "fit_agreement";
    t.title = "Do the pooled states agree?";
    t.caption = "For the states with P &lt; " + g(o.analysis.fit.pooled_P_max.value_or(0)) +
                " (the paper: mu(I), phi(I) independent of N and P there): each parameter's "
                "inverse-variance weighted mean, chi<sup>2</sup> of the per-state values about it "
                "and its p-value; agree = p &ge; 0.05.";
    t.columns = {"variant", "parameter", "n_states", "mean", "mean_err",
                 "chi2",    "dof",       "p_value",  "agree"};
    for (const auto& ag : a.agreement) {
      const auto& x = ag.test;
      t.rows.push_back({ag.variant, ag.parameter, std::to_string(x.n), x.ok ? g(x.mean) : "",
                        x.ok ? g(x.mean_err) : "", x.ok ? g(x.chi2) : "",
                        x.ok ? std::to_string(x.dof) : "", x.ok ? g(x.p_value) : "",
                        x.ok ? (x.agree ? "1" : "0") : ""});
      t.html.push_back({ag.variant, ag.parameter, std::to_string(x.n),
                        x.ok ? pm(x.mean, x.mean_err) : "&ndash;", x.ok ? g(x.chi2, 3) : "&ndash;",
                        x.ok ? std::to_string(x.dof) : "&ndash;",
                        x.ok ? g(x.p_value, 3) : "&ndash;",
                        x.ok ? (x.agree ? "yes" : "<b>no</b>") : html_escape(x.message)});
    }
    tables.push_back(t);
  }
  {
    Table t;
    t.name = "fluctuation_exponents";
    t.title = "Fluctuation scaling exponents";
    t.caption =
        "Fits of N<sup>a</sup> P<sup>b</sup> &Delta; = K (P<sup>c</sup> I)<sup>d</sup> "
        "(log-log linear regression over usable points), e = d (c - 1/2) - b, beside the "
        "paper's values (d and e for the whole or low range, d<sup>+</sup> and "
        "e<sup>+</sup> for the high range).";
    t.columns = {"property", "range",    "I_lo",    "I_hi",        "a",      "b",
                 "c",        "n_points", "d",       "d_err",       "e",      "e_err",
                 "log10_K",  "R2",       "paper_d", "paper_d_err", "paper_e"};
    for (const auto& f : a.fluctuation_fits) {
      const ScalingExponents* ex = nullptr;
      for (const auto& e : paper_scaling_exponents())
        if (e.property == f.property) ex = &e;
      const bool high = f.range == "high";
      const double pd = high ? ex->paper_d_high : ex->paper_d;
      const double pde = high ? ex->paper_d_high_err : ex->paper_d_err;
      const double pe = high ? ex->paper_e_high : ex->paper_e;
      t.rows.push_back({f.property, f.range, f.I_lo > 0 ? g(f.I_lo) : "",
                        std::isfinite(f.I_hi) ? g(f.I_hi) : "", g(f.a), g(f.b), g(f.c),
                        std::to_string(f.n), g(f.d), g(f.d_err), g(f.e), g(f.e_err), g(f.log10_K),
                        g(f.r2), g(pd), g(pde), g(pe)});
      t.html.push_back(
          {html_escape(ex->label), f.range, g(f.a), g(f.b), g(f.c), std::to_string(f.n),
           f.ok ? pm(f.d, f.d_err) : html_escape(f.message), f.ok ? pm(f.e, f.e_err) : "&ndash;",
           std::isfinite(pd) ? pm(pd, pde) : "&ndash;", std::isfinite(pe) ? g(pe) : "&ndash;"});
    }
    tables.push_back(t);
  }
  {
    Table t;
    t.name = "jamming";
    t.title = "Jamming reference Z_J(P, N)";
    t.caption =
        "Isotropic jobs of each state (compressed at P without shear until jammed; "
        "<code>jamming</code> view): Z_J and phi_J are means over the jammed realizations, "
        "errors their standard deviation over sqrt(n) (none with one realization). Z counts "
        "every particle, rattlers included, as in the shear runs.";
    t.columns = {"P",   "N",       "n_realizations", "n_jammed", "n_failed",
                 "Z_J", "Z_J_err", "phi_J",          "phi_J_err"};
    for (const auto& j : a.jamming) {
      t.rows.push_back({g(j.P), std::to_string(j.N), std::to_string(j.n_realizations),
                        std::to_string(j.n_jammed), std::to_string(j.n_failed), g(j.Z_J),
                        std::isfinite(j.Z_J_err) ? g(j.Z_J_err) : "", g(j.phi_J),
                        std::isfinite(j.phi_J_err) ? g(j.phi_J_err) : ""});
      t.html.push_back({g(j.P, 3), std::to_string(j.N),
                        std::to_string(j.n_jammed) + "/" + std::to_string(j.n_realizations),
                        std::to_string(j.n_failed), pm(j.Z_J, j.Z_J_err),
                        pm(j.phi_J, j.phi_J_err)});
    }
    tables.push_back(t);
  }
  {
    Table t;
    t.name = "zhat_fits";
    t.title = "Z - Z_J fits per state";
    t.caption =
        "The paper's Z(I, P) - Z_J(P, N) = A_Z (P<sup>-1/2</sup> I)<sup>alpha_Z</sup> per state, "
        "I = " +
        html_escape(icol) +
        ", usable points, weighted by 1/Z_err<sup>2</sup>; the errors include the shift of "
        "each parameter when Z_J moves by its error. The paper's hard-sphere limit: A_Z = "
        "-2.592, alpha_Z = 0.2861. The same columns as the <code>zhat_fits</code> view.";
    t.columns = {"P",        "N",    "Z_J",     "Z_J_err", "n_jamming",
                 "n_points", "A_Z",  "A_Z_err", "alpha_Z", "alpha_Z_err",
                 "R2",       "chi2", "x_min",   "x_max",   "message"};
    for (const ZhatFit& z : a.zhat_fits) {
      auto v = [&z](double x) { return z.ok ? g(x) : std::string(); };
      t.rows.push_back({g(z.P), std::to_string(z.N), std::isfinite(z.Z_J) ? g(z.Z_J) : "",
                        std::isfinite(z.Z_J_err) ? g(z.Z_J_err) : "", std::to_string(z.n_jamming),
                        std::to_string(z.n_points), v(z.fit.A), v(z.fit.A_err), v(z.fit.alpha),
                        v(z.fit.alpha_err), v(z.fit.r2), v(z.fit.chi2_per_dof),
                        z.n_points > 0 ? g(z.x_min) : "", z.n_points > 0 ? g(z.x_max) : "",
                        z.message});
      t.html.push_back({g(z.P, 3), std::to_string(z.N), pm(z.Z_J, z.Z_J_err),
                        std::to_string(z.n_points), z.ok ? pm(z.fit.A, z.fit.A_err) : "&ndash;",
                        z.ok ? pm(z.fit.alpha, z.fit.alpha_err) : "&ndash;",
                        z.ok ? g(z.fit.r2, 4) : "&ndash;", html_escape(z.message)});
    }
    tables.push_back(t);
  }
  {
    Table t;
    t.name = "points";
    t.title = "Points";
    t.caption =
        "One row per (P, N, mu_ext) of the <code>points</code> view: mean over the done "
        "realizations and its standard error.";
    t.columns = {"P",      "N",      "mu_ext",   "n_realizations", "n_done",
                 "usable", "I",      "I_paper",  "I_fit",          "I_fit_err",
                 "mu",     "mu_err", "phi",      "phi_err",        "Z",
                 "Z_err",  "N1_P",   "N1_P_err", "N0_P",           "N0_P_err"};
    for (const auto& p : a.points) {
      t.rows.push_back({g(p.fit.P),
                        std::to_string(p.fit.N),
                        g(p.fit.mu_ext),
                        std::to_string(p.n_realizations),
                        std::to_string(p.n_done),
                        p.fit.usable ? "1" : "0",
                        g(p.I_standard),
                        g(p.I_paper),
                        g(p.fit.I),
                        g(p.fit.I_err),
                        g(p.fit.mu),
                        g(p.fit.mu_err),
                        g(p.fit.phi),
                        g(p.fit.phi_err),
                        g(p.Z),
                        g(p.Z_err),
                        g(p.N1_P),
                        g(p.N1_P_err),
                        g(p.N0_P),
                        g(p.N0_P_err)});
      t.html.push_back({g(p.fit.P, 3), std::to_string(p.fit.N), g(p.fit.mu_ext, 4),
                        std::to_string(p.n_done) + "/" + std::to_string(p.n_realizations),
                        p.fit.usable ? "yes" : "no", pm(p.fit.I, p.fit.I_err),
                        pm(p.fit.mu, p.fit.mu_err), pm(p.fit.phi, p.fit.phi_err), pm(p.Z, p.Z_err),
                        pm(p.N1_P, p.N1_P_err), pm(p.N0_P, p.N0_P_err)});
    }
    t.show_html = a.points.size() <= 1000;
    tables.push_back(t);
  }
  if (!targets.empty()) {
    Table t;
    t.name = "targets";
    t.title = "I targets and arrest boundaries";
    t.caption =
        "Placement (docs/placement.md; the <code>targets</code> view): each I target with the "
        "mu_ext found and the mean I of its realizations, each arrest boundary with its "
        "bracket [lo, hi].";
    t.columns = {"P",      "N", "kind",  "target", "I_convention", "tolerance", "status",
                 "mu_ext", "I", "I_err", "lo",     "hi",           "probes",    "reason"};
    auto opt = [](const std::optional<double>& v) { return v ? g(*v) : std::string(); };
    for (const PlacementRecord& r : targets) {
      const std::string status = to_string(r.status);
      t.rows.push_back({g(r.P), std::to_string(r.N), r.kind, g(r.target), r.I_convention,
                        g(r.tolerance), status, opt(r.mu_ext), opt(r.I), opt(r.I_err), opt(r.lo),
                        opt(r.hi), std::to_string(r.probes), r.reason});
      const bool boundary = r.kind == kArrestBoundaryKind;
      const double mu_ext = r.mu_ext.value_or(kNaN);
      t.html.push_back(
          {g(r.P, 3), html_escape(std::to_string(r.N)),
           boundary ? "arrest boundary" : html_escape(r.I_convention) + " I = " + g(r.target, 3),
           html_escape(status),
           boundary ? pm(mu_ext, 0) + " in [" + g(r.lo.value_or(kNaN), 4) + ", " +
                          g(r.hi.value_or(kNaN), 4) + "]"
                    : pm(mu_ext, 0),
           boundary ? "&ndash;" : pm(r.I.value_or(kNaN), r.I_err.value_or(kNaN)),
           html_escape(std::to_string(r.probes)), html_escape(r.reason)});
    }
    tables.push_back(t);
  }
  {
    Table t;
    t.name = "jobs";
    t.title = "Jobs";
    t.caption = "The campaign's current jobs (the <code>runs</code> view).";
    t.columns = {"job_id",           "P",      "N",   "mu_ext", "realization", "status",
                 "analysis_version", "reason", "kind"};
    for (const auto& r : runs)
      t.rows.push_back({r.job_id, g(r.P), std::to_string(r.N), g(r.mu_ext),
                        std::to_string(r.realization), r.status, r.analysis_version, r.reason,
                        r.kind});
    t.show_html = false;
    tables.push_back(t);
  }
  for (const Table& t : tables) write_file(o.out / (t.name + ".csv"), table_csv(t), o.db);
  summary.tables = static_cast<int>(tables.size());

  // --- index.html ---
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<title>rheosweep report: " << html_escape(campaign) << "</title>\n"
    << "<style>\nbody{font-family:sans-serif;margin:1.5em auto;max-width:1260px;color:#222}"
       "\ntable{border-collapse:collapse;font-size:0.85em;margin:0.5em 0}"
       "\ntd,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
       "\nth{background:#f0f0f0}\nfigure{display:inline-block;margin:0.4em;vertical-align:top;"
       "width:600px}\nfigure.wide{width:1200px}\nfigure img{width:100%;height:auto;border:1px "
       "solid #ddd}\nfigcaption{font-size:0.85em}\n.banner{background:#fff3cd;border:1px solid "
       "#e0c060;padding:0.6em}"
       "\n.meta td{text-align:left}\n</style>\n</head>\n<body>\n";
  h << "<h1>rheosweep report: campaign &ldquo;" << html_escape(campaign) << "&rdquo;</h1>\n";
  if (summary.open_jobs > 0)
    h << "<p class=\"banner\" id=\"open-jobs\">The campaign is still running: " << summary.open_jobs
      << " of " << runs.size()
      << " jobs are open (pending or running). Figures and tables show the results so "
         "far.</p>\n";
  std::string version_text;
  for (const auto& [v, n] : versions)
    version_text += (version_text.empty() ? "" : ", ") + html_escape(v) + " (" + std::to_string(n) +
                    " results)";
  if (version_text.empty()) version_text = "1 (no results yet)";
  std::string count_text;
  for (const auto& [s, n] : counts)
    count_text += (count_text.empty() ? "" : ", ") + std::to_string(n) + " " + html_escape(s);
  h << "<table class=\"meta\">\n"
    << "<tr><th>database</th><td>" << html_escape(fs::absolute(o.db).string()) << "</td></tr>\n"
    << "<tr><th>generated</th><td>" << utc_now() << " by rheosweep " << rheosweep_version()
    << "</td></tr>\n"
    << "<tr><th>analysis version</th><td id=\"analysis-version\">" << version_text << "</td></tr>\n"
    << "<tr><th>jobs</th><td>" << runs.size() << " jobs: " << count_text
    << " (<a href=\"jobs.csv\">jobs.csv</a> lists every job id)</td></tr>\n"
    << "<tr><th>inertial number</th><td>I = " << html_escape(icol)
    << (o.analysis.convention == IConvention::paper
            ? " (the paper's I = gdot_paper (d/2) sqrt(rho/P) = I_standard / 4)"
            : " (standard I = gdot d sqrt(rho/P), gdot the engineering shear rate; the paper's "
              "is I/4)")
    << "; fit window " << g(o.analysis.fit.I_min) << " &lt; I &lt; " << g(o.analysis.fit.I_max)
    << "</td></tr>\n"
    << "<tr><th>fits</th><td>recomputed from the database for this page (GSL "
       "multifit_nlinear); <code>rheosweep fit</code> stores the same fits in the "
       "<code>fits</code> view</td></tr>\n"
    << "</table>\n";
  h << "<h2>Contents</h2>\n<ul>\n";
  for (const Figure& f : figures)
    h << "<li><a href=\"#fig-" << f.name << "\">" << html_escape(f.name) << "</a></li>\n";
  for (const Table& t : tables)
    h << "<li><a href=\"#table-" << t.name << "\">" << html_escape(t.title) << "</a></li>\n";
  h << "</ul>\n<h2>Figures</h2>\n";
  for (const Figure& f : figures) {
    h << "<figure id=\"fig-" << f.name << "\"" << (f.width > 1000 ? " class=\"wide\"" : "")
      << ">\n";
    const bool rendered =
        gnuplot_ok && std::find(summary.failed_figures.begin(), summary.failed_figures.end(),
                                f.name) == summary.failed_figures.end();
    if (rendered)
      h << "<img src=\"" << f.name << ".svg\" width=\"" << f.width << "\" height=\"" << f.height
        << "\" alt=\"" << html_escape(f.name) << "\">\n";
    h << "<figcaption><b>" << html_escape(f.name) << ".</b> " << f.caption << " [";
    if (rendered)
      h << "<a href=\"" << f.name << ".svg\">SVG</a> <a href=\"" << f.name << ".png\">PNG</a> ";
    h << "<a href=\"" << f.name << ".gp\">gnuplot</a> <a href=\"" << f.name
      << ".dat\">data</a>]</figcaption>\n</figure>\n";
  }
  h << "<h2>Tables</h2>\n";
  for (const Table& t : tables) {
    h << "<h3 id=\"table-" << t.name << "\">" << html_escape(t.title) << "</h3>\n<p>" << t.caption
      << " <a href=\"" << t.name << ".csv\">" << t.name << ".csv</a> (" << t.rows.size()
      << " rows)</p>\n";
    if (!t.show_html) continue;
    const bool custom = !t.html.empty();
    std::vector<std::string> head = t.columns;
    if (t.name == "fits")
      head = {"variant", "P",     "N",     "points",    "mu_c",   "A_mu",   "alpha_mu",
              "R2_mu",   "phi_c", "A_phi", "alpha_phi", "R2_phi", "message"};
    if (t.name == "fit_agreement")
      head = {"variant", "parameter", "states", "weighted mean", "chi2", "dof", "p", "agree"};
    if (t.name == "fluctuation_exponents")
      head = {"property", "range", "a", "b", "c", "points", "d", "e", "paper d", "paper e"};
    if (t.name == "points")
      head = {"P", "N", "mu_ext", "done", "usable", "I", "mu", "phi", "Z", "N1/P", "N0/P"};
    if (t.name == "targets")
      head = {"P", "N", "target", "status", "mu_ext", "I", "probes", "reason"};
    if (t.name == "jamming") head = {"P", "N", "jammed", "failed", "Z_J", "phi_J"};
    if (t.name == "zhat_fits")
      head = {"P", "N", "Z_J", "points", "A_Z", "alpha_Z", "R2", "message"};
    h << "<table class=\"data\" id=\"data-" << t.name << "\">\n<tr>";
    for (const auto& c : head) h << "<th>" << html_escape(c) << "</th>";
    h << "</tr>\n";
    const auto& body = custom ? t.html : t.rows;
    for (const auto& r : body) {
      h << "<tr>";
      for (const auto& c : r) h << "<td>" << (custom ? c : html_escape(c)) << "</td>";
      h << "</tr>\n";
    }
    h << "</table>\n";
  }
  h << "</body>\n</html>\n";
  summary.index = o.out / "index.html";
  write_file(summary.index, h.str(), o.db);  // last, in one rename
  return summary;
}

}  // namespace rheo
