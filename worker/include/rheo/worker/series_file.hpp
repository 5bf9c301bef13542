#pragma once
// series.csv: the worker's time-series file (format: rheo/series_format.hpp and
// docs/worker-protocol.md). Appending writer with exact byte accounting (so a checkpoint can
// record the length and a resume can truncate to it) and a streaming reader.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>

#include "rheo/worker/sample.hpp"

namespace rheo::worker {

/// The header line (without '\n').
std::string series_header();

/// One data line (without '\n'): %.17g numbers; NaN written as "nan", infinities "inf"/"-inf".
std::string format_series_row(const SeriesRow& row);

class SeriesWriter {
 public:
  /// Creates FILE anew (header only). Throws std::runtime_error on I/O failure.
  static SeriesWriter create(const std::filesystem::path& file);
  /// Truncates FILE to BYTES and appends after. The first BYTES of FILE must be exactly the
  /// header and ROWS whole data rows (BYTES ends right after a '\n'), the last of them at a step
  /// <= MAX_STEP; otherwise throws std::runtime_error naming FILE with what was expected and
  /// found, and leaves FILE as it was (a checkpoint that disagrees with the series is unusable).
  static SeriesWriter resume(const std::filesystem::path& file, std::uintmax_t bytes,
                             std::int64_t rows,
                             std::int64_t max_step = std::numeric_limits<std::int64_t>::max());
  SeriesWriter(SeriesWriter&& other) noexcept;
  SeriesWriter& operator=(SeriesWriter&&) = delete;
  SeriesWriter(const SeriesWriter&) = delete;
  ~SeriesWriter();

  void append(const SeriesRow& row);
  /// Flushes to the OS (the checkpoint records bytes() after this).
  void flush();
  std::int64_t rows() const { return rows_; }
  std::uintmax_t bytes() const { return bytes_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  SeriesWriter(std::filesystem::path path, std::FILE* file, std::uintmax_t bytes,
               std::int64_t rows);
  /// The checks of resume() on the first BYTES of FILE (which holds at least BYTES).
  static void check_prefix(const std::filesystem::path& file, std::uintmax_t bytes,
                           std::int64_t rows, std::int64_t max_step);
  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
  std::uintmax_t bytes_ = 0;
  std::int64_t rows_ = 0;
};

/// Streams the data rows of FILE with index >= FIRST_ROW (0 = first data row) to VISIT.
/// Throws std::runtime_error on a malformed file (wrong header, wrong field count).
void scan_series(const std::filesystem::path& file, std::int64_t first_row,
                 const std::function<void(std::int64_t index, const SeriesRow& row)>& visit);

}  // namespace rheo::worker
