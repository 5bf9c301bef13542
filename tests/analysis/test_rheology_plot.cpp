#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "rheo/analysis.hpp"
#include "synthetic.hpp"

namespace rheo {
namespace {

namespace fs = std::filesystem;

std::string read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool gnuplot_on_path() {
  const char* path = std::getenv("PATH");
  if (!path) return false;
  std::istringstream dirs(path);
  for (std::string dir; std::getline(dirs, dir, ':');)
    if (!dir.empty() && access((fs::path(dir) / "gnuplot").c_str(), X_OK) == 0) return true;
  return false;
}

class RheologyPlot : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rheo_analysis_plot_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static std::vector<RheologyPoint> points() {
    std::vector<RheologyPoint> out;
    int state = 0;
    for (auto [P, N] : {std::pair{1e-5, 1000LL}, {1e-4, 1000LL}, {1e-4, 3000LL}, {1e-3, 300LL}}) {
      const double mu_c = 0.09 + 0.01 * state++;
      for (double I : test::log_spaced(1e-3, 1e-1, 9)) {
        RheologyPoint p;
        p.P = P;
        p.N = N;
        p.I = I;
        p.I_err = 0.05 * I;
        p.mu = mu_c + 0.6 * std::pow(I, 0.4);
        p.mu_err = 3e-3;
        p.phi = 0.639 - 0.3 * std::pow(I, 0.5);
        p.phi_err = 1e-3;
        p.usable = !(N == 300 && I < 3e-3);
        out.push_back(p);
      }
    }
    return out;
  }

  fs::path dir_;
};

TEST_F(RheologyPlot, WritesDataAndSelfContainedScript) {
  const auto pts = points();
  FitOptions options;
  options.I_min = 1e-3 * 0.99;
  options.I_max = 0.11;
  const auto fits = fit_rheology(pts, options);
  const fs::path prefix = dir_ / "sub dir" / "it's a plot";
  const PlotFiles files = write_rheology_plot(pts, fits, prefix);

  EXPECT_EQ(files.script, fs::path(prefix.string() + ".gp"));
  EXPECT_EQ(files.data, fs::path(prefix.string() + ".dat"));
  ASSERT_TRUE(fs::exists(files.script));
  ASSERT_TRUE(fs::exists(files.data));

  const std::string data = read(files.data);
  // 4 state blocks + mu and phi curves for 4 states and the pooled fit = 14 blocks.
  std::size_t blocks = 1;
  for (std::size_t at = data.find("\n\n\n"); at != std::string::npos;
       at = data.find("\n\n\n", at + 3))
    ++blocks;
  EXPECT_EQ(blocks, 14u);
  EXPECT_NE(data.find("# state P=0.001 N=300"), std::string::npos);

  const std::string script = read(files.script);
  EXPECT_NE(script.find("set logscale x"), std::string::npos);
  // A quote in a file name is its own piece: gnuplot 5.4 splits some runs of doubled quotes.
  EXPECT_NE(script.find("('it'.\"'\".'s a plot.dat')"), std::string::npos);
  EXPECT_NE(script.find("('it'.\"'\".'s a plot.png')"), std::string::npos);
  EXPECT_NE(script.find("with xyerrorbars"), std::string::npos);
  EXPECT_NE(script.find("data index 13 using 1:"), std::string::npos);
  EXPECT_NE(script.find("title 'P=0.0001 N=3000'"), std::string::npos);
  EXPECT_NE(script.find("pooled fit"), std::string::npos);
  // Unusable points (N=300, I < 3e-3) are drawn with the open symbol.
  EXPECT_NE(script.find("($7==0 ? $3 : 1/0)"), std::string::npos);

  if (gnuplot_on_path()) {
    ASSERT_TRUE(files.png.has_value()) << files.message;
    const std::string png = read(*files.png);
    ASSERT_GT(png.size(), 1000u);
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  } else {
    EXPECT_FALSE(files.png.has_value());
    EXPECT_NE(files.message.find("gnuplot not found"), std::string::npos);
  }
}

TEST_F(RheologyPlot, WorksWithoutAnyOkFit) {
  auto pts = points();
  pts.resize(2);
  const auto fits = fit_rheology(pts);
  const PlotFiles files = write_rheology_plot(pts, fits, dir_ / "sparse");
  EXPECT_TRUE(fs::exists(files.script));
  if (gnuplot_on_path()) {
    EXPECT_TRUE(files.png.has_value()) << files.message;
  }
}

// Replaces PATH for the lifetime of the object.
class ScopedPath {
 public:
  explicit ScopedPath(const std::string& path) {
    if (const char* old = std::getenv("PATH")) old_ = old;
    setenv("PATH", path.c_str(), 1);
  }
  ~ScopedPath() { setenv("PATH", old_.c_str(), 1); }
  ScopedPath(const ScopedPath&) = delete;
  ScopedPath& operator=(const ScopedPath&) = delete;

 private:
  std::string old_;
};

void write_fake_gnuplot(const fs::path& dir, const std::string& body) {
  fs::create_directories(dir);
  const fs::path exe = dir / "gnuplot";
  std::ofstream(exe) << "#!/bin/sh\n" << body << "\n";
  fs::permissions(exe, fs::perms::owner_all);
}

TEST_F(RheologyPlot, WithoutGnuplotOnPathOnlyTheFilesAreWritten) {
  const auto pts = points();
  const auto fits = fit_rheology(pts);
  PlotFiles files;
  {
    ScopedPath path((dir_ / "empty_bin").string());
    files = write_rheology_plot(pts, fits, dir_ / "fig");
  }
  EXPECT_TRUE(fs::exists(files.script));
  EXPECT_TRUE(fs::exists(files.data));
  EXPECT_FALSE(files.png.has_value());
  EXPECT_FALSE(fs::exists(dir_ / "fig.png"));
  EXPECT_NE(files.message.find("gnuplot not found on PATH"), std::string::npos) << files.message;
}

TEST_F(RheologyPlot, GnuplotGetsTheScriptPathAsOneArgument) {
  const auto pts = points();
  const fs::path bin = dir_ / "bin";
  const fs::path args = dir_ / "args.txt";
  // Records its arguments one per line, then makes the png the script names.
  write_fake_gnuplot(bin, "for a in \"$@\"; do printf '%s\\n' \"$a\" >> '" + args.string() +
                              "'; done\nprintf 'PNG' > \"${1%.gp}.png\"");
  PlotFiles files;
  {
    ScopedPath path(bin.string());
    files = write_rheology_plot(pts, fit_rheology(pts), dir_ / "a b; $(touch x) 'q'");
  }
  ASSERT_TRUE(files.png.has_value()) << files.message;
  EXPECT_EQ(read(args), fs::absolute(files.script).string() + "\n");
  EXPECT_FALSE(fs::exists(fs::current_path() / "x"));
}

TEST_F(RheologyPlot, FailingGnuplotThrows) {
  const auto pts = points();
  write_fake_gnuplot(dir_ / "bin", "exit 3");
  ScopedPath path((dir_ / "bin").string());
  try {
    write_rheology_plot(pts, fit_rheology(pts), dir_ / "fig");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("gnuplot failed (exit status 3)"), std::string::npos)
        << e.what();
  }
}

TEST_F(RheologyPlot, NoPointsIsAnError) {
  EXPECT_THROW(write_rheology_plot({}, {}, dir_ / "empty"), std::invalid_argument);
}

}  // namespace
}  // namespace rheo
