// Tests of the SQLite Store: schema and migrations, campaign sync and plan, the attempt
// lifecycle, result import, the public views and the read-only query guard.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "../../orchestrator/store/series_csv.hpp"
#include "../../orchestrator/store/sqlite.hpp"
#include "rheo/campaign.hpp"
#include "rheo/reanalyze.hpp"
#include "rheo/series_derive.hpp"
#include "rheo/series_format.hpp"
#include "rheo/store.hpp"

namespace rheo {
namespace {

namespace fs = std::filesystem;

struct StateSpec {
  double P;
  std::int64_t N;
  std::vector<double> mu_ext;
};

/// A campaign built in code (the parser lives elsewhere). DT stands for a protocol parameter:
/// changing it changes every job's identity.
Campaign make_campaign(const std::string& name, const std::vector<StateSpec>& states,
                       int realizations, double dt = 0.02) {
  Campaign campaign;
  campaign.name = name;
  campaign.file = name + ".json";
  campaign.realizations = realizations;
  campaign.document = {{"name", name}, {"dt", dt}, {"realizations", realizations}};
  for (std::size_t s = 0; s < states.size(); ++s) {
    CampaignState state;
    state.P = states[s].P;
    state.N = states[s].N;
    state.mu_ext = states[s].mu_ext;
    campaign.states.push_back(state);
    for (double mu : states[s].mu_ext) {
      for (int r = 0; r < realizations; ++r) {
        PlannedJob job;
        std::ostringstream id;
        id << "P" << states[s].P << "-N" << states[s].N << "-mu" << mu << "-r" << r << "-dt" << dt;
        job.job_id = id.str();
        job.state_index = s;
        job.realization = r;
        job.spec.N = states[s].N;
        job.spec.P = states[s].P;
        job.spec.mu_ext = mu;
        job.spec.seed = static_cast<std::uint32_t>(1000 + 10 * s + static_cast<std::size_t>(r));
        job.spec.protocol.dt = dt;
        job.cost = static_cast<double>(states[s].N) * (1.0 + mu);
        campaign.jobs.push_back(job);
      }
    }
  }
  return campaign;
}

/// Rows of job_counts that a recount from the jobs and their links does not give, both ways.
constexpr const char* kJobCountsMismatches =
    "WITH recount AS (SELECT cj.campaign_id, cj.state_index, cj.in_campaign, j.P, j.N, j.mu_ext, "
    "coalesce(json_extract(j.spec, '$.run.min_steps'), 0), "
    "coalesce(json_extract(j.spec, '$.run.max_steps'), 0), j.status, count(*) "
    "FROM campaign_jobs cj JOIN jobs j ON j.job_id = cj.job_id GROUP BY 1, 2, 3, 4, 5, 6, 7, 8, 9) "
    "SELECT count(*) FROM (SELECT * FROM recount EXCEPT SELECT * FROM job_counts "
    "UNION ALL SELECT * FROM job_counts EXCEPT SELECT * FROM recount)";

/// Rows of run_costs that a recount from results and jobs does not give, both ways.
constexpr const char* kRunCostsMismatches =
    "WITH recount AS (SELECT r.job_id, j.P, j.N, j.mu_ext, "
    "coalesce(json_extract(j.spec, '$.mpi_ranks'), 1), r.status, r.steps, r.wall_s, r.\"I\", "
    "r.strain FROM results r JOIN jobs j ON j.job_id = r.job_id) "
    "SELECT count(*) FROM (SELECT * FROM recount EXCEPT SELECT * FROM run_costs "
    "UNION ALL SELECT * FROM run_costs EXCEPT SELECT * FROM recount)";

class StoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static int counter = 0;
    dir_ = fs::temp_directory_path() /
           ("rheo_store_tests_" + std::to_string(getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    db_path_ = dir_ / "sweep.db";
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::unique_ptr<Store> open_rw() { return Store::open(db_path_, Store::Mode::read_write); }
  std::unique_ptr<Store> open_ro() { return Store::open(db_path_, Store::Mode::read_only); }

  std::int64_t count(Store& store, const std::string& sql) {
    sqlite3_stmt* stmt = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(store.handle(), sql.c_str(), -1, &stmt, nullptr), SQLITE_OK)
        << sql << ": " << sqlite3_errmsg(store.handle());
    EXPECT_EQ(sqlite3_step(stmt), SQLITE_ROW) << sql;
    const std::int64_t value = sqlite3_column_int64(stmt, 0);
    sqlite3_finalize(stmt);
    return value;
  }

  /// Writes a series.csv with every column; column c of sample k holds VALUE(c, k).
  fs::path write_series(const std::string& name, int samples,
                        double (*value)(std::size_t, int) = nullptr) {
    fs::path file = dir_ / name;
    std::ofstream out(file);
    for (std::size_t c = 0; c < kSeriesColumns.size(); ++c) {
      out << (c ? "," : "") << kSeriesColumns[c];
    }
    out << "\n";
    for (int k = 0; k < samples; ++k) {
      out << (k + 1) * 100;
      for (std::size_t c = 1; c < kSeriesColumns.size(); ++c) {
        const double v = value ? value(c, k) : 0.001 * static_cast<double>(c) + k;
        out << "," << v;
      }
      out << "\n";
    }
    return file;
  }

  fs::path write_text(const std::string& name, const std::string& text) {
    fs::path file = dir_ / name;
    std::ofstream(file) << text;
    return file;
  }

  static nlohmann::json result_event(
      const std::string& status,
      const std::map<std::string, std::pair<double, double>>& means_and_errors = {}) {
    nlohmann::json stats = nlohmann::json::object();
    for (const auto& [name, value] : means_and_errors) {
      stats[name] = {{"mean", value.first}, {"var", value.second * value.second * 50},
                     {"err", value.second}, {"n", 500},
                     {"n_eff", 50.0},       {"plateau", true}};
    }
    return {{"v", 1},
            {"event", "result"},
            {"status", status},
            {"steps", 50000},
            {"converged", true},
            {"stats", stats},
            {"series_file", "series.csv"},
            {"time", 1000.0},
            {"strain", 12.5},
            {"transient_steps", 20000},
            {"steady_samples", 300},
            {"wall_s", 3.5}};
  }

  /// Runs JOB_ID to a result with STATUS and the given stats; returns the attempt id.
  std::int64_t finish(Store& store, const std::string& job_id, const std::string& status,
                      const std::map<std::string, std::pair<double, double>>& stats = {},
                      int samples = 10) {
    const std::int64_t attempt = store.begin_attempt(job_id, "local", "host", 42, "");
    store.record_result(attempt, job_id, decode_result_event(result_event(status, stats)),
                        write_series("series_" + std::to_string(attempt) + ".csv", samples));
    return attempt;
  }

  fs::path dir_;
  fs::path db_path_;
};

// --- schema and migrations ---------------------------------------------------------------

TEST_F(StoreTest, FreshDatabaseIsCurrentWalWithForeignKeys) {
  auto store = open_rw();
  EXPECT_EQ(store->schema_version(), Store::current_schema_version());
  EXPECT_EQ(Store::current_schema_version(), 8);
  EXPECT_EQ(count(*store, "PRAGMA foreign_keys"), 1);
  sqlite3_stmt* stmt = nullptr;
  sqlite3_prepare_v2(store->handle(), "PRAGMA journal_mode", -1, &stmt, nullptr);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0)), "wal");
  sqlite3_finalize(stmt);
  EXPECT_EQ(store->integrity_check(), "ok");
  // Reopening is idempotent.
  store.reset();
  EXPECT_EQ(open_rw()->schema_version(), Store::current_schema_version());
}

TEST_F(StoreTest, UpgradesAVersion1DatabaseInPlace) {
  std::ifstream in(fs::path(RHEO_SOURCE_DIR) / "db" / "schema.sql");
  std::stringstream v1;
  v1 << in.rdbuf();
  ASSERT_FALSE(v1.str().empty());
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(db_path_.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, v1.str().c_str(), nullptr, nullptr, nullptr), SQLITE_OK)
        << sqlite3_errmsg(db);
    ASSERT_EQ(sqlite3_exec(db,
                           "INSERT INTO jobs (job_id, N, P, mu_ext, realization, seed, spec, "
                           "job_dir, created_at) VALUES ('old', 300, 1e-4, 0.2, 0, 7, '{}', "
                           "'/x/old', 'then');"
                           "INSERT INTO attempts (job_id, started_at, executor) VALUES "
                           "('old', 'then', 'local');"
                           "INSERT INTO campaigns (name, source, hash, created_at, updated_at) "
                           "VALUES ('c', '{}', '0', 'then', 'then');"
                           "INSERT INTO campaign_jobs (campaign_id, job_id, state_index) "
                           "VALUES (1, 'old', 0);"
                           "PRAGMA user_version = 1;",
                           nullptr, nullptr, nullptr),
              SQLITE_OK)
        << sqlite3_errmsg(db);
    sqlite3_close(db);
  }
  EXPECT_THROW(open_ro(), StoreError);  // a reader never migrates
  auto store = open_rw();
  EXPECT_EQ(store->schema_version(), Store::current_schema_version());
  ASSERT_TRUE(store->job("old"));
  EXPECT_EQ(store->job("old")->N, 300);
  const auto attempts = store->attempts("old");
  ASSERT_EQ(attempts.size(), 1u);
  store->record_worker_hello(attempts[0].attempt_id, "rheosweep-worker 0.1", "2Aug2023");
  EXPECT_EQ(count(*store, "SELECT count(*) FROM attempts WHERE lammps_version = '2Aug2023'"), 1);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM runs"), 1);
  EXPECT_EQ(count(*store, "SELECT sum(jobs) FROM job_counts"), 1);  // counted by 007
  EXPECT_EQ(count(*store, kRunCostsMismatches), 0);
  EXPECT_EQ(count(*store, kJobCountsMismatches), 0);
  EXPECT_EQ(store->integrity_check(), "ok");
}

