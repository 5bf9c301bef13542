#include <charconv>
#include <cmath>
#include <string>

#include "rheo/store.hpp"

namespace rheo {
namespace {

void append_csv_field(std::string& out, const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) {
    out += text;
    return;
  }
  out += '"';
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
}

void append_csv_cell(std::string& out, const nlohmann::json& cell) {
  if (cell.is_null()) return;
  if (cell.is_string()) return append_csv_field(out, cell.get_ref<const std::string&>());
  if (cell.is_number_float()) {
    const double value = cell.get<double>();
    char buffer[32];
    const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
    if (ec == std::errc()) out.append(buffer, end);
    return;
  }
  out += cell.dump();
}

}  // namespace

std::string format_rows(const Store::QueryResult& result, ExportFormat format) {
  if (format == ExportFormat::json) {
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& row : result.rows) {
      nlohmann::json object = nlohmann::json::object();
      for (std::size_t c = 0; c < result.columns.size() && c < row.size(); ++c) {
        object[result.columns[c]] = row[c];
      }
      rows.push_back(std::move(object));
    }
    return rows.dump(1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  }
  std::string out;
  for (std::size_t c = 0; c < result.columns.size(); ++c) {
    if (c) out += ',';
    append_csv_field(out, result.columns[c]);
  }
  out += '\n';
  for (const auto& row : result.rows) {
    for (std::size_t c = 0; c < row.size(); ++c) {
      if (c) out += ',';
      append_csv_cell(out, row[c]);
    }
    out += '\n';
  }
  return out;
}

}  // namespace rheo
