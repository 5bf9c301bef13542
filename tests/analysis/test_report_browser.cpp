// Renders a report's index.html in headless Chromium (Debian package `chromium`): no console
// messages, every image decodes in the browser, every linked file exists and is not empty, and
// the screenshot has the window's size. Skipped only when chromium is absent outside CI.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "rheo/report.hpp"
#include "support/file_text.hpp"
#include "support/synthetic_db.hpp"
#include "synthetic.hpp"

namespace rheo {
namespace {

namespace fs = std::filesystem;

std::string find_chromium() {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
      const fs::path p = fs::path(dir) / name;
      if (::access(p.c_str(), X_OK) == 0) return p.string();
    }
  }
  return "";
}

// Runs ARGV with stdout and stderr to files; returns the exit status (-1 on failure).
int run(const std::vector<std::string>& argv, const fs::path& out, const fs::path& err) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::freopen(out.c_str(), "w", stdout);
    std::freopen(err.c_str(), "w", stderr);
    std::vector<char*> args;
    args.reserve(argv.size());
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execv(args[0], args.data());
    std::_Exit(127);
  }
  int status = 0;
  if (pid < 0 || ::waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(ReportBrowser, IndexRendersWithoutErrorsAndEveryLinkResolves) {
  const std::string chromium = find_chromium();
  const char* ci = std::getenv("CI");
  const bool in_ci = ci && std::string(ci) == "true";
  if (chromium.empty()) {
    if (in_ci) FAIL() << "chromium is not on PATH (CI=true: this test must run)";
    GTEST_SKIP() << "chromium is not installed (scripts/bootstrap.sh installs it)";
  }
  const fs::path dir = fs::temp_directory_path() / ("rheo_browser_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  test::SyntheticCampaign c;
  c.states = {{1e-5, 1000, 0.10, 0.6, 0.35, 0.639, 0.3, 0.5},
              {1e-2, 3000, 0.08, 0.7, 0.45, 0.62, 0.35, 0.55}};
  c.I_paper = test::log_spaced(1e-3, 8e-2, 9);
  c.jamming = {{6.05, -1.2, 0.30, 0.638}, {7.0, -1.8, 0.40, 0.66}};  // Z_J and Z - Z_J figures
  test::build_synthetic_db(dir / "s.db", c);
  ReportOptions o;
  o.db = dir / "s.db";
  o.out = dir / "report";
  const ReportSummary s = write_report(o);
  ASSERT_TRUE(s.gnuplot) << "gnuplot is needed to render the figures";

  // Every src/href target exists and is non-empty.
  const std::string html = rheo::test::read_file(s.index);
  const std::regex link(R"re((?:src|href)="([^"#][^"]*)")re");
  std::set<std::string> targets;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), link); it != std::sregex_iterator();
       ++it)
    targets.insert((*it)[1].str());
  EXPECT_GT(targets.size(), 40u);
  int images = 0;
  for (const auto& t : targets) {
    const fs::path p = o.out / t;
    ASSERT_TRUE(fs::exists(p)) << t;
    EXPECT_GT(fs::file_size(p), 0u) << t;
  }
  for (auto pos = html.find("<img "); pos != std::string::npos; pos = html.find("<img ", pos + 1))
    ++images;
  EXPECT_EQ(images, s.figures);

  // A probe page around the report: it records which images the browser decoded.
  std::string probe = html;
  const std::string script =
      "<script>window.addEventListener('load', function () {"
      "var bad = 0, ok = 0; for (var i = 0; i < document.images.length; ++i) {"
      "var im = document.images[i]; if (im.complete && im.naturalWidth > 0) ++ok; else {"
      "++bad; console.error('image did not load: ' + im.src); } }"
      "document.body.setAttribute('data-images-ok', String(ok));"
      "document.body.setAttribute('data-images-bad', String(bad)); });</script>";
  probe.replace(probe.find("</body>"), 7, script + "</body>");
  const fs::path probe_page = o.out / "probe.html";
  std::ofstream(probe_page) << probe;

  const std::vector<std::string> common{chromium,
                                        "--headless",
                                        "--no-sandbox",
                                        "--disable-gpu",
                                        "--no-first-run",
                                        "--disable-extensions",
                                        "--user-data-dir=" + (dir / "profile").string(),
                                        "--enable-logging=stderr",
                                        "--v=0",
                                        "--virtual-time-budget=10000"};
  auto with = [&](std::vector<std::string> extra, const std::string& page) {
    std::vector<std::string> argv = common;
    argv.insert(argv.end(), extra.begin(), extra.end());
    argv.push_back("file://" + page);
    return argv;
  };
  // 1. The report itself: no console messages at all (the page has no scripts).
  ASSERT_EQ(run(with({"--dump-dom"}, s.index.string()), dir / "dom.html", dir / "dom.err"), 0)
      << rheo::test::read_file(dir / "dom.err");
  const std::string dom = rheo::test::read_file(dir / "dom.html");
  EXPECT_NE(dom.find("rheosweep report"), std::string::npos);
  EXPECT_EQ(rheo::test::read_file(dir / "dom.err").find(":CONSOLE("), std::string::npos)
      << rheo::test::read_file(dir / "dom.err");
  // 2. The probe: every image decoded, no console error.
  ASSERT_EQ(run(with({"--dump-dom"}, probe_page.string()), dir / "probe.html", dir / "probe.err"),
            0);
  const std::string probe_dom = rheo::test::read_file(dir / "probe.html");
  EXPECT_NE(probe_dom.find("data-images-ok=\"" + std::to_string(images) + "\""), std::string::npos)
      << probe_dom.substr(0, 2000);
  EXPECT_NE(probe_dom.find("data-images-bad=\"0\""), std::string::npos);
  EXPECT_EQ(rheo::test::read_file(dir / "probe.err").find(":CONSOLE("), std::string::npos)
      << rheo::test::read_file(dir / "probe.err");
  // 3. A screenshot of the window's size (PNG IHDR width and height, big-endian).
  const fs::path shot = dir / "shot.png";
  ASSERT_EQ(
      run(with({"--screenshot=" + shot.string(), "--window-size=1280,2400"}, s.index.string()),
          dir / "shot.out", dir / "shot.err"),
      0)
      << rheo::test::read_file(dir / "shot.err");
  const std::string png = rheo::test::read_file(shot);
  ASSERT_GT(png.size(), 24u);
  ASSERT_EQ(png.substr(1, 3), "PNG");
  auto be32 = [&](std::size_t at) {
    return (static_cast<unsigned>(static_cast<unsigned char>(png[at])) << 24) |
           (static_cast<unsigned>(static_cast<unsigned char>(png[at + 1])) << 16) |
           (static_cast<unsigned>(static_cast<unsigned char>(png[at + 2])) << 8) |
           static_cast<unsigned>(static_cast<unsigned char>(png[at + 3]));
  };
  EXPECT_EQ(be32(16), 1280u);
  EXPECT_EQ(be32(20), 2400u);
  EXPECT_GT(png.size(), 20000u) << "the screenshot looks blank";
  if (!HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace rheo
