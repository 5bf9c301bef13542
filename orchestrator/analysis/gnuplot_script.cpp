// The shared pieces of generated gnuplot scripts, and running gnuplot (posix_spawnp with an
// argument vector) when it is on PATH.
#include "gnuplot_script.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "rheo/util/encode.hpp"

extern char** environ;

namespace rheo::analysis_detail {

std::string script_dir_prelude() {
  return "script_dir = ''\n"
         "if (exists('ARG0') && strlen(ARG0) > 0) {\n"
         "  do for [k = strlen(ARG0):1:-1] {\n"
         "    if (script_dir eq '' && ARG0[k:k] eq '/') { script_dir = ARG0[1:k] }\n"
         "  }\n}\n";
}

std::string script_relative_file(std::string_view file_name, std::string_view what) {
  return "script_dir." + util::gnuplot_exact_string(file_name, what);
}

std::string png_terminal(int width, int height, std::string_view cairo_options) {
  const std::string size = std::to_string(width) + "," + std::to_string(height);
  return "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n  set terminal pngcairo size " + size +
         " " + std::string(cairo_options) + "\n} else {\n  set terminal png size " + size + "\n}\n";
}

std::string plot_command(const std::vector<std::string>& clauses) {
  std::string out = "plot ";
  for (std::size_t k = 0; k < clauses.size(); ++k) {
    if (k) out += ", \\\n     ";
    out += clauses[k];
  }
  return out + "\n";
}

bool run_gnuplot_script(const std::filesystem::path& script,
                        const std::filesystem::path& stderr_log) {
  const std::string program = "gnuplot";
  const std::string script_arg = script.string();
  std::vector<char*> argv{const_cast<char*>(program.c_str()), const_cast<char*>(script_arg.c_str()),
                          nullptr};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  const std::string log = stderr_log.string();
  if (!log.empty())
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log.c_str(),
                                     O_WRONLY | O_CREAT | O_APPEND, 0644);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc == ENOENT) return false;
  if (rc != 0)
    throw std::runtime_error(script_arg + ": cannot start gnuplot: " + std::strerror(rc));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR)
      throw std::runtime_error(script_arg + ": waiting for gnuplot: " + std::strerror(errno));
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127) return false;  // exec failed in child
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error(script_arg + ": gnuplot failed (" +
                             (WIFEXITED(status)
                                  ? "exit status " + std::to_string(WEXITSTATUS(status))
                                  : "signal " + std::to_string(WTERMSIG(status))) +
                             ")" + (log.empty() ? std::string() : "; its messages: " + log));
  return true;
}

}  // namespace rheo::analysis_detail
