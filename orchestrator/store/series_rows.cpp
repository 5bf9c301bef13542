// Store: the stored time series (db/migrations/008_series.sql, docs/database.md "Time series"):
// importing a worker's series file, reading a job's samples back, and moving the rows of a
// database from before schema 8 to the compact form.
#include "series_rows.hpp"

#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "rheo/job_spec.hpp"
#include "rheo/store.hpp"
#include "series_csv.hpp"
#include "series_reader.hpp"
#include "sqlite.hpp"

namespace rheo {
namespace series {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// dbar from a row's own I = g dbar sqrt(rho_p / P), for results that do not report it.
std::optional<double> estimated_mean_diameter(const SeriesValues& row, double rho_p) {
  const double I = row[series_index("I")], g = row[series_index("shear_rate")],
               P = row[series_index("pressure")];
  if (!(std::isfinite(I) && g > 0 && P > 0 && rho_p > 0)) return std::nullopt;
  return I / (g * std::sqrt(rho_p / P));
}

}  // namespace

SeriesConstants series_constants(const nlohmann::json& spec, std::optional<double> mean_diameter) {
  SeriesConstants c;
  c.mean_diameter = mean_diameter;
  c.rho_p = ProtocolParams{}.rho_p;
  if (spec.is_object()) {
    if (auto n = spec.find("N"); n != spec.end() && n->is_number_integer()) {
      c.atoms = n->get<std::int64_t>();
    }
    if (auto p = spec.find("protocol"); p != spec.end() && p->is_object()) {
      if (auto r = p->find("rho_p"); r != p->end() && r->is_number()) c.rho_p = r->get<double>();
    }
  }
  return c;
}

SeriesBlockWriter::SeriesBlockWriter(sqlite3* db, std::string job_id, SeriesConstants constants)
    : db_(db), job_id_(std::move(job_id)), constants_(constants) {}

void SeriesBlockWriter::add(const SeriesValues& row) {
  const auto step = static_cast<std::int64_t>(row[0]);
  if (samples_ == 0) {
    head_ = row;
    first_step_ = step;
    if (!constants_.mean_diameter) {
      constants_.mean_diameter = estimated_mean_diameter(row, constants_.rho_p);
    }
  } else if (!constants_.mean_diameter) {
    constants_.mean_diameter = estimated_mean_diameter(row, constants_.rho_p);
  }
  last_step_ = step;
  ++samples_;
  block_.push_back(step, row);
  if (block_.size() == kSeriesBlockSamples) flush();
}

void SeriesBlockWriter::flush() {
  if (block_.size() == 0) return;
  const EncodedSeriesBlock encoded = encode_series_block(block_, constants_.atoms);
  sql::Statement insert(db_,
                        "INSERT INTO series_blocks (job_id, first_step, last_step, samples, data) "
                        "VALUES (?, ?, ?, ?, ?)");
  insert.bind(1, job_id_)
      .bind(2, block_.steps.front())
      .bind(3, block_.steps.back())
      .bind(4, static_cast<std::int64_t>(block_.size()))
      .bind_blob(5, encoded.bytes)
      .run();
  block_.clear();
}

std::int64_t SeriesBlockWriter::finish() {
  flush();
  if (samples_ == 0) return 0;
  sql::Statement insert(db_,
                        "INSERT INTO series_jobs (job_id, samples, first_step, last_step, atoms, "
                        "mean_diameter, rho_p, head) VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
  insert.bind(1, job_id_)
      .bind(2, samples_)
      .bind(3, first_step_)
      .bind(4, last_step_)
      .bind(5, constants_.atoms)
      .bind(6, constants_.mean_diameter)
      .bind(7, constants_.rho_p)
      .bind_blob(8, encode_head_row(head_))
      .run();
  return samples_;
}

void delete_job_series(sqlite3* db, const std::string& job_id) {
  sql::Statement(db, "DELETE FROM series_blocks WHERE job_id = ?").bind(1, job_id).run();
  sql::Statement(db, "DELETE FROM series_jobs WHERE job_id = ?").bind(1, job_id).run();
}

std::int64_t import_series_file(sqlite3* db, const std::string& job_id,
                                const std::filesystem::path& file,
                                const SeriesConstants& constants) {
  delete_job_series(db, job_id);
  SeriesBlockWriter writer(db, job_id, constants);
  std::vector<std::size_t> columns;
  SeriesValues row{};
  series::read(
      file, [&](const std::vector<std::size_t>& header) { columns = header; },
      [&](std::int64_t step, const std::vector<double>& values) {
        row.fill(kNaN);
        for (std::size_t f = 0; f < values.size(); ++f) row[columns[f]] = values[f];
        row[0] = static_cast<double>(step);
        writer.add(row);
      },
      /*derived_in_first_row_only=*/true);
  return writer.finish();
}

}  // namespace series

void Store::store_series(const std::string& job_id, const std::vector<SeriesValues>& rows,
                         double mean_diameter) {
  sql::Transaction tx(db());
  sql::Statement spec(db(), "SELECT spec FROM jobs WHERE job_id = ?");
  spec.bind(1, job_id);
  if (!spec.step()) throw StoreError("job " + job_id + ": no such job");
  const nlohmann::json doc = nlohmann::json::parse(spec.text(0), nullptr, false);
  series::delete_job_series(db(), job_id);
  series::SeriesBlockWriter writer(db(), job_id, series::series_constants(doc, mean_diameter));
  double previous = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (i > 0 && !(rows[i][0] > previous)) {
      throw StoreError("job " + job_id + ": series row " + std::to_string(i + 1) +
                       ": step does not increase");
    }
    previous = rows[i][0];
    writer.add(rows[i]);
  }
  writer.finish();
  tx.commit();
}

