#include "series_csv.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <string>
#include <string_view>

#include "rheo/series_format.hpp"
#include "rheo/store.hpp"

namespace rheo::series {
namespace {

void split_fields(std::string_view line, std::vector<std::string_view>& fields) {
  fields.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      fields.push_back(line.substr(start));
      return;
    }
    fields.push_back(line.substr(start, comma - start));
    start = comma + 1;
  }
}

bool parse_double(std::string_view text, double& value) {
  if (text.empty()) return false;
  const char* begin = text.data();
  if (*begin == '+') ++begin;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  return ec == std::errc() && ptr == end;
}

}  // namespace

std::int64_t read(const std::filesystem::path& file,
                  const std::function<void(const std::vector<std::size_t>&)>& on_header,
                  const std::function<void(std::int64_t, const std::vector<double>&)>& on_row) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw StoreError(file.string() + ": cannot open the series file");
  const std::string where = file.string() + ":";
  auto error = [&](std::size_t line_number, const std::string& what) -> SeriesFormatError {
    return SeriesFormatError(where + std::to_string(line_number) + ": " + what);
  };

  std::vector<std::size_t> columns;
  std::size_t step_field = 0;
  std::vector<double> values;
  std::int64_t samples = 0;
  std::int64_t previous_step = 0;
  std::size_t line_number = 0;
  std::string text;
  std::vector<std::string_view> fields;
  bool blank_line_pending = false;
  while (std::getline(in, text)) {
    ++line_number;
    std::string_view line(text);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    split_fields(line, fields);

    if (line_number == 1) {
      bool has_step = false;
      for (std::size_t f = 0; f < fields.size(); ++f) {
        std::size_t index = kSeriesColumns.size();
        for (std::size_t c = 0; c < kSeriesColumns.size(); ++c) {
          if (kSeriesColumns[c] == fields[f]) index = c;
        }
        if (index == kSeriesColumns.size()) {
          throw error(line_number, "unknown column '" + std::string(fields[f]) + "' in the header");
        }
        for (std::size_t seen : columns) {
          if (seen == index) {
            throw error(line_number, "column '" + std::string(fields[f]) + "' appears twice");
          }
        }
        if (index == 0) {
          has_step = true;
          step_field = f;
        }
        columns.push_back(index);
      }
      if (!has_step) throw error(line_number, "the header has no 'step' column");
      values.resize(columns.size());
      on_header(columns);
      continue;
    }
    if (blank_line_pending) throw error(line_number - 1, "empty line");
    if (line.empty()) {
      blank_line_pending = true;  // allowed only as the very last line
      continue;
    }
    if (fields.size() != columns.size()) {
      throw error(line_number, "expected " + std::to_string(columns.size()) + " fields, found " +
                                   std::to_string(fields.size()));
    }
    for (std::size_t f = 0; f < fields.size(); ++f) {
      if (!parse_double(fields[f], values[f])) {
        throw error(line_number, "column '" + std::string(kSeriesColumns[columns[f]]) +
                                     "': expected a number, found '" + std::string(fields[f]) +
                                     "'");
      }
    }
    const double step_value = values[step_field];
    if (!(std::isfinite(step_value) && step_value == std::floor(step_value) && step_value >= 0 &&
          step_value < 9.0e18)) {
      throw error(line_number, "step must be a non-negative integer, found '" +
                                   std::string(fields[step_field]) + "'");
    }
    const auto step = static_cast<std::int64_t>(step_value);
    if (samples > 0 && step <= previous_step) {
      throw error(line_number, "step " + std::to_string(step) + " does not increase (previous " +
                                   std::to_string(previous_step) + ")");
    }
    previous_step = step;
    on_row(step, values);
    ++samples;
  }
  if (line_number == 0) throw SeriesFormatError(where + "1: empty file, expected a header line");
  return samples;
}

}  // namespace rheo::series
