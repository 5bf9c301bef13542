#pragma once
// Plain-text tables for the CLI: columns padded to their widest cell, numbers right-aligned.
#include <algorithm>
#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

#include "rheo/util/encode.hpp"

namespace rheo::cli {

/// printf's %g: the CLI's way of printing P, mu_ext and costs.
inline std::string format_g(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", value);
  return buf;
}

class Table {
 public:
  explicit Table(std::vector<std::string> header) : header_(std::move(header)) {
    for (auto& cell : header_) cell = util::terminal_text(cell);
  }
  /// Adds ROW; control characters in its cells (from a worker or a database) are shown as
  /// escapes, so a cell cannot break the layout or send a terminal escape sequence.
  void add(std::vector<std::string> row) {
    row.resize(header_.size());
    for (auto& cell : row) cell = util::terminal_text(cell);
    rows_.push_back(std::move(row));
  }
  void print(std::ostream& out) const {
    std::vector<std::size_t> width(header_.size());
    std::vector<bool> numeric(header_.size(), true);
    for (std::size_t c = 0; c < header_.size(); ++c) width[c] = header_[c].size();
    for (const auto& row : rows_) {
      for (std::size_t c = 0; c < row.size(); ++c) {
        width[c] = std::max(width[c], row[c].size());
        if (!looks_numeric(row[c])) numeric[c] = false;
      }
    }
    auto line = [&](const std::vector<std::string>& cells) {
      std::string text;
      for (std::size_t c = 0; c < cells.size(); ++c) {
        const std::string pad(width[c] - cells[c].size(), ' ');
        if (c) text += "  ";
        text += numeric[c] ? pad + cells[c] : cells[c] + (c + 1 == cells.size() ? "" : pad);
      }
      while (!text.empty() && text.back() == ' ') text.pop_back();
      out << text << '\n';
    };
    line(header_);
    std::vector<std::string> rule;
    rule.reserve(width.size());
    for (auto w : width) rule.emplace_back(w, '-');
    line(rule);
    for (const auto& row : rows_) line(row);
  }

 private:
  static bool looks_numeric(const std::string& s) {
    if (s.empty() || s == "NULL") return true;
    return s.find_first_not_of("0123456789.eE+-") == std::string::npos;
  }
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

}  // namespace rheo::cli
