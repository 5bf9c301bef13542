#pragma once
// Internal to the report: one figure (its gnuplot data blocks and panels), its self-contained
// gnuplot script, the colours and symbols shared by all figures, and rendering the figures
// into the report's folder.
#include <filesystem>
#include <string>
#include <vector>

#include "rheo/report.hpp"

namespace rheo::analysis_detail {

/// One plot of a figure.
struct Panel {
  std::string setup;                 ///< gnuplot commands before `plot`
  std::vector<std::string> clauses;  ///< "data index K using ... with ..." pieces; none: "no data"
};

struct Figure {
  std::string name;     ///< file stem in the report folder: NAME.gp, .dat, .svg, .png
  std::string title;    ///< shown text, encoded into the script by figure_script
  std::string caption;  ///< HTML
  int width = 900, height = 620;
  int rows = 1, cols = 1;  ///< multiplot layout when there are several panels
  std::string data;        ///< NAME.dat: blocks separated by two blank lines
  int blocks = 0;
  std::vector<Panel> panels;

  /// Appends TEXT as the next data block; returns its index.
  int add_block(const std::string& text);
  /// "data index BLOCK", the start of a plot clause on that block.
  std::string at(int block) const;
};

/// The gnuplot script of F: reads NAME.dat and writes NAME.svg and NAME.png, all beside the
/// script. The title goes in as util::gnuplot_string, the file names exact (util::EncodingError
/// if F.name has a control character).
std::string figure_script(const Figure& f);

/// V for a gnuplot data block: %.10g, "NaN" when not finite.
std::string data_number(double v);

/// "P=<P> N=<N>": a state's legend entry.
std::string state_label(double P, long long N);

/// The colour of a system size and the symbol of a pressure, the same in every figure.
struct FigureStyles {
  std::vector<double> Ps;     ///< distinct pressures, ascending after sort()
  std::vector<long long> Ns;  ///< distinct system sizes, ascending after sort()

  std::size_t p_index(double P) const;  ///< 0 for a pressure not added
  std::size_t n_index(long long N) const;
  std::string color(long long N) const;
  std::string pressure_color(double P) const;  ///< the colour of P's index
  int point(double P, bool filled = true) const;
  void add(double P, long long N);
  void sort();
};

/// Writes each figure's .dat and .gp into OUT (never onto the database DB) and runs gnuplot on
/// them (stderr into OUT/gnuplot.log), stale .svg/.png removed first. Sets SUMMARY.gnuplot and
/// .figures; a figure gnuplot fails on goes into failed_figures and warnings, gnuplot missing
/// from PATH into warnings.
void render_figures(const std::vector<Figure>& figures, const std::filesystem::path& out,
                    const std::filesystem::path& db, ReportSummary& summary);

}  // namespace rheo::analysis_detail
