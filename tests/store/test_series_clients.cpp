// The stored time series as other programs see them: sqlite3 with the loadable extension, Python's
// sqlite3 module through python/rheosweep_samples.py, and `export --view samples`.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "rheo/series_derive.hpp"
#include "rheo/store.hpp"

namespace rheo {
namespace {

namespace fs = std::filesystem;

std::string run(const std::string& command) {
  std::string out;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return "popen failed";
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) out.append(buffer.data(), n);
  ::pclose(pipe);
  return out;
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

class SeriesClients : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("rheo_series_clients_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    db_ = dir_ / "run.db";
    auto store = Store::open(db_, Store::Mode::read_write);
    char* error = nullptr;
    ASSERT_EQ(sqlite3_exec(store->handle(),
                           "INSERT INTO campaigns (name, source, hash, created_at, updated_at) "
                           "VALUES ('c', '{}', '0', 'then', 'then');"
                           "INSERT INTO jobs (job_id, N, P, mu_ext, realization, seed, spec, "
                           "job_dir, created_at) VALUES ('j1', 1000, 1e-3, 0.2, 0, 7, "
                           "'{\"N\": 1000}', '/x/j1', 'then'), ('j2', 1000, 1e-3, 0.3, 0, 7, "
                           "'{\"N\": 1000}', '/x/j2', 'then');"
                           "INSERT INTO campaign_jobs (campaign_id, job_id, state_index) VALUES "
                           "(1, 'j1', 0), (1, 'j2', 0);",
                           nullptr, nullptr, &error),
              SQLITE_OK)
        << (error ? error : "");
    for (const char* id : {"j1", "j2"}) {
      std::vector<SeriesValues> rows(5000);
      SampleHistory history;
      for (std::size_t k = 0; k < rows.size(); ++k) {
        SeriesValues& r = rows[k];
        r.fill(0.0);
        auto set = [&r](std::string_view name, double v) { r[series_index(name)] = v; };
        const auto t = static_cast<double>(k + 1);
        set("step", 100 * t);
        set("time", 2 * t);
        for (const char* n : {"lx", "ly", "lz"}) set(n, 10);
        set("xy", std::remainder(2e-3 * t * (id[1] == '1' ? 1 : 2), 10.0));
        for (const char* n : {"sigma_xx", "sigma_yy", "sigma_zz"}) set(n, -1e-3);
        set("sigma_xy", 2e-4 * (1 + 0.1 * std::sin(t)));
        set("phi", 0.6 + 1e-3 * std::cos(t));
        set("Z", 5.5);
        if (k == 0) {
          history = history_after_first_sample(r);
        } else {
          derive_series_columns(r, 1.0, 1.91, history);
        }
      }
      store->store_series(id, rows, 1.0);
    }
    store.reset();
    auto reader = Store::open(db_, Store::Mode::read_only);
    expected_ = reader->query(
        "SELECT job_id, count(*), sum(step), printf('%.17g', sum(mu)), "
        "printf('%.17g', sum(phi)) FROM samples GROUP BY job_id "
        "ORDER BY job_id");
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  /// The expected rows as sqlite3 prints them ("a|b|c" lines).
  std::string expected_lines() const {
    std::string out;
    for (const auto& row : expected_.rows) {
      for (std::size_t c = 0; c < row.size(); ++c) {
        out += (c ? "|" : "");
        out += row[c].is_string() ? row[c].get<std::string>() : row[c].dump();
      }
      out += "\n";
    }
    return out;
  }

  static constexpr const char* kSql =
      "SELECT job_id, count(*), sum(step), printf('%.17g', sum(mu)), printf('%.17g', sum(phi)) "
      "FROM samples GROUP BY job_id ORDER BY job_id";

  fs::path dir_, db_;
  Store::QueryResult expected_;
};

TEST_F(SeriesClients, Sqlite3SeesTheSameRowsAfterLoadingTheExtension) {
  ASSERT_EQ(expected_.rows.size(), 2u);
  const std::string out =
      run("sqlite3 -cmd " + shell_quote(std::string(".load ") + RHEO_SERIES_EXTENSION) + " " +
          shell_quote(db_.string()) + " " + shell_quote(kSql) + " 2>&1");
  EXPECT_EQ(out, expected_lines());
  // Without it: a clear error naming the module, and every other table still readable.
  EXPECT_NE(run("sqlite3 " + shell_quote(db_.string()) + " 'SELECT count(*) FROM samples' 2>&1")
                .find("no such module: rheosweep_series"),
            std::string::npos);
  EXPECT_EQ(run("sqlite3 " + shell_quote(db_.string()) + " 'SELECT count(*) FROM jobs' 2>&1"),
            "2\n");
}

TEST_F(SeriesClients, PythonSeesTheSameRowsThroughTheHelper) {
  std::string program = std::string("import sys, sqlite3\nsys.path.insert(0, '") +
                        RHEO_SERIES_PYTHON_DIR +
                        "')\nimport rheosweep_samples\nrheosweep_samples.enable()\n"
                        "c = sqlite3.connect(sys.argv[1])\n"
                        "for r in c.execute(sys.argv[2]): print('|'.join(str(x) for x in r))\n";
  const fs::path file = dir_ / "read.py";
  {
    FILE* f = std::fopen(file.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs(program.c_str(), f);
    std::fclose(f);
  }
  const std::string out = run("RHEOSWEEP_SERIES_EXTENSION=" + shell_quote(RHEO_SERIES_EXTENSION) +
                              " python3 " + shell_quote(file.string()) + " " +
                              shell_quote(db_.string()) + " " + shell_quote(kSql) + " 2>&1");
  EXPECT_EQ(out, expected_lines());
}

TEST_F(SeriesClients, ExportWritesOneJobsOrACampaignsSeriesAsCsv) {
  auto store = Store::open(db_, Store::Mode::read_only);
  std::string one, all;
  RowFormatter to_one(ExportFormat::csv, [&one](std::string_view s) { one += s; });
  store->export_rows("samples", to_one, {std::string("j2"), std::nullopt});
  to_one.finish();
  RowFormatter to_all(ExportFormat::csv, [&all](std::string_view s) { all += s; });
  store->export_rows("samples", to_all, {std::nullopt, std::string("c")});
  to_all.finish();
  std::istringstream lines(one);
  std::string header, first;
  std::getline(lines, header);
  std::getline(lines, first);
  EXPECT_EQ(header.substr(0, 17), "job_id,step,time,");
  EXPECT_EQ(first.substr(0, 11), "j2,100,2,0,");
  EXPECT_EQ(std::count(one.begin(), one.end(), '\n'), 5001);
  EXPECT_EQ(std::count(all.begin(), all.end(), '\n'), 10001);
  EXPECT_THROW(store->export_rows("samples", to_all, {std::nullopt, std::string("nope")}),
               StoreError);
}

}  // namespace
}  // namespace rheo
