// bench_series: what a stored sample costs and how fast series go in and out.
// Usage: bench_series DB TOTAL_SAMPLES SERIES.csv [SERIES.csv ...]
//        bench_series --fill DB SERIES.csv   (bench/scale: gives every job of DB that has a result
//                                             but no series SERIES.csv's rows as its series)
// Imports the given worker series files (each as many times as needed, as distinct jobs) into
// a fresh database DB until it holds TOTAL_SAMPLES samples, then prints: bytes per sample of
// each column group (encoded blocks), of the database file, the import rate (series.csv to
// committed blocks), and read-back rates (measured columns only; every column with the derived
// ones recomputed; a SQL aggregate over the samples virtual table).
#include <sqlite3.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "rheo/series_codec.hpp"
#include "rheo/store.hpp"
#include "series_csv.hpp"
#include "series_reader.hpp"
#include "series_rows.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

void exec(sqlite3* db, const std::string& sql) {
  char* error = nullptr;
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error) != SQLITE_OK) {
    std::string m = error ? error : "?";
    sqlite3_free(error);
    throw std::runtime_error(m + " in " + sql);
  }
}

std::string group_of(std::string_view column) {
  if (column == "step" || column == "time") return "clock (step, time)";
  if (column.starts_with("sigma_")) return "stress (6)";
  if (column.starts_with("fabric_")) return "fabric (6)";
  if (column == "lx" || column == "ly" || column == "lz" || column == "xy" || column == "xz" ||
      column == "yz")
    return "box (6)";
  return std::string(column);
}

}  // namespace

/// --fill: the rows of FILE as the series of every job with a result and no series.
int fill(const fs::path& db_path, const fs::path& file) {
  std::vector<rheo::SeriesValues> rows;
  std::vector<std::size_t> columns;
  rheo::series::read(
      file, [&](const std::vector<std::size_t>& header) { columns = header; },
      [&](std::int64_t, const std::vector<double>& values) {
        rheo::SeriesValues row;
        row.fill(std::nan(""));
        for (std::size_t f = 0; f < values.size(); ++f) row[columns[f]] = values[f];
        rows.push_back(row);
      });
  auto store = rheo::Store::open(db_path, rheo::Store::Mode::read_write);
  std::vector<std::string> jobs;
  {
    sqlite3_stmt* stmt = nullptr;
    sqlite3_prepare_v2(store->handle(),
                       "SELECT job_id FROM results WHERE job_id NOT IN "
                       "(SELECT job_id FROM series_jobs) ORDER BY job_id",
                       -1, &stmt, nullptr);
    while (sqlite3_step(stmt) == SQLITE_ROW) {
      jobs.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0)));
    }
    sqlite3_finalize(stmt);
  }
  const auto t = Clock::now();
  for (const std::string& job : jobs) store->store_series(job, rows, 1.0);
  std::printf("%zu jobs given %zu samples each in %.1f s\n", jobs.size(), rows.size(),
              seconds_since(t));
  return 0;
}