/// Rows of a sheared series with every column, the derived ones as the worker computes them.
std::vector<SeriesValues> legacy_rows(int samples, double tilt_rate) {
  std::vector<SeriesValues> rows(static_cast<std::size_t>(samples));
  SampleHistory history;
  for (int k = 0; k < samples; ++k) {
    SeriesValues& row = rows[static_cast<std::size_t>(k)];
    row.fill(0.0);
    auto set = [&row](std::string_view name, double v) { row[series_index(name)] = v; };
    set("step", 100.0 * (k + 1));
    set("time", 2.0 * (k + 1));
    for (const char* n : {"lx", "ly", "lz"}) set(n, 10 + 1e-3 * std::sin(0.3 * k));
    set("xy", std::remainder(tilt_rate * 2.0 * (k + 1), 10.0));
    set("xz", 1e-4 * std::cos(k));
    for (const char* n : {"sigma_xx", "sigma_yy", "sigma_zz"})
      set(n, -1e-3 * (1 + 0.1 * std::sin(k)));
    set("sigma_xy", 2e-4 * (1 + 0.2 * std::cos(1.7 * k)));
    set("phi", 0.6 + 1e-3 * std::sin(0.7 * k));
    set("Z", (5400.0 + k % 17) / 1000.0);
    set("fabric_xx", 0.1 * std::sin(k));
    set("fabric_yy", 0.05 * std::cos(k));
    set("fabric_zz", -(0.1 * std::sin(k) + 0.05 * std::cos(k)));
    set("ke", 1e-9 * (2 + std::sin(k)));
    if (k == 0) {
      set("mu", 0.2);  // a first sample's rates need the box before it: kept as written
      history = history_after_first_sample(row);
    } else {
      derive_series_columns(row, 1.0, ProtocolParams{}.rho_p, history);
    }
  }
  return rows;
}

TEST_F(StoreTest, MovesTheSamplesOfAnOlderDatabaseToTheCompactFormLosingNothing) {
  std::ifstream in(fs::path(RHEO_SOURCE_DIR) / "db" / "schema.sql");
  std::stringstream v1;
  v1 << in.rdbuf();
  const std::map<std::string, std::vector<SeriesValues>> jobs{{"a", legacy_rows(5000, 2e-3)},
                                                              {"b", legacy_rows(300, 1e-2)}};
  auto insert_rows = [](sqlite3* db, const std::string& table, const std::string& id,
                        const std::vector<SeriesValues>& rows) {
    std::string names = "job_id", params = "?";
    for (auto c : kSeriesColumns) {
      names += ", \"" + std::string(c) + "\"";
      params += ", ?";
    }
    sqlite3_stmt* stmt = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(
                  db, ("INSERT INTO " + table + " (" + names + ") VALUES (" + params + ")").c_str(),
                  -1, &stmt, nullptr),
              SQLITE_OK)
        << sqlite3_errmsg(db);
    for (const SeriesValues& row : rows) {
      sqlite3_bind_text(stmt, 1, id.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_int64(stmt, 2, static_cast<sqlite3_int64>(row[0]));
      for (std::size_t c = 1; c < row.size(); ++c) {
        sqlite3_bind_double(stmt, static_cast<int>(c) + 2, row[c]);
      }
      ASSERT_EQ(sqlite3_step(stmt), SQLITE_DONE) << sqlite3_errmsg(db);
      sqlite3_reset(stmt);
    }
    sqlite3_finalize(stmt);
  };
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(db_path_.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, v1.str().c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
    for (const auto& [id, rows] : jobs) {
      ASSERT_EQ(
          sqlite3_exec(db,
                       ("INSERT INTO jobs (job_id, N, P, mu_ext, realization, seed, spec, "
                        "job_dir, created_at) VALUES ('" +
                        id + "', 1000, 1e-3, 0.2, 0, 7, '{\"N\": 1000}', '/x/" + id + "', 'then')")
                           .c_str(),
                       nullptr, nullptr, nullptr),
          SQLITE_OK);
    }
    sqlite3_exec(db, "BEGIN", nullptr, nullptr, nullptr);
    insert_rows(db, "samples", "a", jobs.at("a"));
    sqlite3_exec(db, "COMMIT; PRAGMA user_version = 1", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  auto expect_identical = [&](Store& store, const std::string& id) {
    const std::vector<SeriesValues>& old = jobs.at(id);
    std::size_t k = 0;
    store.scan_samples(id, 0, [&](const SeriesValues& row) {
      ASSERT_LT(k, old.size());
      for (std::size_t c = 0; c < row.size(); ++c) {
        ASSERT_EQ(std::bit_cast<std::uint64_t>(row[c]), std::bit_cast<std::uint64_t>(old[k][c]))
            << id << ": " << kSeriesColumns[c] << " of sample " << k;
      }
      ++k;
    });
    EXPECT_EQ(k, old.size()) << id;
  };
  {
    auto store = open_rw();
    EXPECT_EQ(store->schema_version(), 8);
    expect_identical(*store, "a");
    EXPECT_EQ(count(*store, "SELECT count(*) FROM sqlite_schema WHERE name = 'samples_v7'"), 0);
    EXPECT_EQ(count(*store, "SELECT sum(samples) FROM series_blocks"), 5000);
    EXPECT_EQ(count(*store, "SELECT count(*) FROM series_blocks"), 2);  // 4096 + 904
  }
  // An upgrade stopped midway (job b's rows still in samples_v7): a reader refuses the file,
  // the next writer finishes the move.
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(db_path_.c_str(), &db), SQLITE_OK);
    std::string create = "CREATE TABLE samples_v7 (job_id TEXT NOT NULL, \"step\" INTEGER NOT NULL";
    for (std::size_t c = 1; c < kSeriesColumns.size(); ++c) {
      create += ", \"" + std::string(kSeriesColumns[c]) + "\" REAL";
    }
    create += ", PRIMARY KEY (job_id, step)) WITHOUT ROWID";
    ASSERT_EQ(sqlite3_exec(db, create.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_exec(db, "BEGIN", nullptr, nullptr, nullptr);
    insert_rows(db, "samples_v7", "b", jobs.at("b"));
    sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  try {
    open_ro();
    ADD_FAILURE() << "a half-moved database was opened for reading";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("open it once for writing"), std::string::npos)
        << e.what();
  }
  auto store = open_rw();
  expect_identical(*store, "a");
  expect_identical(*store, "b");
  EXPECT_EQ(count(*store, "SELECT count(*) FROM sqlite_schema WHERE name = 'samples_v7'"), 0);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM samples"), 5300);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM samples WHERE job_id = 'b' AND step > 29000"), 10);
  EXPECT_EQ(store->integrity_check(), "ok");
}

/// Descriptors this process has open now.
std::size_t open_descriptors() {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator("/proc/self/fd")) ++n;
  return n;
}

