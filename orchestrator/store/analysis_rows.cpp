// Store::replace_analysis_rows: the derived tables written by `rheosweep fit`.
#include <algorithm>
#include <cctype>

#include "rheo/store.hpp"
#include "sqlite.hpp"

namespace rheo {
namespace {

bool plain_identifier(const std::string& name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](unsigned char ch) {
    return std::isalnum(ch) || ch == '_';
  });
}

}  // namespace

void Store::replace_analysis_rows(const std::string& campaign,
                                  const std::vector<AnalysisRows>& tables) {
  if (mode_ != Mode::read_write)
    throw StoreError("writing analysis results needs a database opened read-write");
  for (const auto& t : tables) {
    if (t.table.rfind("analysis_", 0) != 0 || !plain_identifier(t.table))
      throw StoreError("replace_analysis_rows: \"" + t.table + "\" is not an analysis_* table");
    for (const auto& c : t.columns)
      if (!plain_identifier(c))
        throw StoreError("replace_analysis_rows: bad column name \"" + c + "\"");
  }
  sql::Transaction tx(db());
  for (const auto& t : tables) {
    sql::Statement del(db(), "DELETE FROM " + t.table + " WHERE campaign = ?1");
    del.bind(1, campaign).run();
    if (t.rows.empty()) continue;
    std::string insert = "INSERT INTO " + t.table + " (";
    std::string values;
    for (std::size_t k = 0; k < t.columns.size(); ++k) {
      insert += (k ? ", \"" : "\"") + t.columns[k] + "\"";
      values += (k ? ", ?" : "?") + std::to_string(k + 1);
    }
    sql::Statement stmt(db(), insert + ") VALUES (" + values + ")");
    for (const auto& row : t.rows) {
      if (row.size() != t.columns.size())
        throw StoreError("replace_analysis_rows: " + t.table + ": a row has " +
                         std::to_string(row.size()) + " cells for " +
                         std::to_string(t.columns.size()) + " columns");
      for (std::size_t k = 0; k < row.size(); ++k) {
        const int index = static_cast<int>(k + 1);
        const auto& cell = row[k];
        if (cell.is_null()) {
          stmt.bind_null(index);
        } else if (cell.is_boolean()) {
          stmt.bind(index, static_cast<std::int64_t>(cell.get<bool>() ? 1 : 0));
        } else if (cell.is_number_integer()) {
          stmt.bind(index, cell.get<std::int64_t>());
        } else if (cell.is_number()) {
          stmt.bind(index, cell.get<double>());
        } else if (cell.is_string()) {
          stmt.bind(index, cell.get<std::string>());
        } else {
          stmt.bind(index, cell.dump());
        }
      }
      stmt.run();
    }
  }
  tx.commit();
}

}  // namespace rheo
