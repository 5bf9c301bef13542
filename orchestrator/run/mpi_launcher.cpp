#include "mpi_launcher.hpp"

#include <unistd.h>

#include <cstdlib>

#include "rheo/util/search_path.hpp"
#include "rheo/util/substitute.hpp"

namespace rheo::run_detail {

std::vector<std::string> mpi_launcher(const RunOptions& options, int ranks) {
  std::vector<std::string> argv =
      util::substitute_all(options.mpi_launcher, {{"{ranks}", std::to_string(ranks)}});
  if (argv.empty()) return argv;
  const auto exe = util::find_on_path(argv.front());
  if (!exe) {
    throw RunError("a job wants " + std::to_string(ranks) + " MPI ranks but " + argv.front() +
                   " is not on PATH");
  }
  argv.front() = exe->string();
  // Open MPI refuses to run as root unless told; workers of a root orchestrator are root.
  if (::geteuid() == 0) {
    ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 0);
    ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 0);
  }
  return argv;
}

}  // namespace rheo::run_detail