TEST_F(StoreTest, TheConnectionIsClosedWithTheStoreAndWhenOpeningFails) {
  { auto first = open_rw(); }  // creates the database
  const std::size_t before = open_descriptors();
  for (int i = 0; i < 20; ++i) {
    auto store = open_rw();
    auto reader = Store::open(db_path_, Store::Mode::read_only);
  }
  EXPECT_EQ(open_descriptors(), before);
  {
    sqlite3* db = nullptr;
    sqlite3_open(db_path_.c_str(), &db);
    sqlite3_exec(db, "PRAGMA user_version = 99", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  for (int i = 0; i < 20; ++i) {  // refused after the connection was opened
    EXPECT_THROW(open_rw(), StoreError);
    EXPECT_THROW(Store::open(db_path_, Store::Mode::read_only), StoreError);
  }
  EXPECT_EQ(open_descriptors(), before);
}

TEST_F(StoreTest, RefusesANewerSchemaAndForeignDatabases) {
  {
    sqlite3* db = nullptr;
    sqlite3_open(db_path_.c_str(), &db);
    sqlite3_exec(db, "PRAGMA user_version = 99", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  try {
    open_rw();
    FAIL() << "a newer schema was accepted";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("newer"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(db_path_.string()), std::string::npos) << e.what();
  }
  const fs::path other = dir_ / "other.db";
  {
    sqlite3* db = nullptr;
    sqlite3_open(other.c_str(), &db);
    sqlite3_exec(db, "CREATE TABLE stuff (x)", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  EXPECT_THROW(Store::open(other, Store::Mode::read_write), StoreError);
  EXPECT_THROW(Store::open(dir_ / "missing.db", Store::Mode::read_only), StoreError);
}

TEST_F(StoreTest, TablesAndViewsFollowTheSeriesFormat) {
  auto store = open_rw();
  auto columns_of = [&](const std::string& table) {
    std::vector<std::string> names;
    sqlite3_stmt* stmt = nullptr;
    sqlite3_prepare_v2(store->handle(), ("PRAGMA table_info(" + table + ")").c_str(), -1, &stmt,
                       nullptr);
    while (sqlite3_step(stmt) == SQLITE_ROW) {
      names.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(stmt, 1)));
    }
    sqlite3_finalize(stmt);
    return names;
  };
  std::vector<std::string> expected_samples{"job_id"};
  for (auto c : kSeriesColumns) expected_samples.emplace_back(c);
  EXPECT_EQ(columns_of("samples"), expected_samples);

  const auto results = columns_of("results");
  const auto runs = columns_of("runs");
  const auto points = columns_of("points");
  auto has = [](const std::vector<std::string>& names, const std::string& name) {
    return std::find(names.begin(), names.end(), name) != names.end();
  };
  for (std::string base : {"job_id", "P", "N", "mu_ext", "realization", "status", "converged",
                           "steps", "strain", "reason", "in_campaign", "campaign"}) {
    EXPECT_TRUE(has(runs, base)) << "runs." << base;
  }
  for (std::string base : {"campaign", "P", "N", "mu_ext", "n_realizations", "usable"}) {
    EXPECT_TRUE(has(points, base)) << "points." << base;
  }
  for (auto observable : kStatObservables) {
    const std::string x(observable);
    for (const char* suffix : {"", "_var", "_err", "_n", "_neff"}) {
      EXPECT_TRUE(has(results, x + suffix)) << "results." << x << suffix;
    }
    for (const char* suffix : {"", "_var", "_err"}) {
      EXPECT_TRUE(has(runs, x + suffix)) << "runs." << x << suffix;
    }
    for (const char* suffix : {"", "_spread", "_err"}) {
      EXPECT_TRUE(has(points, x + suffix)) << "points." << x << suffix;
    }
  }
}

// --- campaigns, sync and plan ------------------------------------------------------------

// Isotropic jobs are the jamming reference: kept out of `points`, averaged in `jamming`.
TEST_F(StoreTest, StoredSpecIsTheSpecDocumentOfEveryJobAndAnUnchangedSyncKeepsTheLinks) {
  auto store = open_rw();
  const Campaign campaign = campaign_from_json(
      nlohmann::json::parse(R"({"name": "docs", "seed": 18446744073709551615, "realizations": 3,
        "states": [{"P": 1e-4, "N": 300, "mu_ext": [0, 0.1, 0.30000000000000004, 2.5],
                    "isotropic": 2},
                   {"P": 1e-2, "N": 1000, "mu_ext": [0.2], "mpi_ranks": 2,
                    "run": {"max_steps": 12345}}]})"),
      "docs.json");
  store->sync_campaign(campaign, dir_ / "jobs");
  for (const auto& job : campaign.jobs) {
    nlohmann::json expected = to_json(job.spec);
    expected.erase("job_dir");
    const auto row = store->job(job.job_id);
    ASSERT_TRUE(row.has_value());
    EXPECT_EQ(row->spec.dump(), expected.dump()) << job.job_id;
    EXPECT_EQ(row->mpi_ranks, job.spec.mpi_ranks);
  }
  // The same campaign again changes no link; a changed one re-links as before.
  const auto links = [&] {
    return count(*store, "SELECT count(*) FROM campaign_jobs WHERE in_campaign = 1");
  };
  EXPECT_EQ(links(), static_cast<std::int64_t>(campaign.jobs.size()));
  store->sync_campaign(campaign, dir_ / "jobs");
  EXPECT_EQ(links(), static_cast<std::int64_t>(campaign.jobs.size()));
  Campaign fewer = campaign;
  fewer.jobs.pop_back();
  store->sync_campaign(fewer, dir_ / "jobs");
  EXPECT_EQ(links(), static_cast<std::int64_t>(fewer.jobs.size()));
  store->sync_campaign(campaign, dir_ / "jobs");
  EXPECT_EQ(links(), static_cast<std::int64_t>(campaign.jobs.size()));
  // Without specs, runnable rows still carry what a launch needs before reading the spec.
  const auto id = store->campaign_id("docs");
  ASSERT_TRUE(id.has_value());
  for (const auto& row : store->runnable_jobs(*id, false)) {
    EXPECT_TRUE(row.spec.is_null());
    EXPECT_EQ(row.mpi_ranks, row.N == 1000 ? 2 : 1);
    const auto job = store->job(row.job_id);
    EXPECT_EQ(row.min_steps, job->spec.at("run").at("min_steps").get<std::int64_t>());
    EXPECT_EQ(row.max_steps, job->spec.at("run").at("max_steps").get<std::int64_t>());
    if (row.N == 1000 && row.mu_ext > 0) {
      EXPECT_EQ(row.max_steps, 12345);
    }
  }
}

TEST_F(StoreTest, IsotropicJobsFeedTheJammingViewAndNeverThePoints) {
  auto store = open_rw();
  const Campaign campaign =
      campaign_from_json(nlohmann::json::parse(R"({"name": "iso", "seed": 5, "realizations": 2,
        "states": [{"P": 1e-4, "N": 300, "mu_ext": [0.2], "isotropic": 3}]})"),
                         "iso.json");
  ASSERT_EQ(campaign.jobs.size(), 5u);
  store->sync_campaign(campaign, dir_ / "jobs");
  EXPECT_EQ(count(*store, "SELECT count(*) FROM jobs WHERE kind = 'isotropic' AND mu_ext = 0"), 3);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM runs WHERE kind = 'shear'"), 2);
  std::vector<std::string> iso;
  for (const auto& job : campaign.jobs) {
    if (job.spec.kind == JobKind::isotropic) {
      iso.push_back(job.job_id);
      EXPECT_EQ(store->job(job.job_id)->spec.at("kind"), "isotropic");
    } else {
      finish(*store, job.job_id, "done", {{"Z", {5.1, 0.01}}, {"mu", {0.15, 0.01}}});
    }
  }
  finish(*store, iso[0], "done", {{"Z", {6.0, 0.0}}, {"phi", {0.638, 0.0}}});
  finish(*store, iso[1], "done", {{"Z", {6.1, 0.0}}, {"phi", {0.642, 0.0}}});
  const auto attempt = store->begin_attempt(iso[2], "local", "host", 42, "");
  store->end_attempt(attempt, 0, AttemptOutcome::failed, "did not jam", JobStatus::failed);
  // One point: the shear one (mu_ext 0.2); the isotropic results do not enter it.
  store.reset();
  store = Store::open(db_path_, Store::Mode::read_only);
  const auto points = store->query("SELECT mu_ext, n_realizations, Z FROM points");
  ASSERT_EQ(points.rows.size(), 1u);
  EXPECT_EQ(points.rows[0][0].get<double>(), 0.2);
  EXPECT_EQ(points.rows[0][1].get<int>(), 2);
  EXPECT_NEAR(points.rows[0][2].get<double>(), 5.1, 1e-12);
  const auto jam = store->query(
      "SELECT P, N, n_realizations, n_jammed, n_failed, Z_J, Z_J_spread, Z_J_err, phi_J FROM "
      "jamming WHERE campaign = 'iso'");
  ASSERT_EQ(jam.rows.size(), 1u);
  const auto& j = jam.rows[0];
  EXPECT_EQ(j[1].get<int>(), 300);
  EXPECT_EQ(j[2].get<int>(), 3);
  EXPECT_EQ(j[3].get<int>(), 2);
  EXPECT_EQ(j[4].get<int>(), 1);
  EXPECT_NEAR(j[5].get<double>(), 6.05, 1e-12);
  EXPECT_NEAR(j[6].get<double>(), std::sqrt(0.005), 1e-12);
  EXPECT_NEAR(j[7].get<double>(), std::sqrt(0.005) / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(j[8].get<double>(), 0.64, 1e-12);
}

TEST_F(StoreTest, SyncAddsOnlyNewJobsAndMarksDroppedOnes) {
  auto store = open_rw();
  const auto first = make_campaign("c", {{1e-4, 300, {0.2, 0.3}}}, 2);
  const std::int64_t id = store->sync_campaign(first, dir_ / "jobs");
  EXPECT_EQ(store->campaign_id("c"), id);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM jobs WHERE status = 'pending'"), 4);
  const auto job = store->job(first.jobs[0].job_id);
  ASSERT_TRUE(job);
  EXPECT_EQ(job->job_dir, (dir_ / "jobs" / first.jobs[0].job_id).string());
  EXPECT_EQ(job->spec.at("job_id"), first.jobs[0].job_id);
  EXPECT_FALSE(job->spec.contains("job_dir"));
  EXPECT_EQ(job->seed, first.jobs[0].spec.seed);
  finish(*store, first.jobs[0].job_id, "done", {{"mu", {0.3, 0.01}}});

  // More mu_ext values: only the new jobs are added, the finished one keeps its result.
  const auto second = make_campaign("c", {{1e-4, 300, {0.2, 0.3, 0.4}}}, 2);
  EXPECT_EQ(store->sync_campaign(second, dir_ / "jobs"), id);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM jobs"), 6);
  EXPECT_EQ(store->job(first.jobs[0].job_id)->status, JobStatus::done);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM campaign_jobs WHERE in_campaign = 1"), 6);

  // A protocol change: all new jobs; the old ones stay, results included, out of the campaign.
  const auto third = make_campaign("c", {{1e-4, 300, {0.2, 0.3, 0.4}}}, 2, 0.01);
  store->sync_campaign(third, dir_ / "jobs");
  EXPECT_EQ(count(*store, "SELECT count(*) FROM jobs"), 12);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM campaign_jobs WHERE in_campaign = 0"), 6);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM results"), 1);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM runs WHERE in_campaign = 0 AND campaign = 'c'"), 6);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM runs WHERE mu IS NOT NULL AND in_campaign = 0"), 1);
  EXPECT_EQ(count(*store, "SELECT sum(n_realizations) FROM points"), 6);
  EXPECT_EQ(store->runnable_jobs(id).size(), 6u);
  EXPECT_EQ(store->integrity_check(), "ok");
}

