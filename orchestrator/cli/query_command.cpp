// `rheosweep query`: one read-only SQL statement; CSV and JSON streamed row by row, the table
// collected (its column widths need every row).
#include <iostream>

#include "commands.hpp"
#include "exit_codes.hpp"
#include "rheo/output_file.hpp"
#include "table.hpp"

namespace rheo::cli {

int cmd_query(const std::filesystem::path& db, const std::string& sql, const std::string& format,
              const ReadBounds& bounds) {
  auto store = open_existing(db);
  store->set_read_limits(bounds.limits());
  if (format == "csv" || format == "json") {
    // Streamed: each row is printed as SQLite produces it, whatever the number of rows.
    RowFormatter formatter(format == "csv" ? ExportFormat::csv : ExportFormat::json, write_stdout);
    try {
      store->query_rows(sql, formatter);
    } catch (const StoreError& e) {
      formatter.flush();
      throw StoreError(std::string(e.what()) + output_stopped_after(formatter.rows()));
    }
    formatter.finish();
    if (format == "json") write_stdout("\n");
  } else {
    // The table's column widths need every row: collected (at most --max-rows).
    Store::QueryResult result;
    try {
      result = store->query(sql);
    } catch (const StoreError& e) {
      throw StoreError(std::string(e.what()) + output_stopped_after(0));
    }
    Table table(result.columns);
    for (const auto& row : result.rows) {
      std::vector<std::string> cells;
      for (const auto& cell : row) {
        if (cell.is_null()) {
          cells.emplace_back("NULL");
        } else if (cell.is_string()) {
          cells.push_back(cell.get<std::string>());
        } else if (cell.is_number_float()) {
          cells.push_back(format_g(cell.get<double>()));
        } else {
          cells.push_back(cell.dump());
        }
      }
      table.add(cells);
    }
    table.print(std::cout);
    std::cout << "(" << result.rows.size() << " row" << (result.rows.size() == 1 ? "" : "s")
              << ")\n";
  }
  return kExitSuccess;
}

}  // namespace rheo::cli