std::vector<RecordedSeries> Store::recorded_series(std::int64_t campaign_id) const {
  sql::Statement stmt(
      db(),
      "SELECT j.job_id, j.job_dir, coalesce(CASE WHEN json_valid(r.raw) AND "
      "json_type(r.raw, '$.series_file') = 'text' THEN json_extract(r.raw, "
      "'$.series_file') END, 'series.csv') FROM campaign_jobs cj JOIN jobs j USING (job_id) "
      "JOIN series_jobs s USING (job_id) JOIN results r USING (job_id) "
      "WHERE cj.campaign_id = ? ORDER BY j.job_id");
  stmt.bind(1, campaign_id);
  std::vector<RecordedSeries> out;
  while (stmt.step()) out.push_back({stmt.text(0), stmt.text(1), stmt.text(2)});
  return out;
}

// --- reading back ------------------------------------------------------------------------

void Store::scan_samples(const std::string& job_id, std::int64_t first_row,
                         const std::function<void(const SeriesValues&)>& visit) const {
  series::JobSeriesReader reader(db(), "main");
  try {
    if (!reader.start(job_id)) return;
    SeriesValues row{};
    std::int64_t index = 0;
    while (reader.next(row)) {
      if (index++ >= first_row) visit(row);
    }
  } catch (const SeriesCodecError& e) {
    throw StoreError("job " + job_id + ": stored series: " + e.what());
  } catch (const StoreError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw StoreError("job " + job_id + ": " + e.what());
  }
}

// --- schema 8: moving the rows of samples_v7 -------------------------------------------------

