#pragma once
// Finding executables the way a shell does.
#include <filesystem>
#include <optional>
#include <string_view>

namespace rheo::util {

/// True if PATH names a regular file this process may execute.
bool is_executable_file(const std::filesystem::path& path);

/// The executable NAME: NAME itself when it contains a '/' (whether or not it exists), else
/// the first DIR/NAME that is an executable file, for the directories of SEARCH_PATH (a
/// colon-separated list as in $PATH; empty entries are skipped). nullopt when none is.
std::optional<std::filesystem::path> find_executable(std::string_view name,
                                                     std::string_view search_path);
/// find_executable(NAME, $PATH); nullopt when PATH is unset.
std::optional<std::filesystem::path> find_on_path(std::string_view name);

}  // namespace rheo::util
