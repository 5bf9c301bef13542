// A report figure's data blocks, styles and gnuplot script (report_figure.hpp), with hostile
// strings from a database in its title and name.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "report_figure.hpp"
#include "rheo/util/encode.hpp"

namespace rheo::analysis_detail {
namespace {

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

Figure one_panel(const std::string& name, const std::string& title) {
  Figure f;
  f.name = name;
  f.title = title;
  Panel p;
  p.clauses.push_back(f.at(f.add_block("1 2\n")) + " using 1:2 title " +
                      util::gnuplot_string(title));
  f.panels.push_back(p);
  return f;
}

TEST(ReportFigure, BlocksAreNumberedAndSeparatedByTwoBlankLines) {
  Figure f;
  EXPECT_EQ(f.add_block("1 2\n"), 0);
  EXPECT_EQ(f.add_block("3 4\n"), 1);
  EXPECT_EQ(f.data, "# block 0\n1 2\n\n\n# block 1\n3 4\n\n\n");
  EXPECT_EQ(f.at(1), "data index 1");
}

TEST(ReportFigure, DataNumbersAreTenDigitsOrNaN) {
  EXPECT_EQ(data_number(1.0 / 3.0), "0.3333333333");
  EXPECT_EQ(data_number(NAN), "NaN");
  EXPECT_EQ(data_number(INFINITY), "NaN");
  EXPECT_EQ(state_label(1e-4, 1000), "P=0.0001 N=1000");
}

TEST(ReportFigure, StylesFollowTheSortedPressuresAndSizes) {
  FigureStyles st;
  st.add(1e-3, 3000);
  st.add(1e-5, 1000);
  st.add(1e-3 * (1 + 1e-12), 1000);  // the same pressure
  st.sort();
  EXPECT_EQ(st.Ps.size(), 2u);
  EXPECT_EQ(st.p_index(1e-3), 1u);
  EXPECT_EQ(st.n_index(3000), 1u);
  EXPECT_EQ(st.point(1e-5), 7);
  EXPECT_EQ(st.point(1e-5, false), 6);
  EXPECT_EQ(st.point(1e-3), 5);
  EXPECT_NE(st.color(1000), st.color(3000));
  EXPECT_EQ(st.pressure_color(1e-5), st.color(1000));
}

TEST(ReportFigure, ScriptReadsAndWritesItsFilesBesideItself) {
  const std::string script = figure_script(one_panel("mu_I", "μ(I)"));
  EXPECT_NE(script.find("data = script_dir.'mu_I.dat'\n"), std::string::npos) << script;
  EXPECT_NE(script.find("set output script_dir.'mu_I.svg'\n"), std::string::npos) << script;
  EXPECT_NE(script.find("set output script_dir.'mu_I.png'\n"), std::string::npos) << script;
  EXPECT_NE(script.find("set title 'μ(I)'\n"), std::string::npos) << script;
  EXPECT_NE(script.find("plot data index 0 using 1:2 title 'μ(I)'\n"), std::string::npos);
}

TEST(ReportFigure, AHostileTitleStartsNoLineAndStaysOneString) {
  const std::string title = "job x\n!touch pwned\n#it's `id` \\";
  const std::string script = figure_script(one_panel("series_x", title));
  for (const auto& line : lines(script)) {
    EXPECT_NE(line.rfind("!", 0), 0u) << line;
  }
  // The title is one gnuplot string with its control characters replaced, in every place.
  const std::string encoded = util::gnuplot_string(title);
  EXPECT_EQ(encoded.find('\n'), std::string::npos);
  EXPECT_NE(script.find("set title " + encoded + "\n"), std::string::npos) << script;
  // The comment line keeps no backslash at its end (it would continue onto the next line).
  const auto first = lines(script).front();
  EXPECT_EQ(first.rfind("# ", 0), 0u);
  EXPECT_EQ(first.find('\\'), std::string::npos) << first;
}

TEST(ReportFigure, AMultiplotTitleIsEncodedToo) {
  Figure f = one_panel("fit_parameters", "a'b\nc");
  f.panels.push_back({});
  const std::string script = figure_script(f);
  EXPECT_NE(script.find("set multiplot layout 1,1 title " + util::gnuplot_string("a'b\nc") + "\n"),
            std::string::npos)
      << script;
  EXPECT_NE(script.find("set label 'no data'"), std::string::npos);  // the empty panel
}

TEST(ReportFigure, AFigureNameWithAControlCharacterIsRefused) {
  EXPECT_THROW(figure_script(one_panel("series_a\nb", "t")), util::EncodingError);
}

}  // namespace
}  // namespace rheo::analysis_detail
