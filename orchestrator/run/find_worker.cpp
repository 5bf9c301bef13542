// find_worker (rheo/runner.hpp): which rheosweep-worker a run starts.
#include <cstdlib>
#include <string>
#include <vector>

#include "rheo/runner.hpp"
#include "rheo/util/search_path.hpp"

namespace rheo {
namespace fs = std::filesystem;

fs::path find_worker(const std::optional<fs::path>& explicit_path) {
  const auto executable = util::is_executable_file;
  std::vector<std::string> tried;
  if (explicit_path) {
    if (executable(*explicit_path)) return fs::absolute(*explicit_path);
    throw RunError("--worker " + explicit_path->string() + ": not an executable file");
  }
  if (const char* env = std::getenv("RHEOSWEEP_WORKER"); env && *env) {
    if (executable(env)) return fs::absolute(env);
    throw RunError(std::string("RHEOSWEEP_WORKER=") + env + ": not an executable file");
  }
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    fs::path sibling = self.parent_path() / "rheosweep-worker";
    if (executable(sibling)) return sibling;
    tried.push_back(sibling.string());
  }
#ifdef RHEO_BUILD_TREE_WORKER
  if (fs::path built(RHEO_BUILD_TREE_WORKER); executable(built)) return built;
  tried.emplace_back(RHEO_BUILD_TREE_WORKER);
#endif
  if (const char* path = std::getenv("PATH")) {
    if (auto found = util::find_executable("rheosweep-worker", path)) return *found;
    tried.emplace_back("PATH");
  }
  std::string list;
  for (const auto& t : tried) list += (list.empty() ? "" : ", ") + t;
  throw RunError("cannot find rheosweep-worker (tried --worker, $RHEOSWEEP_WORKER, " + list + ")");
}

}  // namespace rheo
