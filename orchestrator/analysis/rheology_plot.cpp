// write_rheology_plot: gnuplot data + script for mu(I), phi(I) and their shifted forms, run
// through gnuplot when it is on PATH.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "cell_text.hpp"
#include "gnuplot_script.hpp"
#include "rheo/analysis.hpp"
#include "rheo/output_file.hpp"
#include "rheo/util/encode.hpp"
#include "state_groups.hpp"

namespace rheo {
namespace {

namespace fs = std::filesystem;
using analysis_detail::format_g;
using analysis_detail::StateGroup;

constexpr int kCurveSamples = 100;
const char* const kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                               "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22"};

/// V for the data file and the script's coordinates: every digit of the double.
std::string num(double v) {
  return format_g(v, 17);
}

/// V in legends: six significant digits.
std::string short_num(double v) {
  return format_g(v, 6);
}

double finite_or_zero(double v) {
  return std::isfinite(v) ? v : 0.0;
}

struct Curve {
  std::size_t index = 0;  // gnuplot data block
  std::string color;
  std::string title;  // empty: notitle
  bool dashed = false;
  bool shifted_positive = false;  // A > 0, so A I^alpha can go on the log-log panel
};

struct StateSeries {
  std::size_t index = 0;
  std::string color, title;
  int point_type = 7;
  bool any_usable = false, any_unusable = false;
  bool any_shifted_mu = false, any_shifted_phi = false;
};

// In one rename: a symbolic link at the name is replaced, not written through.
void write_file(const fs::path& path, const std::string& text) {
  replace_output_file(path, text);
}

/// Whether FILE is absent or begins with HEADER (a file an earlier plot wrote).
bool absent_or_ours(const fs::path& file, std::string_view header) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(file, ec))) return true;
  std::ifstream in(file, std::ios::binary);
  std::string start(header.size(), '\0');
  in.read(start.data(), static_cast<std::streamsize>(start.size()));
  return in && start == header;
}

constexpr std::string_view kScriptHeader = "# rheosweep rheology figure";
constexpr std::string_view kDataHeader = "# rheosweep rheology plot data";

std::string curve_block(const StateFit& fit, const PowerLawFit& pl, double sign,
                        const std::string& label) {
  std::ostringstream out;
  out << "# fitted " << label << ": c=" << num(pl.c) << " A=" << num(pl.A)
      << " alpha=" << num(pl.alpha) << "\n# I  fit  A*I^alpha\n";
  const double lo = std::log(fit.I_min > 0 ? fit.I_min : fit.I_max * 1e-2);
  const double hi = std::log(fit.I_max);
  for (int k = 0; k < kCurveSamples; ++k) {
    const double I = std::exp(lo + (hi - lo) * k / (kCurveSamples - 1));
    const double term = pl.A * std::pow(I, pl.alpha);
    out << num(I) << ' ' << num(pl.c + sign * term) << ' ' << num(term) << '\n';
  }
  return out.str();
}

}  // namespace

