#pragma once
// Internal to the analysis sources: the pieces of a generated gnuplot script that `plot`
// (write_rheology_plot) and `report` share, and running gnuplot on one. Strings in a script go
// through rheo/util/encode.hpp: util::gnuplot_string for titles and labels,
// script_relative_file (util::gnuplot_exact_string) for file names, util::gnuplot_comment for
// comments.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace rheo::analysis_detail {

/// Filled point types (circle, square, diamond, triangle, inverted triangle, pentagon); the
/// open variant of each is one less.
inline constexpr int kFilledPointTypes[] = {7, 5, 13, 9, 11, 15};

/// Lines that set script_dir to the folder of the running script (from ARG0, '' when run
/// without a path), so that the script finds its files beside it wherever gnuplot runs.
std::string script_dir_prelude();

/// The gnuplot expression naming FILE_NAME in script_dir: `script_dir.'NAME'`. Throws
/// util::EncodingError naming WHAT if FILE_NAME has a control character.
std::string script_relative_file(std::string_view file_name, std::string_view what);

/// The PNG terminal of WIDTH x HEIGHT: pngcairo with CAIRO_OPTIONS (font, background) when
/// this gnuplot has it, else the plain png terminal.
std::string png_terminal(int width, int height, std::string_view cairo_options);

/// `plot` with CLAUSES, one per line after the first (continued with a backslash).
std::string plot_command(const std::vector<std::string>& clauses);

/// Runs gnuplot on SCRIPT (argument vector, stdin /dev/null; stderr appended to STDERR_LOG
/// when given). False if gnuplot is not on PATH; throws std::runtime_error if it fails.
bool run_gnuplot_script(const std::filesystem::path& script,
                        const std::filesystem::path& stderr_log = {});

}  // namespace rheo::analysis_detail
