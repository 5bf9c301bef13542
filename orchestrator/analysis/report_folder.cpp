// The report's output folder: refusing a foreign one, its marker, and writing its files.
#include "report_folder.hpp"

#include <algorithm>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include "rheo/output_file.hpp"

namespace rheo::analysis_detail {
namespace {

namespace fs = std::filesystem;

/// Refuses OUT unless it is absent, an empty folder or a folder an earlier report wrote: the
/// report's files (points.csv, index.html, ...) would replace same-named files of the user's.
void refuse_foreign_folder(const fs::path& out) {
  std::error_code ec;
  const auto status = fs::symlink_status(out, ec);
  if (ec || !fs::exists(status)) return;
  if (!fs::is_directory(fs::status(out, ec)))
    throw OutputRefused("--out " + out.string() + ": exists and is not a folder");
  if (fs::exists(out / kReportMarker, ec)) return;
  {
    // A report of a rheosweep from before the marker: its index.html says what it is.
    std::ifstream index(out / "index.html", std::ios::binary);
    std::string head(512, '\0');
    index.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<std::size_t>(index.gcount()));
    if (head.rfind("<!DOCTYPE html>", 0) == 0 &&
        head.find("<title>rheosweep report: ") != std::string::npos)
      return;
  }
  if (fs::directory_iterator(out, ec) == fs::directory_iterator()) return;  // empty
  throw OutputRefused("--out " + out.string() +
                      ": is a folder with files that no `rheosweep report` wrote (no " +
                      kReportMarker +
                      " in it); expected a new or empty folder, or an earlier report's: its "
                      "files of the same names would be replaced");
}

}  // namespace

bool is_plain_file_name(const std::string& name) {
  if (name.empty() || name.size() > 128 || name.front() == '.') return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
           c == '_' || c == '-';
  });
}

void write_report_file(const fs::path& path, const std::string& text, const fs::path& db) {
  refuse_database_output(path, db);
  replace_output_file(path, text);
}

void prepare_report_folder(const fs::path& out, const fs::path& db) {
  std::error_code ec;
  refuse_foreign_folder(out);
  {
    // A database in the folder under a name the report writes (points.csv, index.html, a
    // figure's file): refused before anything is written, not midway.
    const std::string ext = db.extension().string();
    const bool report_name = ext == ".csv" || ext == ".gp" || ext == ".dat" || ext == ".svg" ||
                             ext == ".png" || ext == ".html" || ext == ".log" ||
                             db.filename() == kReportMarker;
    if (report_name && fs::equivalent(fs::absolute(db).parent_path(), out, ec))
      throw OutputRefused("--out " + out.string() + ": would replace " + db.string() +
                          ", which is the database; expected a folder without it");
  }
  fs::create_directories(out, ec);
  if (ec) throw std::runtime_error(out.string() + ": cannot create directory: " + ec.message());
  write_report_file(out / kReportMarker,
                    "A report folder written by `rheosweep report`; a later report replaces its "
                    "files.\n",
                    db);
  // Until the real index.html replaces it (last, in one rename), the folder says that it is
  // incomplete: a report killed midway is not taken for a finished one.
  write_report_file(out / "index.html",
                    "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
                    "<title>rheosweep report: incomplete</title>\n</head>\n<body>\n<p "
                    "id=\"incomplete\">This report is incomplete: it is being written, or its "
                    "writing was interrupted. Run <code>rheosweep report</code> again.</p>\n"
                    "</body>\n</html>\n",
                    db);
}

}  // namespace rheo::analysis_detail
