// `rheosweep export`: a view streamed as CSV or JSON into OUT's temporary file (renamed over
// OUT only when complete) or to stdout.
#include "commands.hpp"
#include "exit_codes.hpp"
#include "rheo/output_file.hpp"

namespace rheo::cli {

int cmd_export(const std::filesystem::path& db, const std::string& format,
               const std::optional<std::filesystem::path>& out, const std::string& view,
               const Store::ExportFilter& filter, const ReadBounds& bounds) {
  if (out) refuse_database_output(*out, db);  // before anything is opened or written
  auto store = open_existing(db);
  store->set_read_limits(bounds.limits());
  const auto export_format = format == "csv" ? ExportFormat::csv : ExportFormat::json;
  std::optional<OutputFile> file;
  if (out) file.emplace(*out);
  const RowFormatter::Write write = [&file](std::string_view piece) {
    if (file) {
      file->write(piece);
    } else {
      write_stdout(piece);
    }
  };
  RowFormatter formatter(export_format, write);
  try {
    store->export_rows(view, formatter, filter);
  } catch (const StoreError& e) {
    if (!file) formatter.flush();
    throw StoreError(std::string(e.what()) + (out ? "; nothing was written to " + out->string()
                                                  : output_stopped_after(formatter.rows())));
  }
  formatter.finish();
  if (format == "json") write("\n");
  if (file) file->commit();
  return kExitSuccess;
}

}  // namespace rheo::cli