TEST_F(StoreTest, PlanSaysNewFinishedRerunAndResumeWithoutSideEffects) {
  auto store = open_rw();
  const auto campaign = make_campaign("c", {{1e-3, 300, {0.1, 0.2, 0.3, 0.4}}}, 1);
  for (const auto& entry : store->plan(campaign)) {
    EXPECT_EQ(entry.kind, PlanEntry::Kind::new_job);
  }
  EXPECT_EQ(count(*store, "SELECT count(*) FROM jobs"), 0);  // plan writes nothing
  const std::int64_t id = store->sync_campaign(campaign, dir_);
  const auto& jobs = campaign.jobs;
  finish(*store, jobs[0].job_id, "arrested");
  const std::int64_t failed = store->begin_attempt(jobs[1].job_id, "local", "h", 1, "");
  store->end_attempt(failed, 1, AttemptOutcome::crashed, "LAMMPS: Lost atoms", JobStatus::failed);
  const std::int64_t left = store->begin_attempt(jobs[2].job_id, "local", "h", 2, "");
  store->record_checkpoint(left, 20000);

  const auto plan = store->plan(campaign);
  ASSERT_EQ(plan.size(), 4u);
  EXPECT_EQ(plan[0].kind, PlanEntry::Kind::finished);
  EXPECT_EQ(plan[0].status, JobStatus::arrested);
  EXPECT_EQ(plan[1].kind, PlanEntry::Kind::rerun);
  EXPECT_EQ(plan[1].status, JobStatus::failed);
  EXPECT_EQ(plan[2].kind, PlanEntry::Kind::resume);
  EXPECT_EQ(plan[2].status, JobStatus::running);
  EXPECT_EQ(plan[3].kind, PlanEntry::Kind::new_job);
  EXPECT_EQ(store->job(jobs[1].job_id)->status, JobStatus::failed);  // plan changed nothing

  // Syncing again puts the failed job back to pending; the runnable jobs are then the failed,
  // the left-running and the new one, most costly first.
  store->sync_campaign(campaign, dir_);
  EXPECT_EQ(store->job(jobs[1].job_id)->status, JobStatus::pending);
  EXPECT_EQ(store->job(jobs[1].job_id)->message, "LAMMPS: Lost atoms");
  const auto runnable = store->runnable_jobs(id);
  ASSERT_EQ(runnable.size(), 3u);
  EXPECT_EQ(runnable[0].job_id, jobs[3].job_id);
  EXPECT_EQ(runnable[1].job_id, jobs[2].job_id);
  EXPECT_EQ(runnable[2].job_id, jobs[1].job_id);
  EXPECT_TRUE(runnable[1].has_checkpoint);
  EXPECT_FALSE(runnable[2].has_checkpoint);
}

// --- attempts ----------------------------------------------------------------------------

TEST_F(StoreTest, AttemptLifecycle) {
  auto store = open_rw();
  const auto campaign = make_campaign("c", {{1e-4, 1000, {0.2}}}, 1);
  store->sync_campaign(campaign, dir_);
  const std::string job_id = campaign.jobs[0].job_id;
  EXPECT_THROW(store->begin_attempt("nope", "local", "h", 1, ""), StoreError);

  const std::int64_t first = store->begin_attempt(job_id, "slurm", "", 0, "");
  EXPECT_EQ(store->job(job_id)->status, JobStatus::running);
  EXPECT_EQ(store->job(job_id)->attempts, 1);
  EXPECT_THROW(store->begin_attempt(job_id, "local", "h", 1, ""), StoreError);  // one at a time
  store->update_attempt_launch(first, "node7", 4242, "123456");
  EXPECT_THROW(store->update_attempt_launch(999, "x", 1, ""), StoreError);
  store->record_checkpoint(first, 10000);
  EXPECT_TRUE(store->job(job_id)->has_checkpoint);
  auto open = store->open_attempts();
  ASSERT_EQ(open.size(), 1u);
  EXPECT_EQ(open[0].attempt_id, first);
  EXPECT_EQ(open[0].host, "node7");
  EXPECT_EQ(open[0].pid, 4242);
  EXPECT_EQ(open[0].external_id, "123456");
  EXPECT_EQ(open[0].executor, "slurm");
  EXPECT_TRUE(open[0].ended_at.empty());

  // A crash, retried later: the job goes back to pending.
  store->end_attempt(first, -9, AttemptOutcome::crashed, "killed by signal 9", JobStatus::pending);
  EXPECT_THROW(store->end_attempt(first, 0, AttemptOutcome::crashed, "", JobStatus::pending),
               StoreError);
  EXPECT_EQ(store->job(job_id)->status, JobStatus::pending);
  EXPECT_EQ(store->job(job_id)->message, "killed by signal 9");
  EXPECT_TRUE(store->open_attempts().empty());

  // An orchestrator crash leaves an attempt open; the next run abandons it.
  const std::int64_t second = store->begin_attempt(job_id, "local", "h", 77, "");
  store->abandon_attempt(second, "orchestrator restarted; worker 77 gone");
  EXPECT_THROW(store->abandon_attempt(second, "again"), StoreError);
  EXPECT_EQ(store->job(job_id)->status, JobStatus::pending);

  // Statuses that only a result sets, and `running`, are refused and change nothing.
  const std::int64_t third = store->begin_attempt(job_id, "local", "h", 78, "");
  EXPECT_THROW(store->end_attempt(third, 0, AttemptOutcome::crashed, "", JobStatus::done),
               StoreError);
  EXPECT_THROW(store->end_attempt(third, 0, AttemptOutcome::crashed, "", JobStatus::running),
               StoreError);
  EXPECT_EQ(store->open_attempts().size(), 1u);
  EXPECT_EQ(store->job(job_id)->status, JobStatus::running);
  store->end_attempt(third, std::nullopt, AttemptOutcome::timeout, "timed out after 3600 s",
                     JobStatus::failed);

  const auto all = store->attempts(job_id);
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[0].outcome, AttemptOutcome::crashed);
  EXPECT_EQ(all[0].exit_code, -9);
  EXPECT_EQ(all[1].outcome, AttemptOutcome::lost);
  EXPECT_EQ(all[1].message, "orchestrator restarted; worker 77 gone");
  EXPECT_FALSE(all[1].exit_code);
  EXPECT_EQ(all[2].outcome, AttemptOutcome::timeout);
  EXPECT_FALSE(all[2].ended_at.empty());
  EXPECT_EQ(store->job(job_id)->attempts, 3);
  EXPECT_EQ(store->job(job_id)->status, JobStatus::failed);
  EXPECT_EQ(count(*store, "SELECT last_checkpoint_step FROM attempts WHERE attempt_id = " +
                              std::to_string(first)),
            10000);
  // Every outcome is stored as its word and read back as itself; a word that is none of them
  // (another writer's) is an error naming the attempt, not a silent default.
  for (int k = 0; k <= static_cast<int>(AttemptOutcome::invalid_result); ++k) {
    const auto outcome = static_cast<AttemptOutcome>(k);
    EXPECT_EQ(parse_attempt_outcome(to_string(outcome)), outcome) << to_string(outcome);
  }
  EXPECT_FALSE(parse_attempt_outcome("exited").has_value());
  sqlite3_exec(store->handle(), "UPDATE attempts SET outcome = 'exited' WHERE outcome = 'lost'",
               nullptr, nullptr, nullptr);
  try {
    (void)store->attempts(job_id);
    ADD_FAILURE() << "no error for an unknown outcome";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown outcome 'exited'"), std::string::npos)
        << e.what();
  }
}

// --- results -----------------------------------------------------------------------------

double column_value(std::size_t column, int sample) {
  return static_cast<double>(column) * 1.5 + 0.25 * sample;
}

TEST_F(StoreTest, RecordResultImportsSamplesAndSetsStatus) {
  auto store = open_rw();
  const auto campaign = make_campaign("c", {{1e-4, 1000, {0.2}}}, 1);
  store->sync_campaign(campaign, dir_ / "jobs");
  const std::string job_id = campaign.jobs[0].job_id;
  const std::int64_t attempt = store->begin_attempt(job_id, "local", "h", 5, "");
  // A relative series path is resolved against the job directory.
  fs::create_directories(dir_ / "jobs" / job_id);
  fs::rename(write_series("s.csv", 25, column_value), dir_ / "jobs" / job_id / "series.csv");
  store->record_result(attempt, job_id,
                       decode_result_event(result_event("done", {{"mu", {0.31, 0.004}}})),
                       "series.csv");
  store->set_attempt_exit_code(attempt, 0);

  EXPECT_EQ(store->job(job_id)->status, JobStatus::done);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM samples WHERE job_id = '" + job_id + "'"), 25);
  EXPECT_EQ(count(*store, "SELECT min(step) FROM samples"), 100);
  EXPECT_EQ(count(*store, "SELECT max(step) FROM samples"), 2500);
  // Measured columns come back as written: `phi` is index 14 of kSeriesColumns, 14 * 1.5 +
  // 0.25 * 4 at the fifth sample.
  EXPECT_EQ(count(*store, "SELECT count(*) FROM samples WHERE step = 500 AND phi = 22"), 1);
  // Derived columns (mu, D_trace, ...) are recomputed from the measured ones, never stored.
  std::vector<SeriesValues> rows(25);
  for (int k = 0; k < 25; ++k) {
    rows[k][0] = (k + 1) * 100.0;
    for (std::size_t c = 1; c < kSeriesColumns.size(); ++c) rows[k][c] = column_value(c, k);
  }
  SampleHistory history = history_after_first_sample(rows[0]);
  for (int k = 1; k < 25; ++k) {
    derive_series_columns(rows[k], 1.0, ProtocolParams{}.rho_p, history);
  }
  std::vector<SeriesValues> read;
  store->scan_samples(job_id, 0, [&](const SeriesValues& row) { read.push_back(row); });
  ASSERT_EQ(read.size(), 25u);
  for (int k = 0; k < 25; ++k) {
    for (std::size_t c = 0; c < kSeriesColumns.size(); ++c) {
      if (std::isnan(rows[k][c])) {
        EXPECT_TRUE(std::isnan(read[k][c])) << kSeriesColumns[c] << " of sample " << k;
      } else {
        EXPECT_EQ(read[k][c], rows[k][c]) << kSeriesColumns[c] << " of sample " << k;
      }
    }
  }
  // The first sample (no box before it) keeps every column as written: mu = 7 * 1.5.
  EXPECT_EQ(count(*store, "SELECT count(*) FROM samples WHERE step = 100 AND mu = 10.5"), 1);
  const auto attempts = store->attempts(job_id);
  ASSERT_EQ(attempts.size(), 1u);
  EXPECT_EQ(attempts[0].outcome, AttemptOutcome::result);
  EXPECT_EQ(attempts[0].exit_code, 0);
  EXPECT_TRUE(store->open_attempts().empty());
  EXPECT_EQ(count(*store, "SELECT series_samples FROM results"), 25);
  EXPECT_EQ(count(*store,
                  "SELECT count(*) FROM runs WHERE mu = 0.31 AND mu_err = 0.004 AND "
                  "converged = 1 AND steps = 50000 AND strain = 12.5 AND phi IS NULL"),
            1);
  // A finished job never runs again.
  EXPECT_THROW(store->begin_attempt(job_id, "local", "h", 6, ""), StoreError);
}