int run(int argc, char** argv) {
  if (argc == 4 && std::string(argv[1]) == "--fill") return fill(argv[2], argv[3]);
  if (argc < 4) {
    std::fprintf(stderr, "usage: bench_series DB TOTAL_SAMPLES SERIES.csv [SERIES.csv ...]\n");
    return 2;
  }
  const fs::path db_path = argv[1];
  const long long total = std::stoll(argv[2]);
  std::vector<fs::path> files(argv + 3, argv + argc);
  fs::remove(db_path);
  fs::remove(db_path.string() + "-wal");
  fs::remove(db_path.string() + "-shm");
  auto store = rheo::Store::open(db_path, rheo::Store::Mode::read_write);
  sqlite3* db = store->handle();

  // Column groups, from one encoding of each file in blocks of kSeriesBlockSamples.
  std::map<std::string, double> group_bytes;
  long long encoded_samples = 0;
  for (const fs::path& file : files) {
    exec(db, "BEGIN");
    exec(db,
         "INSERT INTO jobs (job_id, N, P, mu_ext, realization, seed, spec, job_dir, created_at) "
         "VALUES ('probe', 1000, 1, 1, 0, 1, '{\"N\": 1000}', '/tmp/probe', 'now')");
    rheo::series::import_series_file(db, "probe", file, {1000, std::nullopt, 1.91});
    sqlite3_stmt* stmt = nullptr;
    sqlite3_prepare_v2(db, "SELECT data FROM series_blocks WHERE job_id = 'probe'", -1, &stmt,
                       nullptr);
    rheo::SeriesBlock block;
    while (sqlite3_step(stmt) == SQLITE_ROW) {
      const std::string_view bytes(static_cast<const char*>(sqlite3_column_blob(stmt, 0)),
                                   static_cast<std::size_t>(sqlite3_column_bytes(stmt, 0)));
      rheo::decode_series_block(bytes, block);
      const rheo::EncodedSeriesBlock again = rheo::encode_series_block(block, 1000);
      for (std::size_t c = 0; c < rheo::kStoredSeriesColumns.size(); ++c) {
        group_bytes[group_of(rheo::kStoredSeriesColumns[c])] +=
            static_cast<double>(again.column_bytes[c]);
      }
      encoded_samples += static_cast<long long>(block.size());
    }
    sqlite3_finalize(stmt);
    exec(db, "ROLLBACK");
  }
  std::printf("series benchmark: %zu series file(s), %lld samples encoded\n", files.size(),
              encoded_samples);
  double sum = 0;
  for (const auto& [group, bytes] : group_bytes) {
    std::printf("  %-22s %7.2f B/sample\n", group.c_str(),
                bytes / static_cast<double>(encoded_samples));
    sum += bytes;
  }
  std::printf("  %-22s %7.2f B/sample (blocks)\n", "all measured columns",
              sum / static_cast<double>(encoded_samples));

  // Import until TOTAL samples.
  long long stored = 0, jobs = 0;
  double import_s = 0;
  while (stored < total) {
    for (const fs::path& file : files) {
      if (stored >= total) break;
      const std::string id = "job" + std::to_string(jobs++);
      exec(db, "BEGIN IMMEDIATE");
      exec(db,
           "INSERT INTO jobs (job_id, N, P, mu_ext, realization, seed, spec, job_dir, "
           "created_at) VALUES ('" +
               id + "', 1000, 1, 1, 0, 1, '{\"N\": 1000}', '/tmp/" + id + "', 'now')");
      const auto t = Clock::now();
      stored += rheo::series::import_series_file(db, id, file, {1000, std::nullopt, 1.91});
      exec(db, "COMMIT");
      import_s += seconds_since(t);
    }
  }
  exec(db, "PRAGMA wal_checkpoint(TRUNCATE)");
  const auto db_bytes = static_cast<double>(fs::file_size(db_path));
  std::printf("database: %lld jobs, %lld samples, %.1f MB, %.2f B/sample\n", jobs, stored,
              db_bytes / 1e6, db_bytes / static_cast<double>(stored));
  std::printf("import (series.csv -> committed blocks): %.0f samples/s (%.2f s)\n",
              static_cast<double>(stored) / import_s, import_s);

  // The two halves of an import: reading series.csv, and encoding and writing parsed rows.
  {
    std::vector<rheo::SeriesValues> rows;
    std::vector<std::size_t> columns;
    const auto t = Clock::now();
    rheo::series::read(
        files.front(), [&](const std::vector<std::size_t>& header) { columns = header; },
        [&](std::int64_t, const std::vector<double>& values) {
          rheo::SeriesValues row{};
          for (std::size_t f = 0; f < values.size(); ++f) row[columns[f]] = values[f];
          rows.push_back(row);
        },
        true);
    const double parse_s = seconds_since(t);
    exec(db,
         "INSERT INTO jobs (job_id, N, P, mu_ext, realization, seed, spec, job_dir, created_at) "
         "VALUES ('parsed', 1000, 1, 1, 0, 1, '{\"N\": 1000}', '/tmp/parsed', 'now')");
    const auto t2 = Clock::now();
    store->store_series("parsed", rows, 1.0);
    const double store_s = seconds_since(t2);
    std::printf(
        "  of which reading series.csv: %.0f samples/s; encoding and committing parsed "
        "rows: %.0f samples/s (%zu samples)\n",
        static_cast<double>(rows.size()) / parse_s, static_cast<double>(rows.size()) / store_s,
        rows.size());
  }

  // Read back: every job once.
  auto rate = [&](const char* what, bool derive) {
    rheo::series::JobSeriesReader reader(db, "main");
    rheo::SeriesValues row{};
    long long rows = 0;
    double check = 0;
    const auto t = Clock::now();
    for (long long j = 0; j < jobs; ++j) {
      reader.start("job" + std::to_string(j),
                   derive
                       ? rheo::series::JobSeriesReader::kEveryColumn
                       : (std::uint64_t{1} << 0) | (std::uint64_t{1} << rheo::series_index("phi")));
      while (reader.next(row)) {
        ++rows;
        check += row[derive ? rheo::series_index("mu") : rheo::series_index("phi")];
      }
    }
    const double s = seconds_since(t);
    std::printf("read %-38s %.0f samples/s (%lld samples in %.2f s; checksum %.6g)\n", what,
                static_cast<double>(rows) / s, rows, s, check);
  };
  rate("(step and phi):", false);
  rate("(every column, derived recomputed):", true);
  store.reset();
  {
    auto reader_store = rheo::Store::open(db_path, rheo::Store::Mode::read_only);
    const auto t = Clock::now();
    const auto r =
        reader_store->query("SELECT count(*), avg(phi) FROM samples WHERE job_id = 'job0'");
    std::printf("SQL: one job's count(*), avg(phi) through the samples table: %.3f s\n",
                seconds_since(t));
    const auto t2 = Clock::now();
    const auto r2 =
        reader_store->query("SELECT count(*), avg(mu) FROM samples WHERE job_id = 'job0'");
    std::printf("SQL: one job's count(*), avg(mu) (derived): %.3f s\n", seconds_since(t2));
    (void)r;
    (void)r2;
  }
  return 0;
}

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_series: %s\n", e.what());
    return 1;
  }
}
