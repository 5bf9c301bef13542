#include "rheo/util/search_path.hpp"

#include <unistd.h>

#include <cstdlib>

namespace rheo::util {

bool is_executable_file(const std::filesystem::path& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec) && ::access(path.c_str(), X_OK) == 0;
}

std::optional<std::filesystem::path> find_executable(std::string_view name,
                                                     std::string_view search_path) {
  if (name.find('/') != std::string_view::npos) return std::filesystem::path(name);
  if (name.empty()) return std::nullopt;
  while (!search_path.empty()) {
    const auto colon = search_path.find(':');
    const std::string_view dir = search_path.substr(0, colon);
    search_path =
        colon == std::string_view::npos ? std::string_view() : search_path.substr(colon + 1);
    if (dir.empty()) continue;
    std::filesystem::path candidate = std::filesystem::path(dir) / name;
    if (is_executable_file(candidate)) return candidate;
  }
  return std::nullopt;
}

std::optional<std::filesystem::path> find_on_path(std::string_view name) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) {
    if (name.find('/') != std::string_view::npos) return std::filesystem::path(name);
    return std::nullopt;
  }
  return find_executable(name, path);
}

}  // namespace rheo::util
