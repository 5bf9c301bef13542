#include <charconv>
#include <cmath>
#include <string>

#include "rheo/store.hpp"
#include "rheo/util/encode.hpp"

namespace rheo {
namespace {

void append_csv_cell(std::string& out, const nlohmann::json& cell) {
  if (cell.is_null()) return;
  if (cell.is_string()) return util::append_csv_field(out, cell.get_ref<const std::string&>());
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
  std::string text;
  RowFormatter formatter(format, [&text](std::string_view piece) { text += piece; });
  formatter.columns(result.columns);
  for (const auto& row : result.rows) formatter.row(row);
  formatter.finish();
  return text;
}

namespace {
constexpr std::size_t kFormatterPiece = std::size_t{64} * 1024;
}

RowFormatter::RowFormatter(ExportFormat format, Write write)
    : format_(format), write_(std::move(write)) {}

void RowFormatter::columns(const std::vector<std::string>& names) {
  columns_ = names;
  if (format_ == ExportFormat::json) return;
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    if (c) buffer_ += ',';
    util::append_csv_field(buffer_, columns_[c]);
  }
  buffer_ += '\n';
}

void RowFormatter::row(const std::vector<nlohmann::json>& cells) {
  if (format_ == ExportFormat::json) {
    // The array's elements as nlohmann's dump(1) of the whole array writes them: one more
    // space of indent on every line of the object's own dump(1).
    nlohmann::json object = nlohmann::json::object();
    for (std::size_t c = 0; c < columns_.size() && c < cells.size(); ++c) {
      object[columns_[c]] = cells[c];
    }
    buffer_ += rows_ == 0 ? "[\n " : ",\n ";
    const std::string text = object.dump(1, ' ', false, nlohmann::json::error_handler_t::replace);
    for (char ch : text) {
      buffer_ += ch;
      if (ch == '\n') buffer_ += ' ';
    }
  } else {
    for (std::size_t c = 0; c < cells.size(); ++c) {
      if (c) buffer_ += ',';
      append_csv_cell(buffer_, cells[c]);
    }
    buffer_ += '\n';
  }
  ++rows_;
  flush_if_full();
}

void RowFormatter::flush_if_full() {
  if (buffer_.size() >= kFormatterPiece) flush();
}

void RowFormatter::flush() {
  if (buffer_.empty()) return;
  write_(buffer_);
  buffer_.clear();
}

void RowFormatter::finish() {
  if (format_ == ExportFormat::json) buffer_ += rows_ == 0 ? "[]\n" : "\n]\n";
  flush();
}

}  // namespace rheo