TEST(SeriesText, TheNumberCheckAcceptsWhatTheConversionReads) {
  for (const char* text :
       {"0", "1", "-1", "+1", "1.", ".5", "-.5", "1e5", "1E-5", "1.5e+300", "nan", "-nan", "NaN",
        "inf", "-inf", "Infinity", "nan(123)", "0.084883586815631878", "2.4167918801981169e-08"}) {
    EXPECT_TRUE(series::is_number_text(text)) << text;
  }
  for (const char* text : {"", "+", "-", ".", "e5", "1e", "1e+", "abc", "1,2", "1 ", " 1", "0x10",
                           "1.2.3", "--1", "nanx", "nan(", "in", "1e5.0", "++1"}) {
    EXPECT_FALSE(series::is_number_text(text)) << text;
  }
}

TEST_F(StoreTest, SeriesColumnsAreMappedByName) {
  auto store = open_rw();
  const auto campaign = make_campaign("c", {{1e-4, 1000, {0.2}}}, 1);
  store->sync_campaign(campaign, dir_);
  const std::string job_id = campaign.jobs[0].job_id;
  const std::int64_t attempt = store->begin_attempt(job_id, "local", "h", 5, "");
  store->record_result(attempt, job_id, decode_result_event(result_event("arrested")),
                       write_text("s.csv",
                                  "mu,step,phi\r\n0.5,10,0.6\r\nnan,20,0.61\r\n"
                                  "-nan,30,inf\r\n+1e-3,40,-inf\r\n"));
  // mu is derived: the first sample keeps it; later ones, without a box, have none.
  EXPECT_EQ(count(*store,
                  "SELECT count(*) FROM samples WHERE step = 10 AND mu = 0.5 AND "
                  "phi = 0.6 AND strain IS NULL"),
            1);
  EXPECT_EQ(count(*store,
                  "SELECT count(*) FROM samples WHERE step = 20 AND mu IS NULL AND "
                  "phi = 0.61"),
            1);
  EXPECT_EQ(count(*store,
                  "SELECT count(*) FROM samples WHERE step = 30 AND mu IS NULL AND "
                  "phi > 1e308"),
            1);
  EXPECT_EQ(count(*store,
                  "SELECT count(*) FROM samples WHERE step = 40 AND mu IS NULL AND "
                  "phi < -1e308"),
            1);
  EXPECT_EQ(store->job(job_id)->status, JobStatus::arrested);
}

TEST_F(StoreTest, SecondResultIsRefusedAndChangesNothing) {
  auto store = open_rw();
  const auto campaign = make_campaign("c", {{1e-4, 1000, {0.2}}}, 1);
  store->sync_campaign(campaign, dir_);
  const std::string job_id = campaign.jobs[0].job_id;
  const std::int64_t attempt = finish(*store, job_id, "done", {{"mu", {0.3, 0.01}}}, 12);
  // Sneak a second open attempt in behind the Store's back, as a buggy scheduler might.
  ASSERT_EQ(sqlite3_exec(store->handle(),
                         ("INSERT INTO attempts (job_id, started_at, executor) VALUES ('" + job_id +
                          "', 'now', 'local')")
                             .c_str(),
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  const std::int64_t sneaky = sqlite3_last_insert_rowid(store->handle());
  try {
    store->record_result(sneaky, job_id,
                         decode_result_event(result_event("arrested", {{"mu", {0.9, 0.1}}})),
                         write_series("other.csv", 40));
    FAIL() << "a second result was accepted";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("already has a result"), std::string::npos) << e.what();
  }
  EXPECT_THROW(store->record_result(attempt, job_id, decode_result_event(result_event("done")),
                                    write_series("third.csv", 3)),
               StoreError);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM results"), 1);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM samples"), 12);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM results WHERE status = 'done' AND mu = 0.3"), 1);
  EXPECT_EQ(store->job(job_id)->status, JobStatus::done);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM attempts WHERE ended_at IS NULL"), 1);
}

TEST_F(StoreTest, MalformedSeriesIsRejectedWithFileAndLineAndChangesNothing) {
  auto store = open_rw();
  const auto campaign = make_campaign("c", {{1e-4, 1000, {0.2}}}, 1);
  store->sync_campaign(campaign, dir_);
  const std::string job_id = campaign.jobs[0].job_id;
  const std::int64_t attempt = store->begin_attempt(job_id, "local", "h", 5, "");
  const std::vector<std::pair<std::string, std::string>> cases{
      {"step,mu\n1,0.1\n2,0.2\n3,abc\n", ":4: column 'mu': expected a number, found 'abc'"},
      {"step,mu\n1,0.1\n2\n", ":3: expected 2 fields, found 1"},
      {"step,mu\n1,0.1\n1,0.2\n", ":3: step 1 does not increase"},
      {"step,bogus\n1,0.1\n", ":1: unknown column 'bogus'"},
      {"mu,phi\n0.1,0.5\n", ":1: the header has no 'step' column"},
      {"step,mu,mu\n1,0.1,0.1\n", ":1: column 'mu' appears twice"},
      {"step,mu\n1.5,0.1\n", ":2: step must be a non-negative integer"},
      {"step,mu\n1,0.1\n\n2,0.2\n", ":3: empty line"},
      {"step,mu\n1,\n", ":2: column 'mu': expected a number, found ''"},
      {"", ":1: empty file"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const fs::path file = write_text("bad" + std::to_string(i) + ".csv", cases[i].first);
    try {
      store->record_result(attempt, job_id, decode_result_event(result_event("done")), file);
      ADD_FAILURE() << "accepted: " << cases[i].first;
    } catch (const StoreError& e) {
      EXPECT_NE(std::string(e.what()).find(file.string() + cases[i].second), std::string::npos)
          << e.what();
    }
  }
  EXPECT_THROW(store->record_result(attempt, job_id, decode_result_event(result_event("done")),
                                    dir_ / "missing.csv"),
               StoreError);
  // Bad events are refused too.
  auto bad_status = result_event("running");
  auto unknown_status = result_event("steady");
  auto other_job = result_event("done");
  other_job["job_id"] = "someone-else";
  auto no_steps = result_event("done");
  no_steps.erase("steps");
  auto null_stat = result_event("done");
  null_stat["stats"]["mu"] = nullptr;
  null_stat["stats"]["phi"] = {{"mean", nullptr}, {"err", nullptr}, {"n", 0}};
  auto bad_stat = result_event("done");
  bad_stat["stats"]["mu"] = {{"mean", "high"}};
  // Refused by the decoding (ResultEventError) or by the store (another job: StoreError).
  for (const auto& event : {bad_status, unknown_status, no_steps, bad_stat}) {
    EXPECT_THROW(decode_result_event(event), ResultEventError) << event.dump();
  }
  EXPECT_THROW(store->record_result(attempt, job_id, decode_result_event(other_job),
                                    write_series("ok.csv", 3)),
               StoreError);
  auto failed = result_event("failed");
  EXPECT_THROW(
      store->record_result(attempt, job_id, decode_result_event(failed), write_series("ok.csv", 3)),
      StoreError);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM samples"), 0);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM results"), 0);
  EXPECT_EQ(store->job(job_id)->status, JobStatus::running);
  EXPECT_EQ(store->open_attempts().size(), 1u);
  // The same attempt can still record a good result; null statistics are stored as NULL.
  store->record_result(attempt, job_id, decode_result_event(null_stat),
                       write_series("good.csv", 3));
  EXPECT_EQ(count(*store, "SELECT count(*) FROM samples"), 3);
  EXPECT_EQ(count(*store,
                  "SELECT count(*) FROM results WHERE mu IS NULL AND phi IS NULL AND "
                  "phi_n = 0"),
            1);
}

// --- views -------------------------------------------------------------------------------

