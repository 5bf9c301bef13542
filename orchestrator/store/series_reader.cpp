#include "series_reader.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace rheo::series {
namespace {

[[noreturn]] void sqlite_failure(sqlite3* db, const std::string& what) {
  throw std::runtime_error(what + ": " + sqlite3_errmsg(db));
}

sqlite3_stmt* prepare(sqlite3* db, const std::string& sql) {
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) {
    sqlite_failure(db, "reading the stored series");
  }
  return stmt;
}

std::string_view blob_of(sqlite3_stmt* stmt, int column) {
  const void* data = sqlite3_column_blob(stmt, column);
  const int size = sqlite3_column_bytes(stmt, column);
  return data == nullptr
             ? std::string_view()
             : std::string_view(static_cast<const char*>(data), static_cast<std::size_t>(size));
}

}  // namespace

std::string sql_identifier(const std::string& name) {
  std::string out = "\"";
  for (char c : name) {
    out += c;
    if (c == '"') out += '"';
  }
  return out + "\"";
}

std::string encode_head_row(const SeriesValues& row) {
  std::string out;
  out.reserve(row.size() * 8);
  for (double v : row) {
    const auto b = std::bit_cast<std::uint64_t>(v);
    for (int k = 0; k < 8; ++k) out += static_cast<char>((b >> (8 * k)) & 0xff);
  }
  return out;
}

SeriesValues decode_head_row(std::string_view bytes) {
  SeriesValues row{};
  if (bytes.size() != row.size() * 8) {
    throw SeriesCodecError("series_jobs.head: " + std::to_string(bytes.size()) +
                           " bytes, expected " + std::to_string(row.size() * 8));
  }
  for (std::size_t i = 0; i < row.size(); ++i) {
    std::uint64_t b = 0;
    for (int k = 0; k < 8; ++k) {
      b |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[i * 8 + k])) << (8 * k);
    }
    row[i] = std::bit_cast<double>(b);
  }
  return row;
}

JobSeriesReader::JobSeriesReader(sqlite3* db, const std::string& schema) : db_(db) {
  const std::string s = sql_identifier(schema);
  head_ = prepare(db, "SELECT samples, mean_diameter, rho_p, head FROM " + s +
                          ".series_jobs WHERE job_id = ?1");
  try {
    blocks_ = prepare(db, "SELECT data FROM " + s +
                              ".series_blocks WHERE job_id = ?1 AND last_step >= ?2 AND "
                              "first_step <= ?3 ORDER BY first_step");
  } catch (...) {
    sqlite3_finalize(head_);
    throw;
  }
}

JobSeriesReader::~JobSeriesReader() {
  sqlite3_finalize(head_);
  sqlite3_finalize(blocks_);
}

namespace {

/// The stored columns READ needs: those it asks for, and what its derived ones follow from.
StoredColumnMask stored_columns_for(JobSeriesReader::ColumnSet columns, bool derive) {
  StoredColumnMask mask = 1;  // step
  auto add = [&mask](std::string_view name) {
    for (std::size_t c = 0; c < kStoredSeriesColumns.size(); ++c) {
      if (kStoredSeriesColumns[c] == name) mask |= StoredColumnMask{1} << c;
    }
  };
  for (std::size_t i = 0; i < kSeriesColumns.size(); ++i) {
    if ((columns >> i & 1) != 0) add(kSeriesColumns[i]);
  }
  if (derive) {
    for (const char* name : {"time", "lx", "ly", "lz", "xy", "xz", "yz", "sigma_xx", "sigma_yy",
                             "sigma_zz", "sigma_xy", "sigma_xz", "sigma_yz", "fabric_xx",
                             "fabric_yy", "fabric_zz", "fabric_xy", "fabric_xz", "fabric_yz"}) {
      add(name);
    }
  }
  return mask;
}

}  // namespace

bool JobSeriesReader::start(std::string_view job_id, ColumnSet columns, std::int64_t min_step,
                            std::int64_t max_step) {
  bool derive = false;
  for (std::size_t i = 0; i < kSeriesColumns.size(); ++i) {
    if ((columns >> i & 1) != 0 && is_derived_series_column(kSeriesColumns[i])) derive = true;
  }
  with_beta_ = (columns >> series_index("beta") & 1) != 0;
  stored_ = stored_columns_for(columns, derive);
  done_ = true;
  block_.clear();
  in_block_ = 0;
  index_ = 0;
  derive_ = derive;
  min_step_ = min_step;
  max_step_ = max_step;
  sqlite3_reset(head_);
  sqlite3_bind_text(head_, 1, job_id.data(), static_cast<int>(job_id.size()), SQLITE_TRANSIENT);
  const int rc = sqlite3_step(head_);
  if (rc == SQLITE_DONE) return false;
  if (rc != SQLITE_ROW) sqlite_failure(db_, "reading series_jobs");
  head_row_.samples = sqlite3_column_int64(head_, 0);
  head_row_.mean_diameter = sqlite3_column_double(head_, 1);
  head_row_.rho_p = sqlite3_column_double(head_, 2);
  head_row_.first_row = decode_head_row(blob_of(head_, 3));
  sqlite3_reset(head_);
  sqlite3_reset(blocks_);
  sqlite3_bind_text(blocks_, 1, job_id.data(), static_cast<int>(job_id.size()), SQLITE_TRANSIENT);
  // The derived columns need every sample before the first one returned.
  sqlite3_bind_int64(blocks_, 2, derive ? std::numeric_limits<std::int64_t>::min() : min_step);
  sqlite3_bind_int64(blocks_, 3, max_step);
  done_ = false;
  return true;
}

bool JobSeriesReader::load_next_block() {
  const int rc = sqlite3_step(blocks_);
  if (rc == SQLITE_DONE) return false;
  if (rc != SQLITE_ROW) sqlite_failure(db_, "reading series_blocks");
  decode_series_block(blob_of(blocks_, 0), block_, stored_);
  in_block_ = 0;
  return true;
}

bool JobSeriesReader::next(SeriesValues& row) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  while (!done_) {
    if (in_block_ >= block_.size() && !load_next_block()) {
      done_ = true;
      sqlite3_reset(blocks_);
      return false;
    }
    const std::int64_t step = block_.steps[in_block_];
    if (step > max_step_) {
      done_ = true;
      sqlite3_reset(blocks_);
      return false;
    }
    if (derive_ && index_ == 0) {
      row = head_row_.first_row;
      block_.fill_row(in_block_, row);
      history_ = history_after_first_sample(row);
    } else if (derive_) {
      block_.fill_row(in_block_, row);
      derive_series_columns(row, head_row_.mean_diameter, head_row_.rho_p, history_, with_beta_);
    } else {
      row.fill(nan);
      block_.fill_row(in_block_, row);
    }
    ++in_block_;
    ++index_;
    if (step >= min_step_) return true;
  }
  return false;
}

}  // namespace rheo::series