namespace {

bool same_value(double a, double b) {
  return (std::isnan(a) && std::isnan(b)) ||
         std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

}  // namespace

void Store::finish_series_migration() {
  {
    sql::Statement exists(
        db(), "SELECT 1 FROM sqlite_schema WHERE type = 'table' AND name = 'samples_v7'");
    if (!exists.step()) return;
  }
  std::int64_t jobs_left = 0;
  {
    sql::Statement count(db(), "SELECT count(DISTINCT job_id) FROM samples_v7");
    count.step();
    jobs_left = count.int64(0);
  }
  std::string columns;
  for (std::size_t i = 0; i < kSeriesColumns.size(); ++i) {
    columns += (i > 0 ? ", \"" : "\"") + std::string(kSeriesColumns[i]) + "\"";
  }
  const std::int64_t jobs_total = jobs_left;
  std::int64_t jobs_done = 0, samples_done = 0, jobs_with_other_rates = 0;
  double largest_rate_difference = 0;
  const auto started = std::chrono::steady_clock::now();
  auto last_report = started;
  const bool report = jobs_total > 0;
  if (report) {
    std::fprintf(stderr,
                 "rheosweep: moving the time series of %lld jobs to the compact form "
                 "(schema 8)\n",
                 static_cast<long long>(jobs_total));
  }
  std::vector<SeriesValues> legacy;
  while (true) {
    sql::Transaction tx(db());
    std::string job_id;
    {
      sql::Statement first(db(), "SELECT job_id FROM samples_v7 ORDER BY job_id LIMIT 1");
      if (!first.step()) break;
      job_id = first.text(0);
    }
    nlohmann::json spec;
    std::optional<double> mean_diameter;
    {
      sql::Statement meta(db(),
                          "SELECT j.spec, r.raw FROM jobs j LEFT JOIN results r USING (job_id) "
                          "WHERE j.job_id = ?");
      meta.bind(1, job_id);
      if (meta.step()) {
        spec = nlohmann::json::parse(meta.text(0), nullptr, false);
        if (!meta.is_null(1)) {
          const nlohmann::json raw = nlohmann::json::parse(meta.text(1), nullptr, false);
          if (raw.is_object()) {
            if (auto d = raw.find("mean_diameter"); d != raw.end() && d->is_number()) {
              mean_diameter = d->get<double>();
            }
          }
        }
      }
    }
    legacy.clear();
    {
      sql::Statement rows(db(),
                          "SELECT " + columns + " FROM samples_v7 WHERE job_id = ? ORDER BY step");
      rows.bind(1, job_id);
      while (rows.step()) {
        SeriesValues row{};
        for (std::size_t i = 0; i < row.size(); ++i) {
          const int c = static_cast<int>(i);
          row[i] = rows.is_null(c) ? std::nan("") : rows.real(c);
        }
        legacy.push_back(row);
      }
    }
    series::delete_job_series(db(), job_id);
    series::SeriesBlockWriter writer(db(), job_id, series::series_constants(spec, mean_diameter));
    for (const SeriesValues& row : legacy) writer.add(row);
    writer.finish();
    // Read back before the old rows go: the measured columns bit for bit, the derived ones as
    // recomputed (a run whose first sample came after a flip may differ in the last digits).
    std::size_t index = 0;
    bool rates_differ = false;
    scan_samples(job_id, 0, [&](const SeriesValues& row) {
      if (index >= legacy.size()) {
        throw StoreError("job " + job_id + ": the compact series has more rows than samples_v7");
      }
      const SeriesValues& old = legacy[index++];
      for (std::size_t i = 0; i < row.size(); ++i) {
        if (same_value(row[i], old[i])) continue;
        if (!is_derived_series_column(kSeriesColumns[i])) {
          throw StoreError("job " + job_id + ": column " + std::string(kSeriesColumns[i]) +
                           " of sample " + std::to_string(index) +
                           " does not read back as stored; samples_v7 is kept");
        }
        rates_differ = true;
        const double scale = std::max(std::fabs(old[i]), 1e-300);
        const double diff = std::isfinite(row[i]) && std::isfinite(old[i])
                                ? std::fabs(row[i] - old[i]) / scale
                                : std::numeric_limits<double>::infinity();
        largest_rate_difference = std::max(largest_rate_difference, diff);
      }
    });
    if (index != legacy.size()) {
      throw StoreError("job " + job_id + ": the compact series has " + std::to_string(index) +
                       " rows, samples_v7 " + std::to_string(legacy.size()));
    }
    if (rates_differ) ++jobs_with_other_rates;
    sql::Statement(db(), "DELETE FROM samples_v7 WHERE job_id = ?").bind(1, job_id).run();
    tx.commit();
    ++jobs_done;
    samples_done += static_cast<std::int64_t>(legacy.size());
    const auto now = std::chrono::steady_clock::now();
    if (now - last_report > std::chrono::seconds(2)) {
      last_report = now;
      std::fprintf(stderr, "rheosweep: %lld of %lld jobs, %lld samples moved\n",
                   static_cast<long long>(jobs_done), static_cast<long long>(jobs_total),
                   static_cast<long long>(samples_done));
    }
  }
  {
    sql::Transaction tx(db());
    sql::exec(db(), "DROP TABLE samples_v7");
    tx.commit();
  }
  if (report) {
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    std::fprintf(stderr, "rheosweep: %lld samples of %lld jobs moved in %.1f s",
                 static_cast<long long>(samples_done), static_cast<long long>(jobs_done), seconds);
    if (jobs_with_other_rates > 0) {
      std::fprintf(stderr,
                   "; the recomputed rate columns of %lld jobs differ from the old rows by up to "
                   "%.2g (relative)",
                   static_cast<long long>(jobs_with_other_rates), largest_rate_difference);
    }
    std::fprintf(stderr, "; `VACUUM` (sqlite3 FILE VACUUM) returns the freed pages to the disk\n");
  }
}

}  // namespace rheo
