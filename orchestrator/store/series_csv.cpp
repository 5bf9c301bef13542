#include "series_csv.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <string_view>

#include "rheo/series_derive.hpp"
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

bool equals_ignoring_case(std::string_view text, std::string_view lower) {
  if (text.size() != lower.size()) return false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c =
        text[i] >= 'A' && text[i] <= 'Z' ? static_cast<char>(text[i] - 'A' + 'a') : text[i];
    if (c != lower[i]) return false;
  }
  return true;
}

/// The lines of a file, read in large chunks (std::getline on a stream was most of an import).
class LineReader {
 public:
  static constexpr std::size_t kMaxLine = std::size_t{1} << 20;
  explicit LineReader(std::FILE* file) : file_(file), buffer_(kMaxLine + 1) {}
  /// The next line without its '\n' (the last one also without), or false at the end; a line
  /// longer than kMaxLine bytes gives false with too_long() set.
  bool next(std::string_view& line) {
    while (true) {
      const char* begin = buffer_.data() + pos_;
      if (const void* nl = std::memchr(begin, '\n', end_ - pos_)) {
        const auto length = static_cast<std::size_t>(static_cast<const char*>(nl) - begin);
        line = std::string_view(begin, length);
        pos_ += length + 1;
        return true;
      }
      if (eof_) {
        if (pos_ == end_) return false;
        line = std::string_view(begin, end_ - pos_);
        pos_ = end_;
        return true;
      }
      if (end_ - pos_ >= kMaxLine) {
        too_long_ = true;
        return false;
      }
      std::memmove(buffer_.data(), begin, end_ - pos_);
      end_ -= pos_;
      pos_ = 0;
      const std::size_t got = std::fread(buffer_.data() + end_, 1, buffer_.size() - end_, file_);
      end_ += got;
      if (got == 0) {
        if (std::ferror(file_) != 0) failed_ = true;
        eof_ = true;
      }
    }
  }
  bool too_long() const { return too_long_; }
  bool failed() const { return failed_; }

 private:
  std::FILE* file_;
  std::vector<char> buffer_;
  std::size_t pos_ = 0, end_ = 0;
  bool eof_ = false, too_long_ = false, failed_ = false;
};

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

}  // namespace

bool is_number_text(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (!text.empty() && text.front() == '-') text.remove_prefix(1);
  if (text.empty()) return false;
  if (equals_ignoring_case(text, "inf") || equals_ignoring_case(text, "infinity")) return true;
  if (text.size() >= 3 && equals_ignoring_case(text.substr(0, 3), "nan")) {
    const std::string_view rest = text.substr(3);
    if (rest.empty()) return true;
    if (rest.size() < 2 || rest.front() != '(' || rest.back() != ')') return false;
    for (char c : rest.substr(1, rest.size() - 2)) {
      if (!(is_digit(c) || c == '_' || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'))) {
        return false;
      }
    }
    return true;
  }
  std::size_t i = 0, digits = 0;
  while (i < text.size() && is_digit(text[i])) ++i, ++digits;
  if (i < text.size() && text[i] == '.') {
    ++i;
    while (i < text.size() && is_digit(text[i])) ++i, ++digits;
  }
  if (digits == 0) return false;
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    if (i < text.size() && (text[i] == '+' || text[i] == '-')) ++i;
    std::size_t exponent_digits = 0;
    while (i < text.size() && is_digit(text[i])) ++i, ++exponent_digits;
    if (exponent_digits == 0) return false;
  }
  return i == text.size();
}

std::int64_t read(const std::filesystem::path& file,
                  const std::function<void(const std::vector<std::size_t>&)>& on_header,
                  const std::function<void(std::int64_t, const std::vector<double>&)>& on_row,
                  bool derived_in_first_row_only) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> in(std::fopen(file.c_str(), "rb"), &std::fclose);
  if (!in) throw StoreError(file.string() + ": cannot open the series file");
  LineReader lines(in.get());
  const std::string where = file.string() + ":";
  auto error = [&](std::size_t line_number, const std::string& what) -> SeriesFormatError {
    return SeriesFormatError(where + std::to_string(line_number) + ": " + what);
  };

  std::vector<std::size_t> columns;
  std::vector<bool> skip;  // per field: checked, not converted (derived_in_first_row_only)
  std::size_t step_field = 0;
  std::vector<double> values;
  std::int64_t samples = 0;
  std::int64_t previous_step = 0;
  std::size_t line_number = 0;
  std::vector<std::string_view> fields;
  bool blank_line_pending = false;
  std::string_view line;
  while (lines.next(line)) {
    ++line_number;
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
      skip.assign(columns.size(), false);
      if (derived_in_first_row_only) {
        for (std::size_t f = 0; f < columns.size(); ++f) {
          skip[f] = is_derived_series_column(kSeriesColumns[columns[f]]);
        }
      }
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
    const bool convert_all = samples == 0;
    for (std::size_t f = 0; f < fields.size(); ++f) {
      if (!convert_all && skip[f]) {
        values[f] = std::numeric_limits<double>::quiet_NaN();
        if (is_number_text(fields[f])) continue;
      } else if (parse_double(fields[f], values[f])) {
        continue;
      }
      throw error(line_number, "column '" + std::string(kSeriesColumns[columns[f]]) +
                                   "': expected a number, found '" + std::string(fields[f]) + "'");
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
  if (lines.too_long()) {
    throw error(line_number + 1, "longer than " + std::to_string(LineReader::kMaxLine) + " bytes");
  }
  if (lines.failed()) throw StoreError(file.string() + ": read error");
  if (line_number == 0) throw SeriesFormatError(where + "1: empty file, expected a header line");
  return samples;
}

}  // namespace rheo::series
