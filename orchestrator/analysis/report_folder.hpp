#pragma once
// Internal to the report: its output folder. What may be replaced there (only a folder a
// report wrote, never the database), how each file is written (in one rename), and which
// names from the database may become file names in it.
#include <filesystem>
#include <string>

namespace rheo::analysis_detail {

/// The marker of a folder `report` wrote: a later report may replace its files.
inline constexpr const char* kReportMarker = ".rheosweep-report";

/// Whether NAME can be a file name in the report folder as it is: 1 to 128 of [A-Za-z0-9._-],
/// not starting with '.'.
bool is_plain_file_name(const std::string& name);

/// Writes one output file of the report: never onto the database DB (or its companions), and
/// in one rename, so a symbolic link at the name is replaced, not written through.
void write_report_file(const std::filesystem::path& path, const std::string& text,
                       const std::filesystem::path& db);

/// Makes OUT the report's folder before any figure or table is written: refuses (OutputRefused)
/// a folder with files that no report wrote and a database DB inside OUT under a name the
/// report writes; creates OUT (std::runtime_error when it cannot), writes the marker and an
/// index.html that says the report is incomplete until the real one replaces it.
void prepare_report_folder(const std::filesystem::path& out, const std::filesystem::path& db);

}  // namespace rheo::analysis_detail
