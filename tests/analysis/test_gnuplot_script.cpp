// The gnuplot pieces `plot` and `report` share (gnuplot_script.hpp).
#include <gtest/gtest.h>

#include "gnuplot_script.hpp"
#include "rheo/util/encode.hpp"

namespace rheo::analysis_detail {
namespace {

TEST(GnuplotScript, ScriptDirIsTheFolderOfTheScriptsPath) {
  const std::string prelude = script_dir_prelude();
  EXPECT_EQ(prelude.rfind("script_dir = ''\n", 0), 0u) << prelude;
  EXPECT_NE(prelude.find("ARG0[1:k]"), std::string::npos) << prelude;
  EXPECT_EQ(prelude.back(), '\n');
}

TEST(GnuplotScript, FileNamesAreExactLiteralsOrRefused) {
  EXPECT_EQ(script_relative_file("mu_I.dat", "figure file"), "script_dir.'mu_I.dat'");
  EXPECT_EQ(script_relative_file("it's.png", "figure file"), "script_dir.('it'.\"'\".'s.png')");
  EXPECT_THROW(script_relative_file("x\n!touch pwned\n#.dat", "figure file"), util::EncodingError);
  try {
    script_relative_file("a\rb.gp", "rheology plot: data");
    FAIL();
  } catch (const util::EncodingError& e) {
    EXPECT_NE(std::string(e.what()).find("rheology plot: data"), std::string::npos) << e.what();
  }
}

TEST(GnuplotScript, PngTerminalFallsBackWithoutCairo) {
  EXPECT_EQ(png_terminal(900, 620, "enhanced font ',10'"),
            "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
            "  set terminal pngcairo size 900,620 enhanced font ',10'\n"
            "} else {\n  set terminal png size 900,620\n}\n");
}

TEST(GnuplotScript, PlotCommandContinuesEachClauseOnItsOwnLine) {
  EXPECT_EQ(plot_command({"data index 0 using 1:2"}), "plot data index 0 using 1:2\n");
  EXPECT_EQ(plot_command({"a", "b", "c"}), "plot a, \\\n     b, \\\n     c\n");
}

TEST(GnuplotScript, MissingGnuplotIsFalseNotAnError) {
  const char* path = std::getenv("PATH");
  const std::string saved = path ? path : "";
  ::setenv("PATH", "/nonexistent", 1);
  bool ran = true;
  EXPECT_NO_THROW(ran = run_gnuplot_script("/nonexistent/x.gp"));
  ::setenv("PATH", saved.c_str(), 1);
  EXPECT_FALSE(ran);
}

}  // namespace
}  // namespace rheo::analysis_detail
