// A report figure: its data blocks, its gnuplot script and rendering it with gnuplot.
#include "report_figure.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "cell_text.hpp"
#include "gnuplot_script.hpp"
#include "report_folder.hpp"
#include "rheo/output_file.hpp"
#include "rheo/util/encode.hpp"
#include "state_groups.hpp"

namespace rheo::analysis_detail {
namespace {

namespace fs = std::filesystem;

const char* const kColors[] = {"#17becf", "#d62728", "#ff7f0e", "#1f77b4", "#e377c2",
                               "#2ca02c", "#9467bd", "#8c564b", "#7f7f7f", "#bcbd22"};

}  // namespace

int Figure::add_block(const std::string& text) {
  data += "# block " + std::to_string(blocks) + "\n" + text + "\n\n";
  return blocks++;
}

std::string Figure::at(int block) const {
  return "data index " + std::to_string(block);
}

std::string figure_script(const Figure& f) {
  std::ostringstream body;
  if (f.panels.size() > 1)
    body << "set multiplot layout " << f.rows << "," << f.cols << " title "
         << util::gnuplot_string(f.title) << "\n";
  for (const Panel& p : f.panels) {
    body << "reset\nset encoding utf8\nset grid lc rgb '#dddddd'\nset key outside right top "
            "box opaque font ',8' spacing 0.9\nset bars small\n";
    if (f.panels.size() == 1) body << "set title " << util::gnuplot_string(f.title) << "\n";
    body << p.setup;
    if (p.clauses.empty()) {
      body << "unset logscale\nunset arrow\nset format x '%g'\nset format y '%g'\nunset "
              "xtics\nunset ytics\nset xrange [0:1]\nset yrange [0:1]\nunset key\n"
              "set label 'no data' at graph 0.5, graph 0.5 center\nplot 2 notitle\n";
    } else {
      body << plot_command(p.clauses);
    }
  }
  if (f.panels.size() > 1) body << "unset multiplot\n";
  std::ostringstream s;
  s << "# " << util::gnuplot_comment(f.title) << " (rheosweep report). Run: gnuplot "
    << util::gnuplot_comment(f.name) << ".gp (writes the .svg and .png next to it)\n"
    << script_dir_prelude() << "data = " << script_relative_file(f.name + ".dat", "figure file")
    << "\n"
    << "set terminal svg size " << f.width << "," << f.height
    << " enhanced font 'Sans,11' background rgb 'white'\n"
    << "set output " << script_relative_file(f.name + ".svg", "figure file") << "\n"
    << body.str() << "set output\n"
    << png_terminal(f.width, f.height, "enhanced font 'Sans,10' background rgb 'white'")
    << "set output " << script_relative_file(f.name + ".png", "figure file") << "\n"
    << body.str() << "set output\n";
  return s.str();
}

std::string data_number(double v) {
  return std::isfinite(v) ? format_g(v, 10) : "NaN";
}

std::string state_label(double P, long long N) {
  return "P=" + finite_g(P, 3) + " N=" + std::to_string(N);
}

std::size_t FigureStyles::p_index(double P) const {
  for (std::size_t k = 0; k < Ps.size(); ++k)
    if (same_pressure(Ps[k], P)) return k;
  return 0;
}

std::size_t FigureStyles::n_index(long long N) const {
  for (std::size_t k = 0; k < Ns.size(); ++k)
    if (Ns[k] == N) return k;
  return 0;
}

std::string FigureStyles::color(long long N) const {
  return kColors[n_index(N) % std::size(kColors)];
}

std::string FigureStyles::pressure_color(double P) const {
  return kColors[p_index(P) % std::size(kColors)];
}

int FigureStyles::point(double P, bool filled) const {
  const int pt = kFilledPointTypes[p_index(P) % std::size(kFilledPointTypes)];
  return filled ? pt : pt - 1;
}

void FigureStyles::add(double P, long long N) {
  bool seen = false;
  for (double q : Ps) seen = seen || same_pressure(q, P);
  if (!seen) Ps.push_back(P);
  if (std::find(Ns.begin(), Ns.end(), N) == Ns.end()) Ns.push_back(N);
}

void FigureStyles::sort() {
  std::sort(Ps.begin(), Ps.end());
  std::sort(Ns.begin(), Ns.end());
}

void render_figures(const std::vector<Figure>& figures, const fs::path& out, const fs::path& db,
                    ReportSummary& summary) {
  std::error_code ec;
  bool gnuplot_ok = true;
  const fs::path gnuplot_log = fs::absolute(out / "gnuplot.log");
  refuse_database_output(gnuplot_log, db);
  fs::remove(gnuplot_log, ec);
  for (const Figure& f : figures) {
    write_report_file(out / (f.name + ".dat"), f.data.empty() ? "# no data\n" : f.data, db);
    // gnuplot opens its outputs by name: one left as a symlink would be written through.
    for (const char* ext : {".svg", ".png"}) {
      refuse_database_output(out / (f.name + ext), db);
      fs::remove(out / (f.name + ext), ec);
    }
    const fs::path script = out / (f.name + ".gp");
    write_report_file(script, figure_script(f), db);
    if (!gnuplot_ok) continue;
    try {
      if (!run_gnuplot_script(fs::absolute(script), gnuplot_log)) {
        gnuplot_ok = false;
        summary.warnings.push_back(
            "gnuplot is not on PATH (Debian: gnuplot-nox): figures were not rendered; run "
            "`gnuplot NAME.gp` in " +
            out.string() + " later");
      }
    } catch (const std::runtime_error& e) {
      // A figure gnuplot cannot draw costs that figure, not the report.
      summary.failed_figures.push_back(f.name);
      summary.warnings.push_back(std::string(e.what()) + ": figure " + f.name + " is not rendered");
    }
  }
  summary.gnuplot = gnuplot_ok;
  summary.figures = static_cast<int>(figures.size());
}

}  // namespace rheo::analysis_detail
