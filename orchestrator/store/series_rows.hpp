#pragma once
// Store: writing a job's time series in its stored form (db/migrations/008_series.sql,
// docs/database.md "Time series"). Private to the Store.
#include <sqlite3.h>

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "rheo/series_codec.hpp"

namespace rheo::series {

/// What a job's series needs beside its samples.
struct SeriesConstants {
  std::int64_t atoms = 0;               ///< N; 0 when unknown
  std::optional<double> mean_diameter;  ///< the worker's; estimated from the first row if absent
  double rho_p = 0;
};

/// The constants of a stored job from its spec (JOB.json document) and its result event's
/// mean_diameter.
SeriesConstants series_constants(const nlohmann::json& spec, std::optional<double> mean_diameter);

/// Collects a job's samples in step order and writes them as blocks of kSeriesBlockSamples, and
/// its series_jobs row, inside the caller's transaction.
class SeriesBlockWriter {
 public:
  SeriesBlockWriter(sqlite3* db, std::string job_id, SeriesConstants constants);
  /// ROW: every column of kSeriesColumns (NaN where absent); its step is ROW's first column.
  void add(const SeriesValues& row);
  /// Writes what is left; returns the number of samples. Nothing is written for none.
  std::int64_t finish();

 private:
  void flush();
  sqlite3* db_;
  std::string job_id_;
  SeriesConstants constants_;
  SeriesBlock block_;
  SeriesValues head_{};
  std::int64_t samples_ = 0, first_step_ = 0, last_step_ = 0;
};

/// Deletes the stored series of JOB_ID (its blocks and its series_jobs row).
void delete_job_series(sqlite3* db, const std::string& job_id);

/// Imports the worker's series file FILE for JOB_ID (replacing any stored series of the job);
/// returns the number of samples. Throws SeriesFormatError for malformed content, StoreError
/// for a file that cannot be read.
std::int64_t import_series_file(sqlite3* db, const std::string& job_id,
                                const std::filesystem::path& file,
                                const SeriesConstants& constants);

}  // namespace rheo::series