TEST_F(StoreTest, RunsAndPointsAverageRealizationsAndFlagUnusablePoints) {
  auto store = open_rw();
  const auto campaign = make_campaign("c", {{1e-4, 1000, {0.2, 0.4}}}, 3);
  store->sync_campaign(campaign, dir_);
  // Point mu_ext = 0.2: three done realizations, mu = 0.30, 0.33, 0.36 with block errors 0.01.
  const std::vector<double> mus{0.30, 0.33, 0.36};
  for (int r = 0; r < 3; ++r) {
    finish(*store, campaign.jobs[static_cast<std::size_t>(r)].job_id, "done",
           {{"mu", {mus[static_cast<std::size_t>(r)], 0.01}}, {"phi", {0.6, 0.002}}});
  }
  // Point mu_ext = 0.4: two done (I = 0.01 and 0.03, errors 0.004), one arrested.
  finish(*store, campaign.jobs[3].job_id, "done", {{"I", {0.01, 0.004}}});
  finish(*store, campaign.jobs[4].job_id, "done", {{"I", {0.03, 0.004}}});
  finish(*store, campaign.jobs[5].job_id, "arrested", {{"I", {1e-12, 1e-13}}});

  auto ro = open_ro();
  const auto runs = ro->query("SELECT count(*), sum(status = 'done'), sum(in_campaign) FROM runs");
  EXPECT_EQ(runs.rows[0][0], 6);
  EXPECT_EQ(runs.rows[0][1], 5);
  EXPECT_EQ(runs.rows[0][2], 6);

  const auto points = ro->query(
      "SELECT mu_ext, n_realizations, n_done, n_arrested, usable, mu, mu_spread, mu_err, phi, "
      "phi_spread, phi_err, I, I_spread, I_err FROM points ORDER BY mu_ext");
  ASSERT_EQ(points.rows.size(), 2u);
  const auto& good = points.rows[0];
  EXPECT_EQ(good[1], 3);
  EXPECT_EQ(good[2], 3);
  EXPECT_EQ(good[3], 0);
  EXPECT_EQ(good[4], 1);
  EXPECT_NEAR(good[5].get<double>(), 0.33, 1e-12);
  EXPECT_NEAR(good[6].get<double>(), 0.03, 1e-12);  // sample std dev of 0.30, 0.33, 0.36
  // Larger of sqrt(3 * 0.01^2) / 3 = 0.00577 and 0.03 / sqrt(3) = 0.01732.
  EXPECT_NEAR(good[7].get<double>(), 0.03 / std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(good[8].get<double>(), 0.6, 1e-12);
  EXPECT_NEAR(good[9].get<double>(), 0.0, 1e-9);
  // No spread: the propagated block error sqrt(3 * 0.002^2) / 3.
  EXPECT_NEAR(good[10].get<double>(), std::sqrt(3.0) * 0.002 / 3.0, 1e-12);
  EXPECT_TRUE(good[11].is_null());

  const auto& bad = points.rows[1];
  EXPECT_EQ(bad[1], 3);
  EXPECT_EQ(bad[2], 2);
  EXPECT_EQ(bad[3], 1);
  EXPECT_EQ(bad[4], 0);                             // one realization arrested
  EXPECT_NEAR(bad[11].get<double>(), 0.02, 1e-12);  // over the done realizations only
  EXPECT_NEAR(bad[12].get<double>(), std::sqrt(2.0) * 0.01, 1e-12);
  EXPECT_NEAR(bad[13].get<double>(), 0.01, 1e-12);  // max(sqrt(2)*0.004/2, 0.01414/sqrt 2)

  // A point with an unfinished realization is not usable either.
  store->sync_campaign(make_campaign("c", {{1e-4, 1000, {0.2, 0.4}}}, 4), dir_);
  const auto after = ro->query("SELECT usable, n_realizations FROM points WHERE mu_ext = 0.2");
  EXPECT_EQ(after.rows[0][0], 0);
  EXPECT_EQ(after.rows[0][1], 4);
}

// --- query, export, status ---------------------------------------------------------------

TEST_F(StoreTest, RowsAreReadByColumnNameAndAMissingNameSaysWhichAndWhere) {
  auto store = open_rw();
  sql::Statement stmt(store->handle(), "SELECT 7 AS seven, 'x' AS letter");
  EXPECT_EQ(stmt.column_index("letter"), 1);
  EXPECT_EQ(stmt.column_index("seven"), 0);
  try {
    (void)stmt.column_index("eight");
    ADD_FAILURE() << "no error for a missing column";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("no result column 'eight'"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("SELECT 7 AS seven"), std::string::npos) << e.what();
  }
}

TEST_F(StoreTest, QueryRefusesWritesAndChangesNothing) {
  {
    auto store = open_rw();
    const auto campaign = make_campaign("c", {{1e-4, 1000, {0.2, 0.3}}}, 1);
    store->sync_campaign(campaign, dir_);
    finish(*store, campaign.jobs[0].job_id, "done", {{"mu", {0.3, 0.01}}}, 5);
  }
  const fs::path attached = dir_ / "attached.db";
  auto ro = open_ro();
  const std::vector<std::string> writes{
      // NOLINTNEXTLINE(bugprone-suspicious-missing-comma): one statement on two lines
      "INSERT INTO jobs (job_id, N, P, mu_ext, realization, seed, spec, job_dir, created_at) "
      "VALUES ('x', 1, 1, 1, 0, 1, '{}', '', '')",
      "UPDATE jobs SET status = 'failed'",
      "DELETE FROM samples",
      "DELETE FROM jobs WHERE 0",
      "DROP VIEW runs",
      "DROP TABLE samples",
      "CREATE TABLE t (x)",
      "CREATE TEMP TABLE t (x)",
      "ALTER TABLE jobs ADD COLUMN y",
      "ATTACH DATABASE '" + attached.string() + "' AS other",
      "DETACH DATABASE main",
      "PRAGMA user_version = 7",
      "PRAGMA query_only = 0",
      "PRAGMA journal_mode = DELETE",
      "VACUUM",
      "REINDEX",
      "ANALYZE",
      "REPLACE INTO campaigns (campaign_id, name, source, hash, created_at, updated_at) "
      "VALUES (1, 'x', '', '', '', '')",
      "WITH x AS (SELECT 1) DELETE FROM samples",
      "SELECT 1; DELETE FROM samples",
      "SELECT count(*) FROM runs; UPDATE results SET mu = 0",
  };
  for (const std::string& sql : writes) {
    try {
      ro->query(sql);
      ADD_FAILURE() << "not refused: " << sql;
    } catch (const StoreError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("query is read-only: ", 0), 0u)
          << sql << " -> " << e.what();
    }
  }
  EXPECT_FALSE(fs::exists(attached));
  auto check = open_rw();
  EXPECT_EQ(count(*check, "SELECT count(*) FROM jobs"), 2);
  EXPECT_EQ(count(*check, "SELECT count(*) FROM jobs WHERE status = 'failed'"), 0);
  EXPECT_EQ(count(*check, "SELECT count(*) FROM samples"), 5);
  EXPECT_EQ(count(*check, "SELECT count(*) FROM results WHERE mu = 0.3"), 1);
  EXPECT_EQ(count(*check, "SELECT count(*) FROM sqlite_schema WHERE name IN ('runs', 't')"), 1);
  EXPECT_EQ(check->schema_version(), Store::current_schema_version());
  EXPECT_EQ(check->integrity_check(), "ok");

  // Reads pass, including reporting pragmas; several statements give the last one's rows.
  EXPECT_EQ(ro->query("SELECT count(*) AS n FROM runs").columns, std::vector<std::string>{"n"});
  EXPECT_FALSE(ro->query("PRAGMA table_info(points)").rows.empty());
  EXPECT_EQ(ro->query("PRAGMA user_version").rows[0][0], Store::current_schema_version());
  const auto last = ro->query("SELECT 1; -- comment\n SELECT 'a', 2.5, NULL;  ");
  ASSERT_EQ(last.rows.size(), 1u);
  EXPECT_EQ(last.rows[0][0], "a");
  EXPECT_EQ(last.rows[0][1], 2.5);
  EXPECT_TRUE(last.rows[0][2].is_null());
  EXPECT_THROW(ro->query("SELEKT 1"), StoreError);
  EXPECT_THROW(ro->query("  "), StoreError);
  EXPECT_THROW(check->query("SELECT 1"), StoreError);  // only on a read-only store
}

TEST_F(StoreTest, ExportWritesRunsAndPointsAsCsvAndJson) {
  auto store = open_rw();
  const auto campaign = make_campaign("c,\"q\"", {{1e-4, 1000, {0.2, 0.3}}}, 2);
  store->sync_campaign(campaign, dir_);
  finish(*store, campaign.jobs[0].job_id, "done", {{"mu", {0.1 + 0.2, 0.01}}});

  const std::string csv = store->export_table("runs", ExportFormat::csv);
  std::istringstream lines(csv);
  std::string header;
  std::getline(lines, header);
  EXPECT_EQ(header.rfind("job_id,P,N,mu_ext,realization,status,I,I_var,I_err,", 0), 0u) << header;
  int rows = 0;
  for (std::string line; std::getline(lines, line);) ++rows;
  EXPECT_EQ(rows, 4);
  EXPECT_NE(csv.find(",0.30000000000000004,"), std::string::npos);  // reals round-trip
  EXPECT_NE(csv.find("\"c,\"\"q\"\"\""), std::string::npos);        // RFC 4180 quoting

  const auto json = nlohmann::json::parse(store->export_table("points", ExportFormat::json));
  ASSERT_TRUE(json.is_array());
  ASSERT_EQ(json.size(), 2u);
  EXPECT_EQ(json[0]["campaign"], "c,\"q\"");
  EXPECT_EQ(json[0]["n_realizations"], 2);
  EXPECT_EQ(json[0]["usable"], 0);
  EXPECT_DOUBLE_EQ(json[0]["mu"].get<double>(), 0.1 + 0.2);
  EXPECT_TRUE(json[1]["mu"].is_null());
  EXPECT_THROW(store->export_table("jobs", ExportFormat::csv), StoreError);
  EXPECT_THROW(store->export_table("runs; DROP TABLE jobs", ExportFormat::csv), StoreError);
}

TEST(RowFormatter, StreamedPiecesAreExactlyTheWholeTextAndStayBounded) {
  Store::QueryResult result;
  result.columns = {"id", "name", "x"};
  for (int i = 0; i < 5000; ++i) {
    result.rows.push_back({i, "row \"" + std::to_string(i) + "\", with comma",
                           i % 7 == 0 ? nlohmann::json() : nlohmann::json(0.1 * i)});
  }
  for (const ExportFormat format : {ExportFormat::csv, ExportFormat::json}) {
    // The reference: nlohmann's dump of the whole array, and CSV as documented.
    std::string whole;
    if (format == ExportFormat::json) {
      nlohmann::json rows = nlohmann::json::array();
      for (const auto& row : result.rows) {
        nlohmann::json object = nlohmann::json::object();
        for (std::size_t c = 0; c < result.columns.size(); ++c) object[result.columns[c]] = row[c];
        rows.push_back(object);
      }
      whole = rows.dump(1) + "\n";
    }
    std::vector<std::size_t> pieces;
    std::string joined;
    RowFormatter formatter(format, [&](std::string_view piece) {
      pieces.push_back(piece.size());
      joined += piece;
    });
    formatter.columns(result.columns);
    for (const auto& row : result.rows) formatter.row(row);
    formatter.finish();
    EXPECT_EQ(joined, format_rows(result, format));
    if (format == ExportFormat::json) {
      EXPECT_EQ(joined, whole);
    }
    EXPECT_GT(pieces.size(), 3u);  // handed over while the rows came, not at the end
    for (const std::size_t size : pieces) EXPECT_LT(size, 70u * 1024u);
  }
  // No rows: the header alone, or an empty array.
  Store::QueryResult empty;
  empty.columns = {"a"};
  EXPECT_EQ(format_rows(empty, ExportFormat::csv), "a\n");
  EXPECT_EQ(format_rows(empty, ExportFormat::json), "[]\n");
}

