// Store benchmark (docs/database.md, "Benchmark"): a database holding the paper-sized campaign
// (27 states, 1,728 jobs) and 1,000,000 imported samples. Prints the time of the first
// sync_campaign, the import rate of record_result, and the time of status() and of reading
// the `runs` and `points` views (from a read-only store, as the CLI does).
//
// Usage: bench_store [DB_FILE]   (default: a fresh file in the temp directory, removed after)
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "rheo/series_format.hpp"
#include "rheo/store.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

/// 27 (P, N) states, 9 with 22 and 18 with 21 mu_ext values, 3 realizations: 1,728 jobs.
rheo::Campaign paper_sized_campaign() {
  rheo::Campaign campaign;
  campaign.name = "bench-paper";
  campaign.realizations = 3;
  campaign.document = {{"name", campaign.name}, {"realizations", 3}};
  const std::vector<double> pressures{1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 3e-4, 3e-3, 3e-5};
  const std::vector<std::int64_t> sizes{300, 1000, 3000};
  std::size_t state_index = 0;
  for (double P : pressures) {
    for (std::int64_t N : sizes) {
      rheo::CampaignState state;
      state.P = P;
      state.N = N;
      const int mu_count = state_index < 9 ? 22 : 21;
      for (int m = 0; m < mu_count; ++m) state.mu_ext.push_back(0.11 + 0.02 * m);
      for (std::size_t m = 0; m < state.mu_ext.size(); ++m) {
        for (int r = 0; r < 3; ++r) {
          rheo::PlannedJob job;
          char id[17];
          const unsigned long long key =
              (state_index * 1000003u + m * 101u + static_cast<std::size_t>(r)) *
              0x9e3779b97f4a7c15ull;
          std::snprintf(id, sizeof id, "%016llx", key);
          job.job_id = id;
          job.state_index = state_index;
          job.realization = r;
          job.spec.N = N;
          job.spec.P = P;
          job.spec.mu_ext = state.mu_ext[m];
          job.spec.seed = static_cast<std::uint32_t>(campaign.jobs.size() + 1);
          job.cost = static_cast<double>(N) * 1e6;
          campaign.jobs.push_back(job);
        }
      }
      campaign.states.push_back(state);
      ++state_index;
    }
  }
  return campaign;
}

nlohmann::json result_event(std::size_t k) {
  nlohmann::json stats = nlohmann::json::object();
  for (auto name : rheo::kStatObservables) {
    const double mean = 0.1 + 0.001 * static_cast<double>(k % 97);
    stats[std::string(name)] = {{"mean", mean}, {"var", 1e-4},   {"err", 1e-3},
                                {"n", 1000},    {"n_eff", 37.5}, {"plateau", true}};
  }
  const char* status = k % 10 == 9 ? "arrested" : (k % 25 == 3 ? "non_simple_shear" : "done");
  return {{"v", 1},
          {"event", "result"},
          {"status", status},
          {"steps", 100000},
          {"converged", true},
          {"stats", stats},
          {"series_file", "series.csv"},
          {"strain", 20.0},
          {"time", 2000.0},
          {"transient_steps", 30000},
          {"steady_samples", 700},
          {"wall_s", 60.0}};
}

void write_series(const fs::path& file, int samples) {
  std::ofstream out(file);
  for (std::size_t c = 0; c < rheo::kSeriesColumns.size(); ++c) {
    out << (c ? "," : "") << rheo::kSeriesColumns[c];
  }
  out << "\n";
  char buffer[32];
  for (int k = 0; k < samples; ++k) {
    out << (k + 1) * 100;
    for (std::size_t c = 1; c < rheo::kSeriesColumns.size(); ++c) {
      std::snprintf(buffer, sizeof buffer, ",%.17g",
                    std::sin(0.001 * k + static_cast<double>(c)) * 1.234567);
      out << buffer;
    }
    out << "\n";
  }
}

/// Wall-clock min/median/max and the median process CPU time (the machine may be shared, so
/// wall time includes waiting for a core).
struct Timing {
  double min, median, max, cpu_median;
};

template <class F>
Timing repeat(int times, F&& f) {
  std::vector<double> ms, cpu_ms;
  for (int i = 0; i < times; ++i) {
    const std::clock_t cpu_start = std::clock();
    const auto start = Clock::now();
    f();
    ms.push_back(ms_since(start));
    cpu_ms.push_back(1000.0 * static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC);
  }
  std::sort(ms.begin(), ms.end());
  std::sort(cpu_ms.begin(), cpu_ms.end());
  return {ms.front(), ms[ms.size() / 2], ms.back(), cpu_ms[cpu_ms.size() / 2]};
}

