// `rheosweep reanalyze`: what changed is printed; jobs that could not be reanalyzed are listed
// on stderr and make the exit code 1.
#include <iostream>

#include "commands.hpp"
#include "exit_codes.hpp"
#include "rheo/reanalyze.hpp"
#include "rheo/util/encode.hpp"

namespace rheo::cli {

int cmd_reanalyze(const std::filesystem::path& db, const std::optional<std::string>& campaign) {
  if (!std::filesystem::exists(db)) throw StoreError(db.string() + ": no such database");
  auto store = Store::open(db, Store::Mode::read_write);
  const ReanalysisSummary summary = reanalyze(*store, campaign, false);
  std::cout << "reanalyzed " << summary.results << " result" << (summary.results == 1 ? "" : "s")
            << " with analysis version " << kAnalysisVersion;
  for (const auto& [status, count] : summary.by_status) std::cout << ", " << count << ' ' << status;
  std::cout << "; " << summary.status_changed << " changed classification\n";
  for (const auto& line : summary.changes) std::cout << "  " << line << '\n';
  if (!summary.not_reanalyzed.empty()) {
    std::cerr << db.string() << ": " << summary.not_reanalyzed.size() << " job"
              << (summary.not_reanalyzed.size() == 1 ? "" : "s")
              << " could not be reanalyzed and keep their stored results:\n";
    for (const auto& line : summary.not_reanalyzed)
      std::cerr << "  " << util::terminal_text(line) << '\n';
    return kExitRuntime;
  }
  return kExitSuccess;
}

}  // namespace rheo::cli