TEST_F(StoreTest, QueryRowsStreamsTheLastStatementAndStopsAtTheRowCap) {
  auto store = open_rw();
  store.reset();
  auto ro = Store::open(db_path_, Store::Mode::read_only);
  struct Counting : Store::RowSink {
    std::vector<std::string> names;
    std::vector<std::int64_t> seen;
    void columns(const std::vector<std::string>& n) override { names = n; }
    void row(const std::vector<nlohmann::json>& cells) override {
      seen.push_back(cells.at(0).get<std::int64_t>());
    }
  } sink;
  ro->query_rows(
      "SELECT 7 AS a; WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c "
      "WHERE x < 10) SELECT x FROM c",
      sink);
  EXPECT_EQ(sink.names, std::vector<std::string>{"x"});
  ASSERT_EQ(sink.seen.size(), 10u);
  EXPECT_EQ(sink.seen.back(), 10);
  ro->set_read_limits({3, std::chrono::milliseconds(0)});
  Counting capped;
  try {
    ro->query_rows(
        "WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c) SELECT x FROM c", capped);
    ADD_FAILURE() << "no row cap";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("more than 3 rows (--max-rows)"), std::string::npos);
  }
  EXPECT_EQ(capped.seen, (std::vector<std::int64_t>{1, 2, 3}));  // streamed before the cap
}

TEST_F(StoreTest, StatusCountsPerCampaignAndStateWithRunningAndFailures) {
  auto store = open_rw();
  const auto campaign = make_campaign("paper", {{1e-4, 300, {0.2, 0.3}}, {1e-3, 1000, {0.2}}}, 2);
  store->sync_campaign(campaign, dir_);
  const auto& jobs = campaign.jobs;  // state 0: jobs 0-3, state 1: jobs 4-5
  finish(*store, jobs[0].job_id, "done");
  finish(*store, jobs[1].job_id, "non_simple_shear");
  const std::int64_t failed = store->begin_attempt(jobs[2].job_id, "local", "h", 1, "");
  store->end_attempt(failed, 1, AttemptOutcome::failed,
                     "ERROR: Lost atoms: original 300 current 299", JobStatus::failed);
  const std::int64_t running = store->begin_attempt(jobs[4].job_id, "local", "node1", 99, "");
  store->record_checkpoint(running, 5000);

  const StatusSummary status = store->status();
  EXPECT_EQ(status.schema_version, Store::current_schema_version());
  ASSERT_EQ(status.campaigns.size(), 1u);
  const auto& c = status.campaigns[0];
  EXPECT_EQ(c.name, "paper");
  EXPECT_EQ(c.jobs, 6);
  EXPECT_EQ(c.left, 3);
  EXPECT_EQ(c.counts[JobStatus::done], 1);
  EXPECT_EQ(c.counts[JobStatus::non_simple_shear], 1);
  EXPECT_EQ(c.counts[JobStatus::failed], 1);
  EXPECT_EQ(c.counts[JobStatus::running], 1);
  EXPECT_EQ(c.counts[JobStatus::pending], 2);
  EXPECT_EQ(c.counts[JobStatus::box_guard], 0);
  ASSERT_EQ(c.states.size(), 2u);
  EXPECT_EQ(c.states[0].N, 300);
  EXPECT_EQ(c.states[0].jobs, 4);
  EXPECT_EQ(c.states[0].counts[JobStatus::pending], 1);
  EXPECT_EQ(c.states[1].P, 1e-3);
  EXPECT_EQ(c.states[1].counts[JobStatus::running], 1);
  ASSERT_EQ(c.running.size(), 1u);
  EXPECT_EQ(c.running[0].job_id, jobs[4].job_id);
  EXPECT_EQ(c.running[0].host, "node1");
  EXPECT_EQ(c.running[0].pid, 99);
  EXPECT_EQ(c.running[0].last_checkpoint_step, 5000);
  ASSERT_EQ(c.failures.size(), 1u);
  EXPECT_EQ(c.failures[0].job_id, jobs[2].job_id);
  EXPECT_EQ(c.failures[0].reason, "ERROR: Lost atoms: original 300 current 299");
  EXPECT_EQ(status.total_jobs, 6);
  EXPECT_EQ(status.total_counts[JobStatus::failed], 1);

  // The same summary from a read-only store (what `rheosweep status` opens).
  store.reset();
  EXPECT_EQ(open_ro()->status(), status);
}

TEST_F(StoreTest, JobCountsFollowEverySyncAttemptResultAndRelink) {
  auto store = open_rw();
  auto first = make_campaign("c", {{1e-4, 300, {0.2, 0.3}}, {1e-3, 1000, {0.2}}}, 3);
  for (auto& job : first.jobs) job.spec.run.max_steps = 4000 + 1000 * job.realization;
  const std::int64_t id = store->sync_campaign(first, dir_);
  EXPECT_EQ(count(*store, kJobCountsMismatches), 0);
  EXPECT_EQ(count(*store, "SELECT sum(jobs) FROM job_counts"), 9);
  // A new campaign's links were counted without the link trigger, which is back.
  EXPECT_EQ(count(*store,
                  "SELECT count(*) FROM sqlite_master WHERE type = 'trigger' AND "
                  "name = 'job_counts_link'"),
            1);

  finish(*store, first.jobs[0].job_id, "done");
  finish(*store, first.jobs[1].job_id, "arrested");
  const std::int64_t failed = store->begin_attempt(first.jobs[2].job_id, "local", "h", 1, "");
  store->end_attempt(failed, 1, AttemptOutcome::failed, "boom", JobStatus::failed);
  const std::int64_t left = store->begin_attempt(first.jobs[3].job_id, "local", "h", 2, "");
  EXPECT_EQ(count(*store, kJobCountsMismatches), 0);
  store->end_attempt(left, 75, AttemptOutcome::checkpointed, "", JobStatus::pending);
  EXPECT_EQ(count(*store, kJobCountsMismatches), 0);

  // Runnable points: the 9 jobs less the 3 finished or failed, one row per point and range.
  std::int64_t runnable = 0;
  for (const auto& point : store->runnable_points(id)) {
    EXPECT_GT(point.jobs, 0);
    EXPECT_GE(point.max_steps, 4000);
    runnable += point.jobs;
  }
  EXPECT_EQ(runnable, 6);
  EXPECT_EQ(static_cast<std::size_t>(runnable), store->runnable_jobs(id).size());

  // A resync re-queues the failed job; a second campaign shares a job; a protocol change drops
  // every job of the first campaign (in_campaign 0) and links new ones.
  store->sync_campaign(first, dir_);
  const auto other = make_campaign("other", {{1e-4, 300, {0.2}}}, 1);
  store->sync_campaign(other, dir_);
  EXPECT_EQ(count(*store, kJobCountsMismatches), 0);
  const auto changed = make_campaign("c", {{1e-4, 300, {0.2, 0.3}}}, 2, 0.01);
  store->sync_campaign(changed, dir_);
  EXPECT_EQ(count(*store, kJobCountsMismatches), 0);
  EXPECT_EQ(count(*store, "SELECT sum(jobs) FROM job_counts WHERE campaign_id = " +
                              std::to_string(id) + " AND in_campaign = 0"),
            9);
  finish(*store, first.jobs[4].job_id, "done");  // dropped from the campaign, still counted
  EXPECT_EQ(count(*store, kJobCountsMismatches), 0);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM job_counts WHERE jobs <= 0"), 0);

  // The cost model's rows follow the results, through a reanalysis-like update too.
  EXPECT_EQ(count(*store, kRunCostsMismatches), 0);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM run_costs"), 3);
  const auto costs = store->cost_samples(id);
  ASSERT_EQ(costs.size(), 3u);
  for (const auto& c : costs) {
    EXPECT_EQ(c.steps, 50000);
    EXPECT_DOUBLE_EQ(c.wall_s, 3.5);
    EXPECT_EQ(c.ranks, 1);
    EXPECT_EQ(c.strain, 12.5);
  }
  EXPECT_EQ(costs[0].P, 1e-4);  // by P, N, mu_ext
  sqlite3_exec(store->handle(), "UPDATE results SET status = 'not_steady', steps = 7", nullptr,
               nullptr, nullptr);
  EXPECT_EQ(count(*store, kRunCostsMismatches), 0);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM run_costs WHERE steps = 7"), 3);

  // Deleting a campaign (its links cascade) takes its rows away.
  sqlite3_exec(store->handle(), "DELETE FROM campaigns WHERE name = 'other'", nullptr, nullptr,
               nullptr);
  EXPECT_EQ(count(*store, kJobCountsMismatches), 0);

  // The status summary reads these counts; it agrees with the jobs.
  const StatusSummary status = store->status();
  ASSERT_EQ(status.campaigns.size(), 1u);
  EXPECT_EQ(status.campaigns[0].jobs, 4);
  EXPECT_EQ(status.campaigns[0].dropped_jobs, 9);
}

TEST_F(StoreTest, PlanMarksTheJobsLinkedToTheCampaignNow) {
  auto store = open_rw();
  const auto first = make_campaign("c", {{1e-4, 300, {0.2, 0.3}}}, 1);
  store->sync_campaign(first, dir_);
  const auto other = make_campaign("other", {{1e-4, 300, {0.2, 0.3, 0.4}}}, 1);
  // Jobs 0 and 1 are linked to "c"; the third of "other" is in the database, not in "c".
  const auto entries = store->plan(other);
  ASSERT_EQ(entries.size(), 3u);
  EXPECT_FALSE(entries[0].linked);  // other's view: none linked to "other" yet
  store->sync_campaign(other, dir_);
  for (const auto& e : store->plan(other)) EXPECT_TRUE(e.linked) << e.job_id;
  const auto shrunk = make_campaign("other", {{1e-4, 300, {0.2}}}, 1);
  store->sync_campaign(shrunk, dir_);
  const auto again = store->plan(other);  // 0.3 and 0.4 were dropped from "other"
  EXPECT_TRUE(again[0].linked);
  EXPECT_FALSE(again[1].linked);
  EXPECT_FALSE(again[2].linked);
}