void print_timing(const char* what, const Timing& t, const std::string& note) {
  std::printf("  %-26s min %7.2f  median %7.2f  max %7.2f ms wall, median %6.2f ms CPU%s\n", what,
              t.min, t.median, t.max, t.cpu_median, note.c_str());
}

}  // namespace

int main(int argc, char** argv) try {
  const bool keep = argc > 1;
  const fs::path dir = fs::temp_directory_path() / ("rheo_bench_store_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path db = keep ? fs::path(argv[1]) : dir / "bench.db";
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db.string() + suffix);

  constexpr int kJobsWithResults = 1000;
  constexpr int kSamplesPerJob = 1000;
  const fs::path series = dir / "series.csv";
  write_series(series, kSamplesPerJob);

  auto store = rheo::Store::open(db, rheo::Store::Mode::read_write);
  const rheo::Campaign campaign = paper_sized_campaign();
  auto start = Clock::now();
  store->sync_campaign(campaign, dir / "jobs");
  const double sync_ms = ms_since(start);

  start = Clock::now();
  const std::clock_t import_cpu_start = std::clock();
  for (int k = 0; k < kJobsWithResults; ++k) {
    const std::string& job_id = campaign.jobs[static_cast<std::size_t>(k)].job_id;
    const std::int64_t attempt = store->begin_attempt(job_id, "local", "bench", 1000 + k, "");
    store->record_result(attempt, job_id,
                         rheo::decode_result_event(result_event(static_cast<std::size_t>(k))),
                         series);
  }
  const double import_s = ms_since(start) / 1000.0;
  const double import_cpu_s = static_cast<double>(std::clock() - import_cpu_start) / CLOCKS_PER_SEC;
  const double samples = static_cast<double>(kJobsWithResults) * kSamplesPerJob;

  // Some running, some failed, the rest pending.
  for (int k = kJobsWithResults; k < kJobsWithResults + 40; ++k) {
    const std::string& job_id = campaign.jobs[static_cast<std::size_t>(k)].job_id;
    const std::int64_t attempt = store->begin_attempt(job_id, "local", "bench", k, "");
    if (k % 2)
      store->end_attempt(attempt, 1, rheo::AttemptOutcome::failed, "ERROR: Lost atoms",
                         rheo::JobStatus::failed);
  }
  store.reset();

  auto reader = rheo::Store::open(db, rheo::Store::Mode::read_only);
  std::size_t status_failures = 0;
  const Timing status =
      repeat(21, [&] { status_failures = reader->status().campaigns.at(0).failures.size(); });
  std::size_t run_rows = 0, point_rows = 0;
  const Timing runs =
      repeat(5, [&] { run_rows = reader->query("SELECT * FROM runs").rows.size(); });
  const Timing points =
      repeat(5, [&] { point_rows = reader->query("SELECT * FROM points").rows.size(); });
  const Timing usable = repeat(5, [&] {
    reader->query("SELECT P, N, mu_ext, mu, mu_err, phi, I FROM points WHERE usable = 1");
  });
  const Timing export_csv =
      repeat(3, [&] { reader->export_table("runs", rheo::ExportFormat::csv); });

  std::printf("store benchmark: %zu jobs in %zu states, %.0f samples, database %.1f MB\n",
              campaign.jobs.size(), campaign.states.size(), samples,
              static_cast<double>(fs::file_size(db)) / 1e6);
  std::printf("  first sync_campaign (1,728 jobs)     %8.1f ms\n", sync_ms);
  std::printf(
      "  record_result import                  %8.0f samples/s wall, %.0f samples/s CPU (%d "
      "results of %d samples in %.2f s)\n",
      samples / import_s, samples / import_cpu_s, kJobsWithResults, kSamplesPerJob, import_s);
  print_timing("status()", status,
               " (" + std::to_string(status_failures) + " failures listed; target < 100 ms)");
  print_timing("SELECT * FROM runs", runs, " (" + std::to_string(run_rows) + " rows)");
  print_timing("SELECT * FROM points", points, " (" + std::to_string(point_rows) + " rows)");
  print_timing("usable points, 7 columns", usable, "");
  print_timing("export_table(runs, csv)", export_csv, "");
  reader.reset();
  if (!keep) fs::remove_all(dir);
  return status.median < 100.0 ? 0 : 1;
} catch (const std::exception& e) {
  std::cerr << "bench_store: " << e.what() << '\n';
  return 1;
}