PlotFiles write_rheology_plot(const std::vector<RheologyPoint>& points,
                              const std::vector<StateFit>& fits,
                              const std::filesystem::path& out_prefix) {
  if (points.empty())
    throw std::invalid_argument(out_prefix.string() + ": rheology plot: no points to plot");
  if (out_prefix.filename().empty())
    throw std::invalid_argument(out_prefix.string() + ": rheology plot: prefix has no file name");
  // The file names go into the script as they are: a control character (a newline would start
  // a gnuplot line, and `!` at its start runs a shell command) is refused before anything is
  // written.
  util::refuse_control_characters(out_prefix.string(), "rheology plot: prefix");
  const std::string base = out_prefix.filename().string();
  const std::string dat_file =
      analysis_detail::script_relative_file(base + ".dat", "rheology plot: data");
  const std::string png_file =
      analysis_detail::script_relative_file(base + ".png", "rheology plot: png");
  PlotFiles files;
  const fs::path dir = out_prefix.parent_path();
  if (!dir.empty()) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw std::runtime_error(dir.string() + ": cannot create directory: " + ec.message());
  }
  files.script = fs::path(out_prefix.string() + ".gp");
  files.data = fs::path(out_prefix.string() + ".dat");
  const fs::path png = fs::path(out_prefix.string() + ".png");
  // Files of these names that an earlier plot did not write are the user's: refused, not
  // replaced (a PNG counts as ours when the script beside it is).
  std::error_code exists_ec;
  const bool script_ours = absent_or_ours(files.script, kScriptHeader);
  for (const auto& [file, ours] :
       {std::pair{files.script, script_ours},
        std::pair{files.data, absent_or_ours(files.data, kDataHeader)},
        std::pair{png, !fs::exists(fs::symlink_status(png, exists_ec)) ||
                           (script_ours && fs::exists(files.script, exists_ec))}}) {
    if (!ours)
      throw OutputRefused(file.string() +
                          ": exists and was not written by `rheosweep plot`; choose another "
                          "--out prefix or remove it");
  }

  const std::vector<StateGroup> groups = analysis_detail::group_by_state(points);
  std::vector<double> distinct_P;
  std::vector<long long> distinct_N;
  for (const StateGroup& g : groups) {
    if (distinct_P.empty() || !analysis_detail::same_pressure(distinct_P.back(), g.P))
      distinct_P.push_back(g.P);
    bool seen = false;
    for (long long N : distinct_N) seen = seen || N == g.N;
    if (!seen) distinct_N.push_back(g.N);
  }
  std::sort(distinct_N.begin(), distinct_N.end());
  auto p_index = [&](double P) {
    for (std::size_t k = 0; k < distinct_P.size(); ++k)
      if (analysis_detail::same_pressure(distinct_P[k], P)) return k;
    return std::size_t{0};
  };
  auto n_index = [&](long long N) {
    for (std::size_t k = 0; k < distinct_N.size(); ++k)
      if (distinct_N[k] == N) return k;
    return std::size_t{0};
  };

  // ---- data file ----
  std::ostringstream data;
  data << "# rheosweep rheology plot data. Blocks separated by two blank lines (gnuplot index).\n"
       << "# State blocks: I I_err mu mu_err phi phi_err usable mu-mu_c phi_c-phi "
          "(shifted columns NaN without a fit or when <= 0)\n";
  std::size_t block = 0;
  std::vector<StateSeries> series;
  std::vector<Curve> mu_curves, phi_curves;
  auto next_block = [&]() {
    if (block > 0) data << "\n\n";
    return block++;
  };
  for (const StateGroup& g : groups) {
    const StateFit* fit = analysis_detail::find_state_fit(fits, g.P, g.N);
    StateSeries s;
    s.index = next_block();
    s.color = kColors[n_index(g.N) % std::size(kColors)];
    s.point_type =
        analysis_detail::kFilledPointTypes[p_index(g.P) %
                                           std::size(analysis_detail::kFilledPointTypes)];
    s.title = "P=" + short_num(g.P) + " N=" + std::to_string(g.N);
    data << "# state P=" << num(g.P) << " N=" << g.N << '\n';
    for (std::size_t idx : g.indices) {
      const RheologyPoint& p = points[idx];
      if (!std::isfinite(p.I) || !(p.I > 0)) continue;
      const bool ok_mu = std::isfinite(p.mu), ok_phi = std::isfinite(p.phi);
      double shifted_mu = std::nan(""), shifted_phi = std::nan("");
      if (fit && fit->mu.ok && ok_mu && p.mu - fit->mu.c > 0) shifted_mu = p.mu - fit->mu.c;
      if (fit && fit->phi.ok && ok_phi && fit->phi.c - p.phi > 0) shifted_phi = fit->phi.c - p.phi;
      (p.usable ? s.any_usable : s.any_unusable) = true;
      s.any_shifted_mu = s.any_shifted_mu || std::isfinite(shifted_mu);
      s.any_shifted_phi = s.any_shifted_phi || std::isfinite(shifted_phi);
      data << num(p.I) << ' ' << num(finite_or_zero(p.I_err)) << ' ' << num(p.mu) << ' '
           << num(finite_or_zero(p.mu_err)) << ' ' << num(p.phi) << ' '
           << num(finite_or_zero(p.phi_err)) << ' ' << (p.usable ? 1 : 0) << ' ' << num(shifted_mu)
           << ' ' << num(shifted_phi) << '\n';
    }
    if (!s.any_usable && !s.any_unusable) data << "# (no point with finite I > 0)\n";
    series.push_back(s);
  }
  for (const StateFit& f : fits) {
    if (!(f.I_max > 0)) continue;
    std::string color = "#000000", title;
    if (!f.pooled) {
      bool present = false;
      for (const StateGroup& g : groups)
        present = present || (g.N == f.N && analysis_detail::same_pressure(g.P, f.P));
      if (!present) continue;
      color = kColors[n_index(f.N) % std::size(kColors)];
    } else {
      title = "pooled fit, P<=" + short_num(f.P);
    }
    if (f.mu.ok) {
      Curve c{next_block(), color, title, f.pooled, f.mu.A > 0};
      data << curve_block(f, f.mu, +1, "mu");
      mu_curves.push_back(c);
    }
    if (f.phi.ok) {
      Curve c{next_block(), color, title, f.pooled, f.phi.A > 0};
      data << curve_block(f, f.phi, -1, "phi");
      phi_curves.push_back(c);
    }
  }
  write_file(files.data, data.str());

  // ---- script ----
  std::ostringstream gp;
  gp << "# rheosweep rheology figure: mu(I), phi(I), mu - mu_c, phi_c - phi.\n"
     << "# Self-contained: reads " << util::gnuplot_comment(base)
     << ".dat next to this script and writes " << util::gnuplot_comment(base)
     << ".png there.\n# Run: gnuplot " << util::gnuplot_comment(base) << ".gp\n"
     << analysis_detail::script_dir_prelude() << "data = " << dat_file << "\n"
     << "set encoding utf8\n"
     << analysis_detail::png_terminal(1600, 1200, "enhanced font ',11'") << "set output "
     << png_file << "\n"
     << "set multiplot layout 2,2 margins 0.07,0.84,0.07,0.95 spacing 0.08,0.1\n"
     << "set logscale x\nset format x '10^{%L}'\nset xlabel 'I'\nset grid\n"
     << "set key at screen 0.855,0.95 left top samplen 1.5 spacing 1.0 font ',9' noenhanced\n";

  auto points_plot = [&](int y_column, int yerr_column, bool with_titles, bool shifted,
                         bool StateSeries::*has_shifted) {
    std::vector<std::string> items;
    for (const StateSeries& s : series) {
      if (shifted && !(s.*has_shifted)) continue;
      const std::string idx = "data index " + std::to_string(s.index);
      const std::string err = ":2:" + std::to_string(yerr_column);
      const std::string col = "$" + std::to_string(y_column);
      bool titled = false;
      for (int usable = 1; usable >= 0; --usable) {
        if (usable ? !s.any_usable : !s.any_unusable) continue;
        std::string item = idx + " using 1:($7==" + std::to_string(usable) + " ? " + col +
                           " : 1/0)" + err + " with xyerrorbars pt " +
                           std::to_string(usable ? s.point_type : s.point_type - 1) +
                           " ps 1.2 lc rgb '" + s.color + "'";
        if (with_titles && !titled) {
          item += " title " + util::gnuplot_string(s.title);
          titled = true;
        } else {
          item += " notitle";
        }
        items.push_back(item);
      }
    }
    return items;
  };
  auto curves_plot = [&](const std::vector<Curve>& curves, int column, bool with_titles,
                         bool shifted) {
    std::vector<std::string> items;
    for (const Curve& c : curves) {
      if (shifted && !c.shifted_positive) continue;
      std::string item = "data index " + std::to_string(c.index) +
                         " using 1:" + std::to_string(column) + " with lines lw 1.5 lc rgb '" +
                         c.color + "'" + (c.dashed ? " dt 2" : "");
      item += (with_titles && !c.title.empty()) ? " title " + util::gnuplot_string(c.title)
                                                : " notitle";
      items.push_back(item);
    }
    return items;
  };
  auto emit_plot = [&](std::vector<std::string> items, std::vector<std::string> more) {
    items.insert(items.end(), more.begin(), more.end());
    if (items.empty()) {
      // An empty panel: a constant outside the y range draws nothing and, unlike 1/0, is valid.
      gp << "set label 1 'no data' at graph 0.5,0.5 center\n"
         << "plot [1e-3:1e-1] [0.1:1] 0.01 notitle\nunset label 1\n";
      return;
    }
    gp << analysis_detail::plot_command(items);
  };

  // Dotted verticals at the fitted I range (of the first fit; fit_rheology uses one range).
  for (const StateFit& f : fits) {
    if (!(f.I_max > 0)) continue;
    if (f.I_min > 0)
      gp << "set arrow 1 from " << num(f.I_min) << ", graph 0 to " << num(f.I_min)
         << ", graph 1 nohead dt 3 lc rgb '#606060'\n";
    gp << "set arrow 2 from " << num(f.I_max) << ", graph 0 to " << num(f.I_max)
       << ", graph 1 nohead dt 3 lc rgb '#606060'\n";
    break;
  }
  gp << "set title 'stress ratio'\nset ylabel 'μ'\nunset logscale y\nset format y '%g'\n";
  emit_plot(points_plot(3, 4, true, false, nullptr), curves_plot(mu_curves, 2, true, false));
  gp << "set key off\nset title 'volume fraction'\nset ylabel 'φ'\n";
  emit_plot(points_plot(5, 6, false, false, nullptr), curves_plot(phi_curves, 2, false, false));
  gp << "set title 'μ - μ_c(P,N)'\nset ylabel 'μ - μ_c'\nset logscale y\n"
     << "set format y '10^{%L}'\n";
  emit_plot(points_plot(8, 4, false, true, &StateSeries::any_shifted_mu),
            curves_plot(mu_curves, 3, false, true));
  gp << "set title 'φ_c(P,N) - φ'\nset ylabel 'φ_c - φ'\n";
  emit_plot(points_plot(9, 6, false, true, &StateSeries::any_shifted_phi),
            curves_plot(phi_curves, 3, false, true));
  gp << "unset multiplot\nset output\n";
  write_file(files.script, gp.str());

  std::error_code ec;
  fs::remove(png, ec);
  const fs::path script_abs = fs::absolute(files.script);
  if (!analysis_detail::run_gnuplot_script(script_abs)) {
    files.message =
        "gnuplot not found on PATH; to make the figure run: gnuplot " + files.script.string();
    return files;
  }
  if (!fs::exists(png))
    throw std::runtime_error(script_abs.string() + ": gnuplot ran but did not write " +
                             png.string());
  files.png = png;
  return files;
}

}  // namespace rheo
