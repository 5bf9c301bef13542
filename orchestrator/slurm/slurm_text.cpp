// Text helpers of the Slurm executor (slurm_impl.hpp).
#include <pwd.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "slurm_impl.hpp"

namespace rheo::slurm {
namespace fs = std::filesystem;

std::string trim(const std::string& text) {
  const auto begin = text.find_first_not_of(" \t\r\n");
  if (begin == std::string::npos) return "";
  const auto end = text.find_last_not_of(" \t\r\n");
  return text.substr(begin, end - begin + 1);
}

std::optional<std::string> read_small_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string current_user() {
  if (const passwd* entry = ::getpwuid(::geteuid())) return entry->pw_name;
  return std::to_string(::geteuid());
}

std::string first_line(const std::string& text) {
  const auto newline = text.find('\n');
  return trim(newline == std::string::npos ? text : text.substr(0, newline));
}

std::string command_error(const std::vector<std::string>& argv, const CommandResult& result) {
  std::string message = trim(result.err);
  if (message.empty()) message = trim(result.out);
  if (message.empty()) message = "exit status " + std::to_string(result.status);
  return slurm::join_command(argv) + ": " + message;
}

/// An sbatch failure that waiting may fix (controller busy or unreachable).
bool is_transient_sbatch_error(const std::string& message) {
  for (const char* pattern :
       {"Socket timed out", "Unable to contact", "temporarily", "Resource temporarily", "try again",
        "Connection refused", "QOSMaxSubmitJob", "AssocMaxSubmitJob", "MaxSubmit"})
    if (message.find(pattern) != std::string::npos) return true;
  return false;
}

/// "KEY=VALUE KEY=VALUE" (scontrol, jobcomp/filetxt) -> the VALUE of KEY, or "".
std::string field_value(const std::string& record, const std::string& key) {
  std::size_t at = 0;
  const std::string needle = key + "=";
  while ((at = record.find(needle, at)) != std::string::npos) {
    if (at == 0 || record[at - 1] == ' ' || record[at - 1] == '\n') {
      const auto begin = at + needle.size();
      const auto end = record.find_first_of(" \n", begin);
      return record.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
    }
    at += needle.size();
  }
  return "";
}

/// "CANCELLED by 0" (sacct) -> "CANCELLED".
std::string state_word(const std::string& state) {
  const auto space = state.find(' ');
  return space == std::string::npos ? state : state.substr(0, space);
}

}  // namespace rheo::slurm
