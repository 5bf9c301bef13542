#pragma once
// Reading a job's stored time series back (docs/database.md, "Time series"): its blocks in step
// order, decoded, with the derived columns recomputed (series_derive.hpp). Private to the Store
// and to the `samples` virtual table; only the SQLite C API (sqlite_api.hpp), so that the
// loadable extension can use it too.
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include "rheo/series_codec.hpp"
#include "sqlite_api.hpp"

namespace rheo::series {

/// What the Store keeps of a job's series beside its blocks (table series_jobs).
struct SeriesHead {
  std::int64_t samples = 0;
  double mean_diameter = 0;
  double rho_p = 0;
  SeriesValues first_row{};  ///< the first sample, every column as the worker wrote it
};

/// NAME as an SQL identifier ("...", '"' doubled): the schema a statement of the reader names.
std::string sql_identifier(const std::string& name);

/// The first row's bytes in series_jobs.head: kSeriesColumns.size() doubles, little-endian.
std::string encode_head_row(const SeriesValues& row);
/// Throws SeriesCodecError for a blob of another size.
SeriesValues decode_head_row(std::string_view bytes);

/// Reads one job's series at a time from the database SCHEMA of DB. Not thread-safe; the
/// statements it prepares live as long as it does.
class JobSeriesReader {
 public:
  JobSeriesReader(sqlite3* db, const std::string& schema);
  ~JobSeriesReader();
  JobSeriesReader(const JobSeriesReader&) = delete;
  JobSeriesReader& operator=(const JobSeriesReader&) = delete;

  /// Bit i: column kSeriesColumns[i].
  using ColumnSet = std::uint64_t;
  static constexpr ColumnSet kEveryColumn = (ColumnSet{1} << kSeriesColumns.size()) - 1;

  /// Starts on JOB_ID's samples with step in [min_step, max_step]. Only the columns of COLUMNS
  /// are sure to be filled (the others may be NaN); without a derived column among them, blocks
  /// before MIN_STEP are skipped. Returns false when the job has no stored series. Throws
  /// std::runtime_error for an SQLite error, SeriesCodecError for a block that does not decode.
  bool start(std::string_view job_id, ColumnSet columns = kEveryColumn,
             std::int64_t min_step = std::numeric_limits<std::int64_t>::min(),
             std::int64_t max_step = std::numeric_limits<std::int64_t>::max());
  /// The next row, or false at the end. Throws as start().
  bool next(SeriesValues& row);

 private:
  bool load_next_block();

  sqlite3* db_;
  sqlite3_stmt* head_ = nullptr;
  sqlite3_stmt* blocks_ = nullptr;
  bool derive_ = false;
  bool with_beta_ = true;
  StoredColumnMask stored_ = kAllStoredColumns;
  std::int64_t min_step_ = 0, max_step_ = 0;
  SeriesHead head_row_;
  SampleHistory history_;
  SeriesBlock block_;
  std::size_t in_block_ = 0;
  std::int64_t index_ = 0;  /// rows of the job read so far
  bool done_ = true;
};

}  // namespace rheo::series
