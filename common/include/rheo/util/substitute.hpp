#pragma once
// Placeholders such as "{ranks}" in command templates (mpi_launcher settings).
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace rheo::util {

/// A placeholder, e.g. {"{ranks}", "4"}.
using Substitution = std::pair<std::string_view, std::string>;

/// TEXT with every occurrence of every placeholder replaced by its value, scanning left to
/// right: replaced text is not scanned again (a value that contains a placeholder stays as
/// it is). Text that matches no placeholder is copied unchanged.
std::string substitute(std::string_view text, const std::vector<Substitution>& values);

/// substitute() applied to each argument of ARGV.
std::vector<std::string> substitute_all(const std::vector<std::string>& argv,
                                        const std::vector<Substitution>& values);

}  // namespace rheo::util
