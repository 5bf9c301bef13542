#include "rheo/worker/series_file.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <vector>

namespace rheo::worker {
namespace {

[[noreturn]] void io_error(const std::filesystem::path& file, const std::string& what) {
  throw std::runtime_error(file.string() + ": " + what + ": " + std::strerror(errno));
}

}  // namespace

std::string series_header() {
  std::string line;
  for (std::size_t i = 0; i < kSeriesColumns.size(); ++i) {
    if (i > 0) line += ',';
    line += kSeriesColumns[i];
  }
  return line;
}

std::string format_series_row(const SeriesRow& row) {
  std::string line;
  line.reserve(row.size() * 24);
  char buffer[40];
  for (std::size_t i = 0; i < row.size(); ++i) {
    if (i > 0) line += ',';
    const double v = row[i];
    if (std::isnan(v)) {
      line += "nan";
    } else if (std::isinf(v)) {
      line += v > 0 ? "inf" : "-inf";
    } else {
      std::snprintf(buffer, sizeof buffer, "%.17g", v);
      line += buffer;
    }
  }
  return line;
}

SeriesWriter::SeriesWriter(std::filesystem::path path, std::FILE* file, std::uintmax_t bytes,
                           std::int64_t rows)
    : path_(std::move(path)), file_(file), bytes_(bytes), rows_(rows) {}

SeriesWriter::SeriesWriter(SeriesWriter&& other) noexcept
    : path_(std::move(other.path_)), file_(other.file_), bytes_(other.bytes_), rows_(other.rows_) {
  other.file_ = nullptr;
}

SeriesWriter::~SeriesWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

SeriesWriter SeriesWriter::create(const std::filesystem::path& file) {
  std::FILE* f = std::fopen(file.c_str(), "w");
  if (f == nullptr) io_error(file, "cannot create");
  SeriesWriter writer(file, f, 0, 0);
  const std::string header = series_header() + '\n';
  if (std::fwrite(header.data(), 1, header.size(), f) != header.size())
    io_error(file, "write failed");
  writer.bytes_ = header.size();
  writer.flush();
  return writer;
}

SeriesWriter SeriesWriter::resume(const std::filesystem::path& file, std::uintmax_t bytes,
                                  std::int64_t rows, std::int64_t max_step) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(file, ec);
  if (ec) throw std::runtime_error(file.string() + ": cannot resume: " + ec.message());
  if (size < bytes) {
    throw std::runtime_error(file.string() + ": shorter (" + std::to_string(size) +
                             " bytes) than the checkpoint recorded (" + std::to_string(bytes) +
                             ")");
  }
  check_prefix(file, bytes, rows, max_step);
  std::filesystem::resize_file(file, bytes, ec);
  if (ec) throw std::runtime_error(file.string() + ": cannot truncate: " + ec.message());
  std::FILE* f = std::fopen(file.c_str(), "a");
  if (f == nullptr) io_error(file, "cannot open for appending");
  return SeriesWriter(file, f, bytes, rows);
}

void SeriesWriter::check_prefix(const std::filesystem::path& file, std::uintmax_t bytes,
                                std::int64_t rows, std::int64_t max_step) {
  const std::string where = file.string() + ": checkpoint's series_bytes " + std::to_string(bytes);
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (f == nullptr) io_error(file, "cannot open for reading");
  const std::string header = series_header() + '\n';
  std::string first_line;  // up to the header's length and one more byte
  std::string last_line;   // the last complete line read so far
  std::string line;        // the line being read
  std::int64_t lines = 0;
  char last_byte = 0;
  std::vector<char> buffer(1 << 16);
  std::uintmax_t left = bytes;
  while (left > 0) {
    const std::size_t want =
        static_cast<std::size_t>(std::min<std::uintmax_t>(left, buffer.size()));
    const std::size_t got = std::fread(buffer.data(), 1, want, f);
    if (got == 0) {
      std::fclose(f);
      io_error(file, "read failed");
    }
    left -= got;
    for (std::size_t i = 0; i < got; ++i) {
      const char c = buffer[i];
      if (lines == 0 && first_line.size() <= header.size()) first_line += c;
      if (c == '\n') {
        ++lines;
        last_line.swap(line);
        line.clear();
      } else if (line.size() < 64) {
        line += c;  // the step is the first field; the rest of the line is not needed
      }
    }
    last_byte = buffer[got - 1];
  }
  std::fclose(f);
  if (bytes == 0 || last_byte != '\n') {
    throw std::runtime_error(where + " is not at a line end (" +
                             (lines == 0 ? std::string("inside the header")
                                         : "inside data row " + std::to_string(lines)) +
                             "): expected the header and " + std::to_string(rows) +
                             " whole data rows");
  }
  if (first_line != header) {
    throw std::runtime_error(file.string() + ": line 1: not the series.csv header");
  }
  if (lines - 1 != rows) {
    throw std::runtime_error(where + ": expected " + std::to_string(rows) + " data rows, found " +
                             std::to_string(lines - 1) + " (checkpoint's series_rows)");
  }
  if (rows > 0) {
    char* end = nullptr;
    const double step = std::strtod(last_line.c_str(), &end);
    if (end == last_line.c_str() || *end != ',') {
      throw std::runtime_error(file.string() + ": line " + std::to_string(lines) +
                               ": field 1 (step) malformed");
    }
    if (step > static_cast<double>(max_step)) {
      throw std::runtime_error(file.string() + ": line " + std::to_string(lines) +
                               ": the last row kept by the checkpoint is at step " +
                               std::to_string(std::llround(step)) +
                               ", after the checkpoint's step " + std::to_string(max_step));
    }
  }
}

void SeriesWriter::append(const SeriesRow& row) {
  const std::string line = format_series_row(row) + '\n';
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size())
    io_error(path_, "write failed");
  bytes_ += line.size();
  ++rows_;
}

void SeriesWriter::flush() {
  if (std::fflush(file_) != 0) io_error(path_, "flush failed");
}

void scan_series(const std::filesystem::path& file, std::int64_t first_row,
                 const std::function<void(std::int64_t, const SeriesRow&)>& visit) {
  std::ifstream in(file);
  if (!in) io_error(file, "cannot open for reading");
  std::string line;
  if (!std::getline(in, line) || line != series_header()) {
    throw std::runtime_error(file.string() + ": line 1: not the series.csv header");
  }
  std::int64_t index = 0;
  SeriesRow row{};
  while (std::getline(in, line)) {
    if (index >= first_row) {
      const char* p = line.c_str();
      for (std::size_t i = 0; i < row.size(); ++i) {
        char* end = nullptr;
        row[i] = std::strtod(p, &end);
        const bool last = i + 1 == row.size();
        if (end == p || (last ? *end != '\0' : *end != ',')) {
          throw std::runtime_error(file.string() + ": line " + std::to_string(index + 2) +
                                   ": field " + std::to_string(i + 1) + " (" +
                                   std::string(kSeriesColumns[i]) + ") malformed");
        }
        p = end + (last ? 0 : 1);
      }
      visit(index, row);
    }
    ++index;
  }
}

}  // namespace rheo::worker