// --- concurrency and crashes -------------------------------------------------------------

TEST_F(StoreTest, ReadersAreNotBlockedAndSeeOnlyCommittedState) {
  auto store = open_rw();
  const auto campaign = make_campaign("c", {{1e-4, 1000, {0.2, 0.3}}}, 1);
  store->sync_campaign(campaign, dir_);
  auto ro = open_ro();
  // The writer is in the middle of a transaction (as during a long series import).
  ASSERT_EQ(sqlite3_exec(store->handle(),
                         "BEGIN IMMEDIATE; UPDATE jobs SET status = 'failed', message = 'x';",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(ro->status().campaigns[0].counts[JobStatus::pending], 2);
  EXPECT_EQ(ro->query("SELECT count(*) FROM runs WHERE status = 'failed'").rows[0][0], 0);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));  // no busy wait
  ASSERT_EQ(sqlite3_exec(store->handle(), "ROLLBACK", nullptr, nullptr, nullptr), SQLITE_OK);
}

TEST_F(StoreTest, KillDuringResultImportLeavesTheLastCommittedState) {
  {
    auto store = open_rw();
    store->sync_campaign(make_campaign("c", {{1e-4, 1000, {0.2}}}, 1), dir_);
  }
  const std::string job_id = make_campaign("c", {{1e-4, 1000, {0.2}}}, 1).jobs[0].job_id;
  const fs::path fifo = dir_ / "series.fifo";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The child is the orchestrator: it starts an attempt, checkpoints, then imports a result
    // whose series arrives through the FIFO; it is killed while the import is in progress.
    try {
      auto store = open_rw();
      const std::int64_t attempt = store->begin_attempt(job_id, "local", "h", getpid(), "");
      store->record_checkpoint(attempt, 30000);
      store->record_result(attempt, job_id, decode_result_event(result_event("done")), fifo);
    } catch (...) {
      _exit(3);
    }
    _exit(4);
  }
  {
    std::string text;
    for (std::size_t c = 0; c < kSeriesColumns.size(); ++c) {
      text += (c ? "," : "") + std::string(kSeriesColumns[c]);
    }
    text += "\n";
    for (int k = 1; k <= 20000; ++k) {
      text += std::to_string(k);
      for (std::size_t c = 1; c < kSeriesColumns.size(); ++c) text += ",0.5";
      text += "\n";
    }
    // Open without blocking (a child that died early must not hang the test), then write
    // the rows but never close: the child imports them inside its open transaction and waits
    // for the rest of the file when it is killed.
    signal(SIGPIPE, SIG_IGN);
    int fd = -1;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (fd < 0 && std::chrono::steady_clock::now() < deadline) {
      fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
      if (fd < 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ASSERT_GE(fd, 0) << "the child never opened the series file";
    fcntl(fd, F_SETFL, 0);
    std::size_t written = 0;
    while (written < text.size()) {
      const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
      ASSERT_GT(n, 0) << "the child stopped reading";
      written += static_cast<std::size_t>(n);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    kill(child, SIGKILL);
    int wstatus = 0;
    waitpid(child, &wstatus, 0);
    ::close(fd);
    ASSERT_TRUE(WIFSIGNALED(wstatus)) << "the child finished before it was killed";
  }
  auto store = open_rw();
  EXPECT_EQ(store->integrity_check(), "ok");
  EXPECT_EQ(count(*store, "SELECT count(*) FROM samples"), 0);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM results"), 0);
  const auto job = store->job(job_id);
  EXPECT_EQ(job->status, JobStatus::running);
  EXPECT_TRUE(job->has_checkpoint);
  const auto open = store->open_attempts();
  ASSERT_EQ(open.size(), 1u);
  // The restarted orchestrator abandons the lost attempt and runs the job again.
  store->abandon_attempt(open[0].attempt_id, "orchestrator was killed");
  const std::int64_t again = store->begin_attempt(job_id, "local", "h", 1, "");
  store->record_result(again, job_id, decode_result_event(result_event("done")),
                       write_series("s.csv", 7));
  EXPECT_EQ(count(*store, "SELECT count(*) FROM samples"), 7);
  EXPECT_EQ(store->integrity_check(), "ok");
}

TEST(JobStatusNames, TheStoreReadsEveryNameOfTheVocabulary) {
  for (const JobStatus status : kJobStatuses) {
    EXPECT_EQ(job_status_from_string(to_string(status)), status);
  }
  EXPECT_THROW(job_status_from_string("steady"), StoreError);
}

// db/schema.sql repeats the vocabulary in a CHECK constraint (SQL cannot include a header):
// it must accept exactly the names of rheo/job_status.hpp.
TEST_F(StoreTest, TheSchemaAcceptsExactlyTheJobStatusVocabulary) {
  auto store = open_rw();
  const auto campaign = make_campaign("c", {{1e-4, 300, {0.2}}}, 1);
  store->sync_campaign(campaign, dir_);
  auto set_status = [&](const std::string& name) {
    const std::string sql = "UPDATE jobs SET status = '" + name + "'";
    return sqlite3_exec(store->handle(), sql.c_str(), nullptr, nullptr, nullptr);
  };
  for (const JobStatus status : kJobStatuses) EXPECT_EQ(set_status(to_string(status)), SQLITE_OK);
  EXPECT_NE(set_status("steady"), SQLITE_OK);
}

}  // namespace
}  // namespace rheo

// --- reanalysis ------------------------------------------------------------------------------

namespace rheo {
namespace {

/// A simple-shear history (g = 2e-4, a sample every 2 time units, tilt flipping at half the box)
/// under a constant stress with mu = 0.15, whose per-sample columns carry biased values (mu 0.07)
/// as an analysis-version-1 worker would have averaged them.
double sheared_series(std::size_t c, int k) {
  const std::string_view name = kSeriesColumns[c];
  const double t = 2.0 * (k + 1), g = 2e-4;
  if (name == "time") return t;
  if (name == "lx" || name == "ly" || name == "lz") return 10;
  if (name == "xy") return std::remainder(g * 10 * t, 10.0);
  if (name == "sigma_xx" || name == "sigma_yy" || name == "sigma_zz") return -1e-3;
  if (name == "sigma_xy") return 1.5e-4;
  if (name == "pressure") return 1e-3;
  if (name == "shear_rate") return g;
  if (name == "I") return g * std::sqrt(1.91 / 1e-3) * (1 + 0.01 * std::sin(1.3 * k));
  if (name == "mu") return 0.07 + 0.01 * std::sin(1.3 * k);
  if (name == "phi") return 0.6 + 0.001 * std::sin(0.7 * k);
  if (name == "Z") return 5.5;
  return 0.0;
}

TEST_F(StoreTest, ReanalyzeRecomputesAnOlderResultFromItsStoredSeries) {
  auto store = open_rw();
  const auto campaign = make_campaign("c", {{1e-3, 300, {0.2}}}, 1);
  store->sync_campaign(campaign, dir_ / "jobs");
  const std::string job_id = campaign.jobs[0].job_id;
  const std::int64_t attempt = store->begin_attempt(job_id, "local", "host", 42, "");
  store->record_result(attempt, job_id,
                       decode_result_event(result_event("done", {{"mu", {0.07, 0.001}}})),
                       write_series("old.csv", 2000, sheared_series));
  EXPECT_EQ(count(*store, "SELECT count(*) FROM results WHERE analysis_version = 1"), 1);
  EXPECT_EQ(store->stale_result_count(kAnalysisVersion), 1);

  const ReanalysisSummary summary = reanalyze(*store, std::nullopt, true);
  EXPECT_EQ(summary.results, 1);
  EXPECT_EQ(summary.by_status.at("done"), 1);
  EXPECT_EQ(store->stale_result_count(kAnalysisVersion), 0);
  const auto rows = count(*store,
                          "SELECT count(*) FROM runs WHERE analysis_version = 2 AND "
                          "status = 'done' AND abs(mu - 0.15) < 1e-6 AND "
                          "abs(shear_rate - 2e-4) < 1e-9 AND trD_g IS NOT NULL");
  EXPECT_EQ(rows, 1);
  // The measured columns are as the worker wrote them; the per-sample mu is recomputed from the
  // box and the stress (0.15, not the biased 0.07 of the file), except the first sample's,
  // which has no box before it and keeps the file's value.
  EXPECT_EQ(count(*store, "SELECT count(*) FROM samples WHERE phi > 0.598 AND phi < 0.602"), 2000);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM samples WHERE abs(mu - 0.15) < 1e-6"), 1999);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM samples WHERE step = 100 AND mu = 0.07"), 1);
  // Nothing stale is left: a second pass does nothing; a full pass recomputes the same values.
  EXPECT_EQ(reanalyze(*store, std::nullopt, true).results, 0);
  EXPECT_EQ(reanalyze(*store, std::nullopt, false).results, 1);
  EXPECT_EQ(count(*store, "SELECT count(*) FROM runs WHERE abs(mu - 0.15) < 1e-6"), 1);
  EXPECT_THROW(reanalyze(*store, std::string("no such campaign"), false), StoreError);
  // not_steady is a status the migrated schema accepts.
  nlohmann::json event = store->stored_results(std::nullopt)[0].event;
  event["status"] = "not_steady";
  event["reason"] = "test";
  EXPECT_NO_THROW(store->replace_analysis(job_id, decode_result_event(event)));
  EXPECT_EQ(count(*store, "SELECT count(*) FROM jobs WHERE status = 'not_steady'"), 1);
}

}  // namespace
}  // namespace rheo
