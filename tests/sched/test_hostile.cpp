// Hostile input (issues 8 and 17): the real `rheosweep` executable against tampered campaign files,
// databases and job directories, and workers that misbehave (the fake worker, or a shell
// script that speaks the protocol). Each case asserts the exit code, the message, and that the
// database and the finished results are unchanged. docs/cli.md, "Failure behaviour".
#include <grp.h>
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>

#include <fstream>
#include <set>

#include "../../orchestrator/run/recorded_series.hpp"
#include "support/cli_harness.hpp"

using namespace rheo;
using namespace rheo::testing;
using namespace std::chrono_literals;

namespace {

bool contains(const std::string& text, const std::string& needle) {
  return text.find(needle) != std::string::npos;
}

/// A finished sweep of 3 fake jobs (all done), shared by the cases that tamper with it.
struct FinishedSweep : Sweep {
  FinishedSweep() {
    write_campaign({0.1, 0.2, 0.3});
    auto r = start_run({"-j", "2"});
    const auto rc = r->wait(60s);
    EXPECT_EQ(rc, 0) << r->err();
  }
  /// What must not change: the results and the database's integrity.
  std::vector<std::vector<nlohmann::json>> results() const {
    return rows("SELECT job_id, status, steps, mu FROM runs ORDER BY job_id");
  }
};

/// Waits until COUNT attempts have a pid and are open.
bool wait_for_running(const Sweep& s, std::int64_t count, std::chrono::milliseconds limit = 15s) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    if (s.poll_scalar("SELECT count(*) FROM attempts WHERE pid > 0 AND ended_at IS NULL") >=
        count) {
      return true;
    }
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

bool alive(pid_t pid) {
  return ::kill(pid, 0) == 0;
}

/// A worker that is a shell script: prints hello, copies DIR/series.csv into the job directory,
/// prints the result template DIR/result.tmpl with @ID@ replaced by the job id, and writes the
/// same to result.json. PRELUDE runs first (shell code; $dir is the job directory).
fs::path scripted_worker(const fs::path& dir, const std::string& result_template,
                         const std::string& series, const std::string& prelude = "") {
  write_file(dir / "result.tmpl", result_template);
  write_file(dir / "series.tmpl", series);
  fs::path script = dir / "worker.sh";
  write_file(script,
             "#!/bin/sh\n"
             "job=\"$2\"; dir=$(dirname \"$job\")\n"
             "id=$(sed -n 's/^ *\"job_id\": *\"\\([^\"]*\\)\".*/\\1/p' \"$job\" | head -n 1)\n"
             "printf '{\"v\":1,\"event\":\"hello\",\"protocol\":1,\"worker\":\"script\","
             "\"lammps_version\":\"none\",\"job_id\":\"%s\"}\\n' \"$id\"\n" +
                 prelude + "\ncp '" + (dir / "series.tmpl").string() +
                 "' \"$dir/series.csv\"\n"
                 "sed \"s/@ID@/$id/g\" '" +
                 (dir / "result.tmpl").string() +
                 "' > \"$dir/result.json\"\n"
                 "sed \"s/@ID@/$id/g\" '" +
                 (dir / "result.tmpl").string() + "'\n");
  ::chmod(script.c_str(), 0755);
  return script;
}

/// A valid result line of STEPS steps (stats for mu only) and its series (one row per 100).
std::string good_result(std::int64_t steps = 200, const std::string& extra = "") {
  return R"({"v":1,"event":"result","job_id":"@ID@","status":"done","steps":)" +
         std::to_string(steps) +
         R"(,"converged":true,"series_file":"series.csv","stats":{"mu":{"mean":0.1,"var":0.01,)"
         R"("err":0.001,"n":2,"n_eff":2,"plateau":true}})" +
         extra + "}\n";
}
std::string good_series(std::int64_t steps = 200) {
  std::string text = "step,mu\n";
  for (std::int64_t s = 100; s <= steps; s += 100) text += std::to_string(s) + ",0.1\n";
  return text;
}

/// Runs the scripted worker WORKER on a one-job campaign; returns the exit code.
int run_scripted(Sweep& s, const fs::path& worker, std::string* err = nullptr,
                 std::chrono::seconds limit = 60s) {
  return s.run({"run", s.campaign.string(), "--db", s.db.string(), "--worker", worker.string(),
                "--max-attempts", "1", "--retry-delay", "0.05"},
               nullptr, err, limit);
}

std::string last_attempt_message(const Sweep& s) {
  auto r = s.rows("SELECT outcome || ': ' || message FROM attempts ORDER BY attempt_id DESC");
  return r.empty() ? "" : r[0][0].get<std::string>();
}

/// One job (mu_ext 0.1) run by the fake worker until its first checkpoint, then SIGTERM: the
/// job is left pending with a checkpoint to resume from.
void stop_after_the_first_checkpoint(Sweep& s) {
  s.write_campaign({0.1});
  s.env["RHEO_FAKE_SECONDS"] = "3";
  auto first = s.start_run();
  ASSERT_TRUE(
      s.wait_for("SELECT count(*) FROM jobs WHERE last_checkpoint_step IS NOT NULL", 1, 20s));
  first->signal(SIGTERM);
  ASSERT_EQ(first->wait(20s), 143) << first->err();
}

}  // namespace

// --- 1. export onto the database ---------------------------------------------------------

TEST(Hostile, ExportRefusesTheDatabaseAndItsCompanionsByIdentity) {
  FinishedSweep s;
  const auto before = s.results();
  const std::string bytes = read_file(s.db);
  fs::create_symlink(s.db, s.dir.path() / "link.db");
  fs::create_hard_link(s.db, s.dir.path() / "hard.db");
  const std::vector<fs::path> targets{
      s.db,
      s.dir.path() / "link.db",
      s.dir.path() / "hard.db",
      s.dir.path() / "." / "sweep.db",
      fs::path(s.db.string() + "-wal"),  // absent now: same directory and name
      fs::path(s.db.string() + "-shm"),
  };
  for (const auto& out : targets) {
    std::string err;
    EXPECT_EQ(s.run({"export", "--db", s.db.string(), "--format", "csv", "--out", out.string()},
                    nullptr, &err),
              2)
        << out;
    EXPECT_TRUE(contains(err, "is the database")) << err;
  }
  EXPECT_EQ(read_file(s.db), bytes);
  EXPECT_EQ(s.results(), before);
  EXPECT_EQ(s.store()->integrity_check(), "ok");

  // A real export replaces its file in one rename and leaves no temporary file behind.
  const fs::path out = s.dir.path() / "runs.csv";
  write_file(out, "old\n");
  ASSERT_EQ(s.run({"export", "--db", s.db.string(), "--format", "csv", "--out", out.string()}), 0);
  EXPECT_TRUE(contains(read_file(out), "job_id"));
  for (const auto& entry : fs::directory_iterator(s.dir.path())) {
    EXPECT_FALSE(contains(entry.path().filename().string(), ".runs.csv.")) << entry.path();
  }
}

// --- 2. writer lock by identity; a live orchestrator's workers are never killed ----------

TEST(Hostile, SymlinkedDatabaseMeetsTheSameLockAndCopiesDoNotKillLiveWorkers) {
  Sweep s;
  s.write_campaign({0.1});
  s.env["RHEO_FAKE_MODE"] = "hang";
  // The database is created by the first run through a symlink in another directory.
  fs::create_directories(s.dir.path() / "other");
  const fs::path link = s.dir.path() / "other" / "link.db";
  write_file(s.db, "");
  fs::create_symlink(s.db, link);
  auto first = s.start({"run", s.campaign.string(), "--db", link.string(), "--worker",
                        RHEO_FAKE_WORKER, "--kill-grace", "5"});
  ASSERT_TRUE(wait_for_running(s, 1)) << first->err();
  const auto pid = s.rows("SELECT pid FROM attempts WHERE ended_at IS NULL")[0][0].get<pid_t>();
  ASSERT_TRUE(alive(pid));

  std::string err;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(s.run({"run", s.campaign.string(), "--db", s.db.string(), "--worker", RHEO_FAKE_WORKER},
                  nullptr, &err, 20s),
            1);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 5s);
  EXPECT_TRUE(contains(err, "is in use by another `rheosweep run`")) << err;

  // A copy of the live database (with its WAL) has the same open attempt and job directory:
  // its `run` must not take the live worker for a leftover.
  const fs::path copy = s.dir.path() / "copy.db";
  fs::copy_file(s.db, copy);
  std::error_code ec;
  fs::copy_file(s.db.string() + "-wal", copy.string() + "-wal", ec);
  EXPECT_EQ(s.run({"run", s.campaign.string(), "--db", copy.string(), "--worker", RHEO_FAKE_WORKER},
                  nullptr, &err, 20s),
            1);
  EXPECT_TRUE(contains(err, "belongs to the running `rheosweep`")) << err;
  EXPECT_TRUE(alive(pid)) << "a live orchestrator's worker was killed";

  first->signal(SIGINT);
  EXPECT_EQ(first->wait(20s), 130) << first->err();
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts WHERE outcome = 'checkpointed'"), 1);
}

// --- 7. SIGHUP, full stdout ----------------------------------------------------------------

TEST(Hostile, SighupStopsLikeSigtermWithCheckpoints) {
  Sweep s;
  s.write_campaign({0.1, 0.2});
  s.env["RHEO_FAKE_MODE"] = "hang";
  auto run = s.start_run({"-j", "2"});
  ASSERT_TRUE(wait_for_running(s, 2)) << run->err();
  // Both workers have their signal handlers (they print their pid after installing them).
  const auto end = std::chrono::steady_clock::now() + 15s;
  auto ready = [&] {
    int n = 0;
    for (double mu : {0.1, 0.2})
      n += contains(read_file(s.job_dir_of_mu(mu) / "worker.stderr"), "fake worker pid");
    return n == 2;
  };
  while (!ready() && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(10ms);
  run->signal(SIGHUP);
  ASSERT_EQ(run->wait(20s), 129) << run->err();
  EXPECT_TRUE(contains(run->err(), "SIGHUP")) << run->err();
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts WHERE outcome = 'checkpointed'"), 2);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts WHERE ended_at IS NULL"), 0);
}

TEST(Hostile, WritesToAFullStdoutFail) {
  FinishedSweep s;
  for (const auto& args :
       std::vector<std::vector<std::string>>{{"export", "--db", s.db.string(), "--format", "csv"},
                                             {"query", "--db", s.db.string(), "SELECT * FROM runs"},
                                             {"status", "--db", s.db.string()}}) {
    std::vector<std::string> argv{RHEOSWEEP_EXE};
    argv.insert(argv.end(), args.begin(), args.end());
    Child child(argv, {}, "/dev/full", s.dir.path() / "full.err");
    EXPECT_EQ(child.wait(30s), 1) << args[0];
    EXPECT_TRUE(contains(child.err(), "stdout: write failed: No space left on device"))
        << child.err();
  }
}

// --- 8. a read-only archived database ----------------------------------------------------

/// Runs rheosweep ARGS with file permissions in force: as user nobody (65534) when this test
/// runs as root (root ignores permissions), else as this user. Returns the exit code.
int run_with_permissions(const std::vector<std::string>& args, std::string* out, std::string* err,
                         const fs::path& dir) {
  const fs::path out_file = dir / "perm.out", err_file = dir / "perm.err";
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int o = ::open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(o, 1);
    ::dup2(e, 2);
    if (::geteuid() == 0 &&
        (::setgroups(0, nullptr) != 0 || ::setgid(65534) != 0 || ::setuid(65534) != 0)) {
      ::_exit(126);
    }
    std::vector<std::string> argv{RHEOSWEEP_EXE};
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<char*> c_args;
    c_args.reserve(argv.size());
    for (auto& a : argv) c_args.push_back(a.data());
    c_args.push_back(nullptr);
    ::execv(c_args[0], c_args.data());
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  *out = read_file(out_file);
  *err = read_file(err_file);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

TEST(Hostile, ReadOnlyArchivedDatabaseCanBeReadByEveryReadingCommand) {
  FinishedSweep s;
  const auto before = s.results();
  const fs::path archive = s.dir.path() / "archive";
  fs::create_directories(archive);
  const fs::path db = archive / "sweep.db";
  fs::copy_file(s.db, db);  // closed cleanly: no -wal, no -shm
  ::chmod(s.dir.path().c_str(), 0755);
  ::chmod(db.c_str(), 0444);
  ::chmod(archive.c_str(), 0555);  // SQLite cannot create sweep.db-shm here
  std::string out, err;
  const fs::path logs = s.dir.path();
  EXPECT_EQ(run_with_permissions({"status", "--db", db.string()}, &out, &err, logs), 0) << err;
  EXPECT_TRUE(contains(out, "3 done")) << out;
  EXPECT_EQ(run_with_permissions({"query", "--db", db.string(), "SELECT count(*) AS n FROM runs"},
                                 &out, &err, logs),
            0)
      << err;
  EXPECT_TRUE(contains(out, "3")) << out;
  EXPECT_EQ(
      run_with_permissions({"export", "--db", db.string(), "--format", "json"}, &out, &err, logs),
      0)
      << err;
  EXPECT_TRUE(contains(out, "job_id")) << out;
  EXPECT_EQ(
      run_with_permissions({"plan", s.campaign.string(), "--db", db.string()}, &out, &err, logs), 0)
      << err;
  EXPECT_TRUE(contains(out, "3 finished")) << out;
  EXPECT_EQ(run_with_permissions({"fit", "--db", db.string()}, &out, &err, logs), 0) << err;
  EXPECT_FALSE(fs::exists(archive / "sweep.db-shm"));
  ::chmod(archive.c_str(), 0755);
  EXPECT_EQ(s.results(), before);
}

// --- 9, 10, 14, 17: campaign files ----------------------------------------------------------

TEST(Hostile, CampaignFilesThatAreNotCampaignsExitTwoWithWhereAndWhat) {
  Sweep s;
  const fs::path file = s.dir.path() / "c.json";
  struct Case {
    std::string text;
    std::string message;
  };
  const std::string nested = std::string(80000, '[') + std::string(80000, ']');
  const std::string long_name = "{\"name\": \"" + std::string(100000, 'a') + "\", \"seed\": 1}";
  const std::vector<Case> cases{
      {nested, "1:65: not valid JSON: nested deeper than 64 levels"},
      {"{\"name\": \"x\", \"seed\": [{\"a\": " + std::string(100, '[') + "}]}",
       "1:91: not valid JSON: nested deeper than 64"},
      {long_name, "/name: string of 100000 characters; expected at most 1024"},
      {"{\n  \"name\": \"x\",\n  \"seed\": 1e400\n}",
       "3:11: not valid JSON: number 1e400 is out "
       "of range"},
  };
  for (const auto& c : cases) {
    write_file(file, c.text);
    for (const char* command : {"validate", "plan"}) {
      std::string err;
      EXPECT_EQ(s.run({command, file.string()}, nullptr, &err), 2) << command << ": " << err;
      EXPECT_TRUE(contains(err, file.string() + ": " + c.message)) << err;
    }
  }
  // run refuses before creating anything.
  write_file(file, nested);
  std::string err;
  EXPECT_EQ(s.run({"run", file.string(), "--db", s.db.string(), "--worker", RHEO_FAKE_WORKER},
                  nullptr, &err),
            2)
      << err;
  EXPECT_FALSE(fs::exists(s.db));
}

TEST(Hostile, OnlyRegularCampaignFilesOfBoundedSizeAreRead) {
  Sweep s;
  const fs::path fifo = s.dir.path() / "fifo.json";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  const fs::path big = s.dir.path() / "big.json";
  {
    std::ofstream out(big);
    out << "{\"name\": \"x\", \"seed\": 1, \"pad\": \"" << std::string(17 << 20, ' ') << "\"}";
  }
  const std::vector<std::pair<std::string, std::string>> cases{
      {s.dir.path().string(), "is a directory; expected a campaign JSON file"},
      {fifo.string(), "is a FIFO; expected a campaign JSON file"},
      {"/dev/zero", "is a character device; expected a campaign JSON file"},
      {big.string(), "larger than 16 MiB"},
  };
  for (const auto& [file, message] : cases) {
    std::string err;
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_EQ(s.run({"validate", file}, nullptr, &err, 20s), 2) << file;
    EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s) << file;
    EXPECT_TRUE(contains(err, file + ": " + message)) << err;
  }
}

TEST(Hostile, SeedsUpToTwoToThe64MinusOneAreAccepted) {
  Sweep s;
  s.write_campaign({0.1});
  auto doc = nlohmann::json::parse(read_file(s.campaign));
  doc["seed"] = std::numeric_limits<std::uint64_t>::max();
  write_file(s.campaign, doc.dump());
  std::string out, err;
  EXPECT_EQ(s.run({"validate", s.campaign.string()}, &out, &err), 0) << err;
  doc["seed"] = 9223372036854775808ull;  // 2^63
  write_file(s.campaign, doc.dump());
  EXPECT_EQ(s.run({"validate", s.campaign.string()}, &out, &err), 0) << err;
}

TEST(Hostile, OutOfRangeRunOptionsExitTwo) {
  Sweep s;
  s.write_campaign({0.1});
  for (const auto& [option, value] :
       std::vector<std::pair<std::string, std::string>>{{"--kill-grace", "1e300"},
                                                        {"--retry-delay", "1e300"},
                                                        {"--kill-grace", "-1"},
                                                        {"--timeout", "0"},
                                                        {"--max-attempts", "100000"}}) {
    std::string err;
    EXPECT_EQ(s.run({"run", s.campaign.string(), "--db", s.db.string(), "--worker",
                     RHEO_FAKE_WORKER, option, value},
                    nullptr, &err),
              2)
        << option << " " << value << ": " << err;
    EXPECT_TRUE(contains(err, option)) << err;
  }
  EXPECT_FALSE(fs::exists(s.db));
}

// --- 9 (worker side): a nested result line, a nested leftover result.json --------------

TEST(Hostile, DeeplyNestedWorkerOutputAndLeftoverResultDoNotCrash) {
  Sweep s;
  s.write_campaign({0.1});
  const std::string nested = std::string(80000, '[') + std::string(80000, ']');
  const auto worker = scripted_worker(
      s.dir.path(),
      R"({"v":1,"event":"result","job_id":"@ID@","status":"done","steps":0,"converged":true,)"
      R"("series_file":"series.csv","stats":)" +
          nested + "}\n",
      "step,mu\n");
  std::string err;
  EXPECT_EQ(run_scripted(s, worker, &err), 1) << err;
  EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), 0);
  const fs::path job_dir = s.job_dir_of_mu(0.1);
  EXPECT_TRUE(contains(read_file(job_dir / "protocol-garbage.log"), "nested deeper than 64"));

  // The same document left as result.json of a job that runs again: ignored, recomputed.
  write_file(job_dir / "result.json", "{\"job_id\": \"x\", \"stats\": " + nested + "}");
  auto again = s.start_run();
  ASSERT_EQ(again->wait(60s), 0) << again->err();
  EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), 1);
}

// --- 6. results that are not results ---------------------------------------------------------

TEST(Hostile, ResultsThatAreNotResultsFailTheAttemptAndRecordNothing) {
  struct Case {
    std::string name, result, series, message;
  };
  const std::string stats_mu =
      R"("stats":{"mu":{"mean":0.1,"var":0.01,"err":0.001,"n":2,"n_eff":2,"plateau":true}})";
  const std::vector<Case> cases{
      {"no job_id",
       R"({"v":1,"event":"result","status":"done","steps":200,"converged":true,)"
       R"("series_file":"series.csv",)" +
           stats_mu + "}\n",
       good_series(), "/job_id: missing"},
      {"negative steps",
       R"({"v":1,"event":"result","job_id":"@ID@","status":"done","steps":-5,"converged":true,)"
       R"("series_file":"series.csv",)" +
           stats_mu + "}\n",
       good_series(), "/steps: expected a non-negative integer, found -5"},
      {"negative n",
       R"({"v":1,"event":"result","job_id":"@ID@","status":"done","steps":200,"converged":true,)"
       R"("series_file":"series.csv","stats":{"mu":{"mean":0.1,"var":0.01,"err":0.001,"n":-2}}})"
       "\n",
       good_series(), "/stats/mu/n: expected a non-negative integer, found -2"},
      {"negative variance",
       R"({"v":1,"event":"result","job_id":"@ID@","status":"done","steps":200,"converged":true,)"
       R"("series_file":"series.csv","stats":{"mu":{"mean":0.1,"var":-1,"err":0.001,"n":2}}})"
       "\n",
       good_series(), "/stats/mu/var: expected a finite non-negative number, found -1"},
      {"absurd mean",
       R"({"v":1,"event":"result","job_id":"@ID@","status":"done","steps":200,"converged":true,)"
       R"("series_file":"series.csv","stats":{"mu":{"mean":-1e300,"var":0.1,"err":0.001,"n":2}}})"
       "\n",
       good_series(), "/stats/mu/mean: expected a finite number of magnitude < 1e+100"},
      {"series cut at a line boundary", good_result(2000), good_series(400),
       "last sample at step 400 of 4 rows, expected the result's steps 2000"},
      {"series cut inside a line", good_result(200), "step,mu\n100,0.1\n20",
       "the last line is cut"},
      {"series outside the job directory",
       R"({"v":1,"event":"result","job_id":"@ID@","status":"done","steps":200,"converged":true,)"
       R"("series_file":"../../etc/passwd",)" +
           stats_mu + "}\n",
       good_series(), "/series_file: expected a path inside the job directory"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    Sweep s;
    s.write_campaign({0.1});
    const auto worker = scripted_worker(s.dir.path(), c.result, c.series);
    std::string err;
    EXPECT_EQ(run_scripted(s, worker, &err), 1) << err;
    EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), 0);
    EXPECT_EQ(s.scalar("SELECT count(*) FROM samples"), 0);
    EXPECT_EQ(s.rows("SELECT status FROM runs")[0][0], "failed");
    const std::string message = last_attempt_message(s);
    EXPECT_TRUE(contains(message, "invalid_result: invalid result: ")) << message;
    EXPECT_TRUE(contains(message, c.message)) << message;
    EXPECT_TRUE(fs::exists(s.job_dir_of_mu(0.1) / "result.json.rejected"));
  }
  // The scripted worker itself is fine when its result is.
  Sweep s;
  s.write_campaign({0.1});
  std::string err;
  EXPECT_EQ(run_scripted(s, scripted_worker(s.dir.path(), good_result(), good_series()), &err), 0)
      << err;
  EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), 1);
}

// --- 3. a finished result that was not recorded is kept and recorded later --------------

TEST(Hostile, AResultJsonThatWasNeverRecordedIsRecordedNotRecomputed) {
  Sweep s;
  s.write_campaign({0.1});
  s.env["RHEO_FAKE_MODE"] = "fail";
  ASSERT_EQ(s.start_run({"--max-attempts", "1"})->wait(60s), 1);
  const fs::path job_dir = s.job_dir_of_mu(0.1);
  const std::string id = s.rows("SELECT job_id FROM jobs")[0][0].get<std::string>();
  // As if a worker had finished and the store had failed to record it.
  std::string result = good_result();
  result.replace(result.find("@ID@"), 4, id);
  write_file(job_dir / "result.json", result);
  write_file(job_dir / "series.csv", good_series());
  auto again = s.start_run();
  ASSERT_EQ(again->wait(60s), 0) << again->err();
  EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), 1);
  EXPECT_EQ(s.scalar("SELECT steps FROM runs"), 200);
  EXPECT_FALSE(fs::exists(job_dir / "completions.log"));  // the fake worker never completed it
}

// --- 11, 12: worker output -------------------------------------------------------------------

TEST(Hostile, AChildThatKeepsStdoutOpenDoesNotHoldTheJob) {
  Sweep s;
  s.write_campaign({0.1});
  // The worker leaves a daemon behind (own session) that keeps the worker's stdout for 30 s.
  const auto worker =
      scripted_worker(s.dir.path(), good_result(), good_series(), "setsid sleep 30 &");
  const auto t0 = std::chrono::steady_clock::now();
  std::string err;
  EXPECT_EQ(run_scripted(s, worker, &err, 60s), 0) << err;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 15s);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), 1);
}

TEST(Hostile, AHugeLineIsCutAndTheGarbageLogIsBounded) {
  Sweep s;
  s.write_campaign({0.1});
  // 64 MiB on one line, then 20,000 short garbage lines, then the result.
  const auto worker = scripted_worker(
      s.dir.path(), good_result(), good_series(),
      "head -c 67108864 /dev/zero | tr '\\0' x; echo; i=0; while [ $i -lt 20000 ]; do echo "
      "\"garbage line $i with some padding to make it longer than a few bytes\"; i=$((i+1)); "
      "done");
  const auto t0 = std::chrono::steady_clock::now();
  std::string err;
  EXPECT_EQ(run_scripted(s, worker, &err, 120s), 0) << err;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 60s);
  const fs::path log = s.job_dir_of_mu(0.1) / "protocol-garbage.log";
  EXPECT_LT(fs::file_size(log), (1u << 20) + 16384);
  const std::string text = read_file(log);
  EXPECT_TRUE(contains(text, "[line of 67108864 bytes truncated]")) << text.substr(0, 300);
  EXPECT_TRUE(contains(text, "further lines that are not events are dropped"));
  EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), 1);
}

// --- 16. one unwritable job directory ----------------------------------------------------

TEST(Hostile, AnUnusableJobDirectoryFailsThatJobOnly) {
  Sweep s;
  s.write_campaign({0.1, 0.2, 0.3});
  s.env["RHEO_FAKE_MODE"] = "fail";
  ASSERT_EQ(s.start_run({"--max-attempts", "1"})->wait(60s), 1);
  // The job directory of mu_ext 0.2 is replaced by a file: it cannot be created or written.
  const fs::path broken = s.job_dir_of_mu(0.2);
  fs::remove_all(broken);
  write_file(broken, "not a directory\n");
  s.env["RHEO_FAKE_MODE"] = "succeed";
  std::string err;
  auto again = s.start_run({"-j", "2"});
  ASSERT_EQ(again->wait(60s), 1) << again->err();
  EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), 2);
  const auto r = s.rows("SELECT status, reason FROM runs WHERE abs(mu_ext - 0.2) < 1e-9");
  EXPECT_EQ(r[0][0], "failed");
  EXPECT_TRUE(contains(r[0][1].get<std::string>(), "job directory " + broken.string())) << r[0][1];
  EXPECT_EQ(read_file(broken), "not a directory\n");
}

TEST(Hostile, AResumeFromTheOlderCheckpointIsRecordedInTheAttempt) {
  Sweep s;
  ASSERT_NO_FATAL_FAILURE(stop_after_the_first_checkpoint(s));
  s.env["RHEO_FAKE_SECONDS"] = "0";
  s.env["RHEO_FAKE_MODE"] = "older-checkpoint";
  auto again = s.start_run();
  ASSERT_EQ(again->wait(60s), 0) << again->err();
  const auto attempts = s.rows("SELECT outcome, message FROM attempts ORDER BY attempt_id");
  ASSERT_EQ(attempts.size(), 2u);
  EXPECT_EQ(attempts[1][0], "result");
  const std::string message = attempts[1][1].get<std::string>();
  EXPECT_TRUE(contains(message,
                       "resumed from checkpoint.prev.json (the newest checkpoint was "
                       "unusable: "))
      << message;
  EXPECT_TRUE(contains(again->err(), "resumed from checkpoint.prev.json")) << again->err();
  expect_each_job_done_once(s, 1);
}

// --- 13. query / export bounds -------------------------------------------------------------

TEST(Hostile, EndlessQueriesStopAtTheRowCapOrTheTimeout) {
  FinishedSweep s;
  const std::string endless =
      "WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c) SELECT x FROM c";
  std::string out, err;
  auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(s.run({"query", "--db", s.db.string(), endless, "--max-rows", "1000"}, &out, &err), 1);
  EXPECT_TRUE(contains(err, "more than 1000 rows (--max-rows)")) << err;
  EXPECT_TRUE(out.empty()) << out.substr(0, 200);
  // The default cap holds too (a million rows), in bounded time.
  EXPECT_EQ(s.run({"query", "--db", s.db.string(), endless}, &out, &err), 1);
  EXPECT_TRUE(contains(err, "more than 1000000 rows")) << err;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 60s);
  // An aggregate over an endless CTE returns no row until it ends: the timeout stops it.
  t0 = std::chrono::steady_clock::now();
  // NOLINTNEXTLINE(bugprone-suspicious-missing-comma): the query is one literal on two lines
  EXPECT_EQ(s.run({"query", "--db", s.db.string(),
                   "WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c) "
                   "SELECT count(*) FROM c",
                   "--timeout", "1"},
                  &out, &err),
            1);
  EXPECT_TRUE(contains(err, "query stopped after 1 s (--timeout)")) << err;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 20s);
  EXPECT_EQ(
      s.run({"export", "--db", s.db.string(), "--format", "csv", "--max-rows", "2"}, &out, &err),
      1);
  EXPECT_TRUE(contains(err, "more than 2 rows")) << err;
  EXPECT_EQ(s.store()->integrity_check(), "ok");
}

TEST(Hostile, QueryAndExportStreamRowsAndAnIncompleteExportLeavesOutAsItWas) {
  FinishedSweep s;
  const std::string endless =
      "WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c) SELECT x FROM c";
  std::string out, err;
  // csv and json are streamed: the rows before the cap are out, and the message says so.
  EXPECT_EQ(s.run({"query", "--db", s.db.string(), endless, "--format", "csv", "--max-rows", "5"},
                  &out, &err),
            1);
  EXPECT_EQ(out, "x\n1\n2\n3\n4\n5\n");
  EXPECT_TRUE(contains(err, "more than 5 rows (--max-rows)")) << err;
  EXPECT_TRUE(contains(err, "the output stops after row 5 and is incomplete")) << err;
  // Without a row cap, an endless query prints rows until its timeout: streamed, not collected.
  EXPECT_EQ(s.run({"query", "--db", s.db.string(), endless, "--format", "json", "--max-rows", "0",
                   "--timeout", "1"},
                  &out, &err),
            1);
  EXPECT_TRUE(contains(err, "query stopped after 1 s (--timeout)")) << err;
  EXPECT_TRUE(contains(err, "the output stops after row")) << err;
  EXPECT_EQ(out.rfind("[\n {\n  \"x\": 1\n },\n {\n  \"x\": 2\n }", 0), 0u) << out.substr(0, 80);
  // An export cut by its bound leaves --out as it was, with no temporary file beside it.
  const fs::path target = s.dir.path() / "points.csv";
  write_file(target, "old content\n");
  EXPECT_EQ(s.run({"export", "--db", s.db.string(), "--format", "csv", "--out", target.string(),
                   "--max-rows", "1"},
                  &out, &err),
            1);
  EXPECT_TRUE(contains(err, "nothing was written to " + target.string())) << err;
  EXPECT_EQ(read_file(target), "old content\n");
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(s.dir.path())) {
    if (e.path().filename().string().rfind(".points.csv.", 0) == 0) ++entries;
  }
  EXPECT_EQ(entries, 0u);
  // The complete export is the same text whether streamed to a file or to stdout.
  ASSERT_EQ(s.run({"export", "--db", s.db.string(), "--format", "json", "--out", target.string()},
                  &out, &err),
            0)
      << err;
  std::string printed;
  ASSERT_EQ(s.run({"export", "--db", s.db.string(), "--format", "json"}, &printed, &err), 0) << err;
  EXPECT_EQ(read_file(target), printed);
  EXPECT_TRUE(nlohmann::json::parse(printed).is_array());
}

// --- 15. lazy job directories ------------------------------------------------------------

TEST(Hostile, AJobDirectoryIsWrittenWhenItsJobLaunchesNotBefore) {
  Sweep s;
  s.write_campaign({0.1, 0.2, 0.3});
  s.env["RHEO_FAKE_SECONDS"] = "30";
  auto run = s.start_run({"-j", "1"});
  s.wait_for("SELECT count(*) FROM attempts", 1, 20s);
  int with_job_file = 0;
  for (const double mu : {0.1, 0.2, 0.3})
    with_job_file += fs::exists(s.job_dir_of_mu(mu) / "JOB.json");
  // The running one, and the next one once it is prestarted (launched at its start gate);
  // the last one has none yet.
  EXPECT_GE(with_job_file, 1);
  EXPECT_LE(with_job_file, 2);
  run->signal(SIGTERM);
  EXPECT_EQ(run->wait(30s), 143) << run->err();
}

// --- 15. campaign size cap -----------------------------------------------------------------

TEST(Hostile, GridsAboveTheCapAreRefusedBeforeExpansion) {
  Sweep s;
  nlohmann::json P = nlohmann::json::array(), N = nlohmann::json::array();
  for (int i = 0; i < 1000; ++i) {
    P.push_back(1e-4 * (1 + i));
    N.push_back(300 + i);
  }
  nlohmann::json doc = {{"name", "huge"},
                        {"seed", 1},
                        {"realizations", 100},
                        {"grid", {{"P", P}, {"N", N}, {"mu_ext", {0.1}}}}};
  write_file(s.campaign, doc.dump());
  for (const char* command : {"validate", "plan"}) {
    std::string err;
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_EQ(s.run({command, s.campaign.string()}, nullptr, &err), 2) << err;
    EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s);
    EXPECT_TRUE(contains(err, "expands to 100000000 simulations")) << err;
    EXPECT_TRUE(contains(err, "at most 100000 per campaign")) << err;
  }
}

// --- 4. a moved sweep folder ---------------------------------------------------------------

TEST(Hostile, AMovedSweepFolderResumesFromItsCheckpointsAtTheNewPlace) {
  Sweep s;
  ASSERT_NO_FATAL_FAILURE(stop_after_the_first_checkpoint(s));
  const fs::path old_jobs = s.db.string() + ".jobs";
  const fs::path moved = s.dir.path() / "moved";
  fs::create_directories(moved);
  fs::rename(s.db, moved / "sweep.db");
  fs::rename(old_jobs, moved / "sweep.db.jobs");
  s.db = moved / "sweep.db";
  s.env["RHEO_FAKE_SECONDS"] = "0";
  auto again = s.start_run();
  ASSERT_EQ(again->wait(60s), 0) << again->err();
  EXPECT_FALSE(fs::exists(old_jobs)) << "the old path was re-created";
  const fs::path dir = s.job_dir_of_mu(0.1);
  EXPECT_EQ(dir.parent_path(), moved / "sweep.db.jobs");
  EXPECT_TRUE(contains(read_file(dir / "completions.log"), "resume=1"))
      << read_file(dir / "completions.log");
  expect_each_job_done_once(s, 1);
}

// --- 3. a database that fails mid-run: workers checkpoint, nothing is lost -----------------

TEST(Hostile, ADatabaseLockedPastTheBusyTimeoutStopsTheRunGracefully) {
  Sweep s;
  s.write_campaign({0.1, 0.2});
  s.env["RHEO_FAKE_MODES"] = R"({"0.1":"hang","0.2":"crash-once"})";
  auto run = s.start({"run", s.campaign.string(), "--db", s.db.string(), "--worker",
                      RHEO_FAKE_WORKER, "-j", "2", "--retry-delay", "1", "--kill-grace", "10"});
  // Once the crash is recorded, another client takes the write lock and keeps it: the retry's
  // begin_attempt waits the 10 s busy timeout and fails.
  s.wait_for("SELECT count(*) FROM attempts WHERE outcome = 'crashed'", 1, 15s);
  ASSERT_EQ(s.scalar("SELECT count(*) FROM attempts WHERE outcome = 'crashed'"), 1) << run->err();
  const auto hang_pid =
      s.rows("SELECT pid FROM attempts WHERE ended_at IS NULL AND pid > 0")[0][0].get<pid_t>();
  auto holder = Store::open(s.db, Store::Mode::read_write);
  ASSERT_EQ(sqlite3_exec(holder->handle(), "BEGIN IMMEDIATE", nullptr, nullptr, nullptr),
            SQLITE_OK);
  const auto rc = run->wait(60s);
  sqlite3_exec(holder->handle(), "ROLLBACK", nullptr, nullptr, nullptr);
  holder.reset();
  ASSERT_EQ(rc, 1) << run->err();
  EXPECT_TRUE(contains(run->err(), "stopped because the database failed")) << run->err();
  EXPECT_TRUE(contains(run->err(), "checkpoint and exit")) << run->err();
  EXPECT_FALSE(alive(hang_pid));
  // The worker stopped by itself after its checkpoint (SIGTERM), not by SIGKILL.
  EXPECT_TRUE(fs::exists(s.job_dir_of_mu(0.1) / "fake.state"));
  EXPECT_EQ(s.store()->integrity_check(), "ok");

  s.env.erase("RHEO_FAKE_MODES");
  auto again = s.start_run({"-j", "2"});
  ASSERT_EQ(again->wait(60s), 0) << again->err();
  expect_each_job_done_once(s, 2);
}

// --- 5. a corrupt checkpoint -----------------------------------------------------------------

TEST(Hostile, AnUnusableCheckpointFallsBackToAFreshStartRecordedInTheAttempt) {
  Sweep s;
  ASSERT_NO_FATAL_FAILURE(stop_after_the_first_checkpoint(s));
  // The worker finds its checkpoint unusable when resuming (kind "checkpoint").
  s.env["RHEO_FAKE_SECONDS"] = "0";
  s.env["RHEO_FAKE_MODE"] = "bad-checkpoint";
  auto again = s.start_run();
  ASSERT_EQ(again->wait(60s), 0) << again->err();
  const auto attempts = s.rows("SELECT outcome, message FROM attempts ORDER BY attempt_id");
  ASSERT_EQ(attempts.size(), 3u);
  EXPECT_EQ(attempts[1][0], "crashed");
  const std::string message = attempts[1][1].get<std::string>();
  EXPECT_TRUE(contains(message, "checkpoint error: ")) << message;
  EXPECT_TRUE(contains(message, "fake.state: unusable checkpoint")) << message;
  EXPECT_TRUE(contains(message, "the next attempt starts afresh")) << message;
  EXPECT_EQ(attempts[2][0], "result");
  EXPECT_TRUE(contains(read_file(s.job_dir_of_mu(0.1) / "completions.log"), "resume=0"));
  expect_each_job_done_once(s, 1);
}

// === Issue 17: hardening, second round ===================================================

namespace {

/// Runs SQL on the database directly (as a user with sqlite3 would); fails the test on error.
void tamper(const fs::path& db, const std::string& sql) {
  sqlite3* handle = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &handle), SQLITE_OK);
  char* error = nullptr;
  const int rc = sqlite3_exec(handle, sql.c_str(), nullptr, nullptr, &error);
  const std::string message = error ? error : "";
  sqlite3_free(error);
  sqlite3_close(handle);
  ASSERT_EQ(rc, SQLITE_OK) << message;
}

/// Rewrites job JOB_ID's stored series row by row with EDIT (through the Store: the blocks are
/// compressed).
void rewrite_series(const fs::path& db, const std::string& job_id,
                    const std::function<void(SeriesValues&)>& edit) {
  auto store = Store::open(db, Store::Mode::read_write);
  std::vector<SeriesValues> rows;
  store->scan_samples(job_id, 0, [&](const SeriesValues& row) { rows.push_back(row); });
  ASSERT_FALSE(rows.empty()) << job_id;
  for (SeriesValues& row : rows) edit(row);
  sqlite3_stmt* stmt = nullptr;
  ASSERT_EQ(
      sqlite3_prepare_v2(store->handle(), "SELECT mean_diameter FROM series_jobs WHERE job_id = ?",
                         -1, &stmt, nullptr),
      SQLITE_OK);
  sqlite3_bind_text(stmt, 1, job_id.c_str(), -1, SQLITE_TRANSIENT);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  const double mean_diameter = sqlite3_column_double(stmt, 0);
  sqlite3_finalize(stmt);
  store->store_series(job_id, rows, mean_diameter);
}

}  // namespace

// --- S1. no code runs from data: gnuplot scripts, HTML ----------------------------------

TEST(Hostile, APlotPrefixWithANewlineRunsNoCommand) {
  FinishedSweep s;
  const auto before = s.results();
  const fs::path pwned = s.dir.path() / "pwned";
  // The issue's reproduction: `plot --out $'p\n!touch pwned\n#'`, here with absolute paths.
  const std::string prefix = (s.dir.path() / "p").string() + "\n!touch " + pwned.string() + "\n#";
  std::string out, err;
  EXPECT_EQ(s.run({"plot", "--db", s.db.string(), "--out", prefix}, &out, &err), 2) << err;
  EXPECT_FALSE(fs::exists(pwned));
  EXPECT_TRUE(contains(err, "--out: contains a newline (\\n) at byte")) << err;
  EXPECT_TRUE(contains(err, "expected text without control characters")) << err;
  EXPECT_FALSE(contains(err, "\n!touch")) << "the message prints the newline raw: " << err;
  for (const auto& entry : fs::directory_iterator(s.dir.path()))
    EXPECT_FALSE(contains(entry.path().filename().string(), "!touch")) << entry.path();
  EXPECT_EQ(s.results(), before);
  // A prefix with quotes and backslashes is a file name like any other.
  const fs::path odd = s.dir.path() / "it's a \\ plot";
  EXPECT_EQ(s.run({"plot", "--db", s.db.string(), "--out", odd.string()}, &out, &err), 0) << err;
  EXPECT_TRUE(fs::exists(odd.string() + ".gp"));
  EXPECT_TRUE(contains(read_file(odd.string() + ".gp"), "('it'.\"'\".'s a \\ plot.dat')"));
  EXPECT_TRUE(fs::exists(odd.string() + ".png")) << out;
  EXPECT_FALSE(fs::exists(pwned));
}

TEST(Hostile, StringsFromACraftedDatabaseRunNothingInTheReport) {
  FinishedSweep s;
  const fs::path pwned = s.dir.path() / "pwned";
  // A job id that would end a gnuplot line and start a shell command, and markup.
  const std::string evil = "x'\n!touch " + pwned.string() + "\n#<script>";
  const std::string q = "'" + [&] {
    std::string t;
    for (char c : evil) t += c == '\'' ? std::string("''") : std::string(1, c);
    return t;
  }() + "'";
  ASSERT_NO_FATAL_FAILURE(tamper(s.db,
                                 "PRAGMA foreign_keys = OFF; "
                                 "UPDATE jobs SET job_id = " +
                                     q +
                                     " WHERE abs(mu_ext - 0.2) < 1e-9; "
                                     "UPDATE campaign_jobs SET job_id = " +
                                     q +
                                     " WHERE job_id NOT IN (SELECT job_id FROM jobs); "
                                     "UPDATE attempts SET job_id = " +
                                     q +
                                     " WHERE job_id NOT IN (SELECT job_id FROM jobs); "
                                     "UPDATE results SET job_id = " +
                                     q +
                                     " WHERE job_id NOT IN (SELECT job_id FROM jobs); "
                                     "UPDATE series_jobs SET job_id = " +
                                     q +
                                     " WHERE job_id NOT IN (SELECT job_id FROM jobs); "
                                     "UPDATE series_blocks SET job_id = " +
                                     q + " WHERE job_id NOT IN (SELECT job_id FROM jobs);"));
  ASSERT_EQ(s.scalar("SELECT count(*) FROM runs WHERE job_id LIKE 'x''%'"), 1);
  const fs::path report = s.dir.path() / "report";
  std::string out, err;
  EXPECT_EQ(s.run({"report", "--db", s.db.string(), "--out", report.string(), "--series", evil},
                  &out, &err),
            0)
      << err;
  EXPECT_FALSE(fs::exists(pwned));
  EXPECT_TRUE(contains(err, "is not a plain file name")) << err;
  for (const auto& entry : fs::recursive_directory_iterator(report)) {
    const std::string text = read_file(entry.path());
    if (entry.path().extension() == ".csv") {  // RFC 4180: the id is one quoted field
      if (contains(text, "!touch")) {
        EXPECT_TRUE(contains(text, "\"x'\n!touch")) << text;
      }
      continue;
    }
    EXPECT_FALSE(contains(text, "\n!touch")) << entry.path();
    EXPECT_FALSE(contains(entry.path().filename().string(), "touch")) << entry.path();
    if (entry.path().extension() == ".html") {
      EXPECT_FALSE(contains(text, "<script>"));
    }
  }
}

// --- S2. Slurm settings with a line break --------------------------------------------------

TEST(Hostile, ACampaignStringWithAControlCharacterFailsValidateAtItsPointer) {
  Sweep s;
  s.write_campaign({0.1});
  const auto base = nlohmann::json::parse(read_file(s.campaign));
  struct Case {
    std::string pointer, value;
  };
  const std::vector<Case> cases{
      {"/backend/slurm/partition", "short\necho pwned"},
      {"/backend/slurm/account", "a\rb"},
      {"/backend/slurm/qos", "q\x1b[31m"},
      {"/backend/slurm/extra_sbatch/0", "--exclusive\n#SBATCH --array=0-999"},
      {"/backend/slurm/submissions_dir", "/tmp/x\ny"},
  };
  for (const auto& c : cases) {
    auto doc = base;
    if (c.pointer.find("extra_sbatch") != std::string::npos) {
      doc["backend"]["slurm"]["extra_sbatch"] = {c.value};
    } else {
      doc[nlohmann::json::json_pointer(c.pointer)] = c.value;
    }
    write_file(s.campaign, doc.dump());
    for (const char* command : {"validate", "plan"}) {
      std::string err;
      EXPECT_EQ(s.run({command, s.campaign.string()}, nullptr, &err), 2) << c.pointer;
      EXPECT_TRUE(contains(err, s.campaign.string() + ": " + c.pointer + ": contains ")) << err;
      EXPECT_TRUE(contains(err, "expected text without control characters, found \"")) << err;
      EXPECT_FALSE(contains(err, "\x1b")) << "an escape sequence reached the terminal";
    }
    std::string err;
    EXPECT_EQ(
        s.run({"run", s.campaign.string(), "--db", s.db.string(), "--worker", RHEO_FAKE_WORKER},
              nullptr, &err),
        2)
        << err;
    EXPECT_FALSE(fs::exists(s.db));
  }
  // A description is free text: its line breaks are fine.
  auto doc = base;
  doc["description"] = "line one\nline two\ttabbed";
  write_file(s.campaign, doc.dump());
  std::string err;
  EXPECT_EQ(s.run({"validate", s.campaign.string()}, nullptr, &err), 0) << err;
}

// --- S4. a checkpoint that makes no progress is no progress --------------------------------

TEST(Hostile, AWorkerRepeatingTheSameCheckpointIsNotRelaunchedForever) {
  Sweep s;
  s.write_campaign({0.1});
  // Prints hello and the same checkpoint (step 100) every time, and exits 75.
  const fs::path worker = s.dir.path() / "same-checkpoint.sh";
  write_file(worker,
             "#!/bin/sh\n"
             "job=\"$2\"\n"
             "id=$(sed -n 's/^ *\"job_id\": *\"\\([^\"]*\\)\".*/\\1/p' \"$job\" | head -n 1)\n"
             "printf '{\"v\":1,\"event\":\"hello\",\"protocol\":1,\"worker\":\"script\","
             "\"lammps_version\":\"none\",\"job_id\":\"%s\"}\\n' \"$id\"\n"
             "printf '{\"v\":1,\"event\":\"checkpoint\",\"step\":100,\"file\":\"x.restart\","
             "\"reason\":\"signal\",\"series_rows\":1}\\n'\n"
             "exit 75\n");
  ::chmod(worker.c_str(), 0755);
  std::string err;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(s.run({"run", s.campaign.string(), "--db", s.db.string(), "--worker", worker.string(),
                   "--max-attempts", "1", "--retry-delay", "0.05"},
                  nullptr, &err, 30s),
            1)
      << err;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 20s);
  // The first checkpoint is progress (relaunched with --resume); its repeat is a failed
  // attempt, and --max-attempts 1 ends the job.
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts"), 2);
  EXPECT_EQ(s.rows("SELECT status FROM runs")[0][0], "failed");
  EXPECT_TRUE(contains(last_attempt_message(s), "no checkpoint past step 100")) << err;
  // The next run knows the step from the database: no progress from the first attempt on.
  EXPECT_EQ(s.run({"run", s.campaign.string(), "--db", s.db.string(), "--worker", worker.string(),
                   "--retry-delay", "0.05"},
                  nullptr, &err, 30s),
            1)
      << err;
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts"), 2 + 3);  // --max-attempts 3 (default)
  const auto delays = s.rows("SELECT started_at FROM attempts ORDER BY attempt_id");
  EXPECT_EQ(delays.size(), 5u);
}

// --- S5. two databases, one job tree --------------------------------------------------------

TEST(Hostile, ACopiedDatabaseDoesNotRunInTheJobTreeOfARunningOne) {
  Sweep s;
  s.write_campaign({0.1});
  s.env["RHEO_FAKE_MODE"] = "fail";
  ASSERT_EQ(s.start_run({"--max-attempts", "1"})->wait(60s), 1);  // job directories recorded
  const fs::path copy = s.dir.path() / "copy.db";
  fs::copy_file(s.db, copy);  // at rest: no open attempt, the same (absolute) job directories
  s.env["RHEO_FAKE_MODE"] = "hang";
  auto first = s.start({"run", s.campaign.string(), "--db", s.db.string(), "--worker",
                        RHEO_FAKE_WORKER, "--kill-grace", "5"});
  ASSERT_TRUE(wait_for_running(s, 1)) << first->err();
  const auto attempts_before = s.scalar("SELECT count(*) FROM attempts");

  std::string err;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(s.run({"run", s.campaign.string(), "--db", copy.string(), "--worker", RHEO_FAKE_WORKER},
                  nullptr, &err, 20s),
            1)
      << err;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s);
  EXPECT_TRUE(contains(err, "job directory tree " + (s.db.string() + ".jobs") +
                                " is in use by another `rheosweep run` (pid " +
                                std::to_string(first->pid()) + ", database " + s.db.string() + ")"))
      << err;
  // The copy started no worker; the original's attempt runs on.
  Sweep view;
  view.db = copy;
  EXPECT_EQ(view.scalar("SELECT count(*) FROM attempts"), attempts_before - 1);
  EXPECT_EQ(view.scalar("SELECT count(*) FROM attempts WHERE ended_at IS NULL"), 0);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts WHERE ended_at IS NULL"), 1);

  first->signal(SIGINT);
  EXPECT_EQ(first->wait(20s), 130) << first->err();
  // Once the original is done, the copy may run (a database restored from a backup).
  s.env["RHEO_FAKE_MODE"] = "succeed";
  EXPECT_EQ(s.run({"run", s.campaign.string(), "--db", copy.string(), "--worker", RHEO_FAKE_WORKER,
                   "--retry-delay", "0.05"},
                  nullptr, &err, 60s),
            0)
      << err;
}

// --- S3. a schema version this build does not know -----------------------------------------

TEST(Hostile, AnUnknownSchemaVersionIsRefusedAndTheFileLeftAsItIs) {
  FinishedSweep s;
  const int newer = Store::current_schema_version() + 1;
  for (const int version : {-1, -2, -2147483647, newer, 1 << 30}) {
    SCOPED_TRACE(version);
    const fs::path db = s.dir.path() / ("v" + std::to_string(version) + ".db");
    fs::copy_file(s.db, db, fs::copy_options::overwrite_existing);
    ASSERT_NO_FATAL_FAILURE(tamper(
        db, "PRAGMA journal_mode = DELETE; PRAGMA user_version = " + std::to_string(version)));
    const std::string bytes = read_file(db);
    const std::vector<std::vector<std::string>> commands{
        {"run", s.campaign.string(), "--db", db.string(), "--worker", RHEO_FAKE_WORKER},
        {"reanalyze", "--db", db.string()},
        {"fit", "--db", db.string()},
        {"status", "--db", db.string()},
        {"query", "--db", db.string(), "SELECT 1"},
        {"export", "--db", db.string(), "--format", "csv"},
        {"plan", s.campaign.string(), "--db", db.string()},
        {"report", "--db", db.string(), "--out", (s.dir.path() / "r").string()},
    };
    for (const auto& command : commands) {
      std::string err;
      EXPECT_EQ(s.run(command, nullptr, &err), 1) << command[0] << ": " << err;
      EXPECT_TRUE(contains(err, "schema version " + std::to_string(version))) << err;
      EXPECT_TRUE(contains(
          err, version < 0 ? "is not a rheosweep schema version" : "is newer than this rheosweep"))
          << err;
      EXPECT_TRUE(contains(err, "the file is left as it is")) << err;
      EXPECT_EQ(read_file(db), bytes) << command[0] << " changed the file";
      EXPECT_FALSE(fs::exists(db.string() + "-journal")) << command[0];
    }
  }
}

// --- 12. a --db that is not a file ---------------------------------------------------------

TEST(Hostile, ADatabasePathThatIsAFifoADirectoryOrADeviceFailsAtOnce) {
  Sweep s;
  s.write_campaign({0.1});
  const fs::path fifo = s.dir.path() / "fifo.db";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  const fs::path dir = s.dir.path() / "dir.db";
  fs::create_directories(dir);
  const std::vector<std::pair<fs::path, std::string>> cases{
      {fifo, "is a FIFO; expected a rheosweep database file"},
      {dir, "is a directory; expected a rheosweep database file"},
      {"/dev/null", "is a character device; expected a rheosweep database file"},
  };
  for (const auto& [db, message] : cases) {
    for (const auto& command : std::vector<std::vector<std::string>>{
             {"status", "--db", db.string()},
             {"query", "--db", db.string(), "SELECT 1"},
             {"export", "--db", db.string(), "--format", "csv"},
             {"plan", s.campaign.string(), "--db", db.string()},
             {"report", "--db", db.string(), "--out", (s.dir.path() / "r").string()},
             {"fit", "--db", db.string()},
             {"plot", "--db", db.string(), "--out", (s.dir.path() / "p").string()},
             {"reanalyze", "--db", db.string()},
             {"run", s.campaign.string(), "--db", db.string(), "--worker", RHEO_FAKE_WORKER}}) {
      std::string err;
      const auto t0 = std::chrono::steady_clock::now();
      EXPECT_EQ(s.run(command, nullptr, &err, 20s), 1) << command[0] << " " << db;
      EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s) << command[0];
      EXPECT_TRUE(contains(err, db.string() + ": " + message)) << command[0] << ": " << err;
    }
    EXPECT_FALSE(fs::exists(db.string() + "-journal")) << db;
    EXPECT_FALSE(fs::exists(db.string() + ".lock")) << db;
  }
  EXPECT_FALSE(fs::exists(s.dir.path() / "r"));
}

// --- 7. a symlinked lock file --------------------------------------------------------------

TEST(Hostile, ASymlinkedLockFileIsRefusedAndItsTargetLeftAsItIs) {
  Sweep s;
  s.write_campaign({0.1});
  const fs::path precious = s.dir.path() / "precious.txt";
  write_file(precious, "my thesis\n");
  fs::create_symlink(precious, s.db.string() + ".lock");
  std::string err;
  EXPECT_EQ(s.run({"run", s.campaign.string(), "--db", s.db.string(), "--worker", RHEO_FAKE_WORKER},
                  nullptr, &err),
            1)
      << err;
  EXPECT_TRUE(contains(err, s.db.string() + ".lock: is a symbolic link")) << err;
  EXPECT_EQ(read_file(precious), "my thesis\n");
}

// --- 9. every campaign number has a range --------------------------------------------------

TEST(Hostile, CampaignNumbersBeyondTheirDocumentedRangeFailValidate) {
  Sweep s;
  s.write_campaign({0.1});
  const auto base = nlohmann::json::parse(read_file(s.campaign));
  const std::vector<std::pair<std::string, nlohmann::json>> cases{
      {"/backend/local/job_timeout_s", 9.3e9},
      {"/backend/local/retry_backoff_s", 1e300},
      {"/mpi_ranks", 100000},
      {"/states/0/mpi_ranks", 5000},
      {"/backend/slurm/poll_interval_s", 1e300},
      {"/backend/slurm/pack_wait_s", 1e20},
      {"/backend/slurm/exit_file_grace_s", 1e300},
      {"/backend/slurm/max_array_size", std::int64_t{1000000000000000}},
      {"/backend/slurm/pack_max_seconds", std::int64_t{1000000000000000}},
  };
  for (const auto& [pointer, value] : cases) {
    auto doc = base;
    doc[nlohmann::json::json_pointer(pointer)] = value;
    write_file(s.campaign, doc.dump());
    std::string err;
    EXPECT_EQ(s.run({"validate", s.campaign.string()}, nullptr, &err), 2) << pointer;
    EXPECT_TRUE(contains(err, s.campaign.string() + ": " + pointer + ": must be <= ")) << err;
  }
  // The largest values of the ranges are accepted.
  auto doc = base;
  doc["backend"]["local"] = {{"job_timeout_s", 366 * 86400}, {"retry_backoff_s", 3600}};
  doc["mpi_ranks"] = 1024;
  write_file(s.campaign, doc.dump());
  std::string err;
  EXPECT_EQ(s.run({"validate", s.campaign.string()}, nullptr, &err), 0) << err;
}

// --- 10. bounded memory for a worker's non-protocol output ---------------------------------

TEST(Hostile, MillionsOfNonProtocolLinesKeepTheOrchestratorsMemoryBounded) {
  Sweep s;
  s.write_campaign({0.1});
  const auto worker = scripted_worker(s.dir.path(), good_result(), good_series(),
                                      "yes 'not a protocol line' | head -n 2000000");
  // Run rheosweep as a child of its own and read its peak resident memory (wait4).
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int o = ::open((s.dir.path() / "mem.out").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open((s.dir.path() / "mem.err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(o, 1);
    ::dup2(e, 2);
    std::vector<std::string> argv{
        RHEOSWEEP_EXE, "run",           s.campaign.string(), "--db", s.db.string(),
        "--worker",    worker.string(), "--max-attempts",    "1"};
    std::vector<char*> c_args;
    c_args.reserve(argv.size());
    for (auto& a : argv) c_args.push_back(a.data());
    c_args.push_back(nullptr);
    ::execv(c_args[0], c_args.data());
    ::_exit(127);
  }
  int status = 0;
  rusage usage{};
  ASSERT_EQ(::wait4(pid, &status, 0, &usage), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << read_file(s.dir.path() / "mem.err");
  EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), 1);
#if !defined(__SANITIZE_ADDRESS__)
  // Not under AddressSanitizer (scripts/test-sanitized.sh), whose shadow memory and quarantine
  // put the same run at about 740 MiB: the bound is checked by the normal build.
  EXPECT_LT(usage.ru_maxrss, 120 * 1024) << "peak resident memory in KiB";
#endif
}

// --- 11. a malformed series row is bad content, not a store failure ------------------------

TEST(Hostile, AMalformedSeriesRowIsAnInvalidResultOnce) {
  Sweep s;
  s.write_campaign({0.1});
  const auto worker =
      scripted_worker(s.dir.path(), good_result(), "step,mu\n100,0.1\n200,not-a-number\n");
  std::string err;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(run_scripted(s, worker, &err), 1) << err;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 20s);  // no retries of the recording
  EXPECT_FALSE(contains(err, "retrying")) << err;
  EXPECT_FALSE(contains(err, "the next run records it")) << err;
  const std::string message = last_attempt_message(s);
  EXPECT_TRUE(contains(message, "invalid_result: invalid result: /series_file: ")) << message;
  EXPECT_TRUE(contains(message, "series.csv:3: ")) << message;
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts"), 1);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), 0);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM samples"), 0);
  EXPECT_TRUE(fs::exists(s.job_dir_of_mu(0.1) / "result.json.rejected"));
  EXPECT_FALSE(fs::exists(s.job_dir_of_mu(0.1) / "result.json"));
}

// --- 6. report and plot outputs: no write through a symlink, no foreign file replaced -------

TEST(Hostile, ReportAndPlotReplaceOnlyTheirOwnFilesAndNeverTheDatabase) {
  FinishedSweep s;
  const auto before = s.results();
  const std::string db_bytes = read_file(s.db);
  std::string out, err;
  // A folder of the user's with a points.csv of their own: refused, untouched.
  const fs::path mine = s.dir.path() / "mine";
  fs::create_directories(mine);
  write_file(mine / "points.csv", "my own points\n");
  EXPECT_EQ(s.run({"report", "--db", s.db.string(), "--out", mine.string()}, &out, &err), 2) << err;
  EXPECT_TRUE(contains(err, "no `rheosweep report` wrote")) << err;
  EXPECT_EQ(read_file(mine / "points.csv"), "my own points\n");
  EXPECT_FALSE(fs::exists(mine / "index.html"));

  // A report folder (written by report) whose index.html became a symlink to a user's file:
  // the link is replaced, the file it points to is left as it is.
  const fs::path report = s.dir.path() / "report";
  ASSERT_EQ(s.run({"report", "--db", s.db.string(), "--out", report.string()}, &out, &err), 0)
      << err;
  const fs::path precious = s.dir.path() / "precious.txt";
  write_file(precious, "my thesis\n");
  for (const char* name : {"index.html", "points.csv", "mu_I.gp", "mu_I.svg"}) {
    fs::remove(report / name);
    fs::create_symlink(precious, report / name);
  }
  ASSERT_EQ(s.run({"report", "--db", s.db.string(), "--out", report.string()}, &out, &err), 0)
      << err;
  EXPECT_EQ(read_file(precious), "my thesis\n");
  EXPECT_FALSE(fs::is_symlink(report / "index.html"));
  EXPECT_TRUE(contains(read_file(report / "index.html"), "<!DOCTYPE html>"));

  // A database inside a report folder, named like one of its outputs: refused (exit 2).
  const fs::path inside = report / "points.csv";
  fs::remove(inside);
  fs::copy_file(s.db, inside);
  const std::string inside_bytes = read_file(inside);
  EXPECT_EQ(s.run({"report", "--db", inside.string(), "--out", report.string()}, &out, &err), 2)
      << err;
  EXPECT_TRUE(contains(err, "is the database")) << err;
  EXPECT_EQ(read_file(inside), inside_bytes);

  // plot: a prefix whose files are the user's, or the database itself.
  const fs::path prefix = s.dir.path() / "fig";
  write_file(prefix.string() + ".dat", "my data\n");
  EXPECT_EQ(s.run({"plot", "--db", s.db.string(), "--out", prefix.string()}, &out, &err), 2) << err;
  EXPECT_TRUE(contains(err, "was not written by `rheosweep plot`")) << err;
  EXPECT_EQ(read_file(prefix.string() + ".dat"), "my data\n");
  const fs::path gp_db = s.dir.path() / "q.gp";
  fs::copy_file(s.db, gp_db);
  const std::string gp_bytes = read_file(gp_db);
  EXPECT_EQ(
      s.run({"plot", "--db", gp_db.string(), "--out", (s.dir.path() / "q").string()}, &out, &err),
      2)
      << err;
  EXPECT_TRUE(contains(err, "is the database")) << err;
  EXPECT_EQ(read_file(gp_db), gp_bytes);
  // A plot replaces its own files, and through a symlink only the link.
  const fs::path fig2 = s.dir.path() / "fig2";
  ASSERT_EQ(s.run({"plot", "--db", s.db.string(), "--out", fig2.string()}, &out, &err), 0) << err;
  fs::remove(fig2.string() + ".dat");
  fs::create_symlink(precious, fig2.string() + ".dat");
  EXPECT_EQ(s.run({"plot", "--db", s.db.string(), "--out", fig2.string()}, &out, &err), 2) << err;
  EXPECT_EQ(read_file(precious), "my thesis\n");
  EXPECT_EQ(read_file(s.db), db_bytes);
  EXPECT_EQ(s.results(), before);
}

// --- minor: terminal escapes from a worker ---------------------------------------------------

TEST(Hostile, EscapeSequencesFromAWorkerReachNoTerminal) {
  Sweep s;
  s.write_campaign({0.1});
  const auto worker = scripted_worker(
      s.dir.path(),
      R"({"v":1,"event":"error","kind":"numeric","message":"\u001b[2J\u001b]0;pwned\u0007boom\r"})"
      "\n",
      "step,mu\n");
  std::string err, out;
  EXPECT_EQ(run_scripted(s, worker, &err), 1) << err;
  EXPECT_TRUE(contains(err, "\\x1b[2J")) << err;
  EXPECT_FALSE(contains(err, "\x1b[2J")) << err;
  EXPECT_FALSE(contains(err, "\x07")) << err;
  EXPECT_EQ(s.run({"status", "--db", s.db.string()}, &out, &err), 0) << err;
  EXPECT_TRUE(contains(out, "\\x1b[2J")) << out;
  EXPECT_FALSE(contains(out, "\x1b")) << out;
  EXPECT_EQ(s.run({"query", "--db", s.db.string(), "SELECT reason FROM runs"}, &out, &err), 0);
  EXPECT_FALSE(contains(out, "\x1b")) << out;
}

// --- minor: checkpoint steps out of range ----------------------------------------------------

TEST(Hostile, ACheckpointStepOutOfRangeIsNotStoredAsInt64Min) {
  Sweep s;
  s.write_campaign({0.1});
  std::string prelude;
  for (const char* step : {"1e30", "18446744073709551615", "-5", "\"x\""})
    prelude += std::string("printf '{\"v\":1,\"event\":\"checkpoint\",\"step\":") + step +
               ",\"file\":\"x.restart\",\"reason\":\"interval\",\"series_rows\":1}\\n'\n";
  const auto worker = scripted_worker(s.dir.path(), good_result(), good_series(), prelude);
  std::string err;
  EXPECT_EQ(run_scripted(s, worker, &err), 0) << err;
  EXPECT_EQ(s.scalar("SELECT count(*) FROM jobs WHERE last_checkpoint_step IS NOT NULL"), 0);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts WHERE last_checkpoint_step IS NOT NULL"), 0);
  EXPECT_TRUE(contains(err, "checkpoint event without a step")) << err;
  EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), 1);
}

// --- minor: ulimit -f, a report that stops midway -----------------------------------------

TEST(Hostile, AFileSizeLimitIsAMessageNotASignal) {
  FinishedSweep s;
  const fs::path out = s.dir.path() / "big.csv";
  const pid_t pid = ::fork();
  if (pid == 0) {
    const rlimit limit{200, 200};  // bytes: less than the export
    ::setrlimit(RLIMIT_FSIZE, &limit);
    const int e = ::open((s.dir.path() / "fsize.err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(e, 2);
    std::vector<std::string> argv{RHEOSWEEP_EXE, "export", "--db",  s.db.string(),
                                  "--format",    "csv",    "--out", out.string()};
    std::vector<char*> c_args;
    c_args.reserve(argv.size());
    for (auto& a : argv) c_args.push_back(a.data());
    c_args.push_back(nullptr);
    ::execv(c_args[0], c_args.data());
    ::_exit(127);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  const std::string err = read_file(s.dir.path() / "fsize.err");
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), 1) << err;
  EXPECT_TRUE(contains(err, out.string() + ": write failed: File too large")) << err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Hostile, AReportThatStopsMidwayIsMarkedIncomplete) {
  FinishedSweep s;
  const fs::path report = s.dir.path() / "report";
  std::string out, err;
  ASSERT_EQ(s.run({"report", "--db", s.db.string(), "--out", report.string()}, &out, &err), 0)
      << err;
  // The next report cannot write one of its files: it stops with an error midway.
  fs::remove(report / "mu_I.dat");
  fs::create_directories(report / "mu_I.dat");
  EXPECT_EQ(s.run({"report", "--db", s.db.string(), "--out", report.string()}, &out, &err), 1)
      << err;
  EXPECT_TRUE(contains(err, "mu_I.dat: exists and is not a regular file")) << err;
  EXPECT_TRUE(contains(read_file(report / "index.html"), "This report is incomplete")) << out;
}

// --- minor: a database path too long for its companions -----------------------------------

TEST(Hostile, ADatabasePathTooLongForItsJobDirectoriesIsRefusedBeforeAnythingIsCreated) {
  Sweep s;
  s.write_campaign({0.1});
  fs::path dir = s.dir.path();
  while (dir.string().size() < 3850) dir /= std::string(98, 'd');
  fs::create_directories(dir);
  // 4050 characters: below PATH_MAX, but DB.jobs/<job id>/checkpoint.prev.json is not.
  const fs::path db = dir / (std::string(4050 - dir.string().size() - 4, 'x') + ".db");
  ASSERT_EQ(db.string().size(), 4050u);
  std::string err;
  EXPECT_EQ(s.run({"run", s.campaign.string(), "--db", db.string(), "--worker", RHEO_FAKE_WORKER},
                  nullptr, &err),
            1)
      << err;
  EXPECT_TRUE(contains(err, "a database path of " + std::to_string(db.string().size()) +
                                " characters; expected at most"))
      << err;
  EXPECT_TRUE(fs::is_empty(dir)) << "a file was left behind";
}

// --- minor: one job's bad series does not stop reanalyze ----------------------------------

TEST(Hostile, ABadCellLengthInOneJobsSeriesFlagsThatJobAndReanalyzesTheRest) {
  FinishedSweep s;
  const std::string bad =
      s.rows("SELECT job_id FROM jobs ORDER BY job_id")[0][0].get<std::string>();
  rewrite_series(s.db, bad, [](SeriesValues& row) { row[series_index("lx")] = 0; });
  std::string out, err;
  EXPECT_EQ(s.run({"reanalyze", "--db", s.db.string()}, &out, &err), 1) << err;
  EXPECT_TRUE(contains(out, "reanalyzed 2 results")) << out;
  EXPECT_TRUE(contains(err, "1 job could not be reanalyzed and keep their stored results")) << err;
  EXPECT_TRUE(contains(err, "  " + bad + ": ")) << err;
  EXPECT_TRUE(contains(err, "cell lengths must be > 0")) << err;
  EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), 3);
  EXPECT_EQ(s.store()->integrity_check(), "ok");
}

// --- minor: points with I <= 0 --------------------------------------------------------------

TEST(Hostile, PointsWithINotPositiveAreLeftOutOfTheFiguresNotFatal) {
  FinishedSweep s;
  const std::string id = s.rows("SELECT job_id FROM jobs ORDER BY job_id")[0][0].get<std::string>();
  ASSERT_NO_FATAL_FAILURE(
      tamper(s.db, "UPDATE results SET \"I\" = 0, \"I_paper\" = -1 WHERE job_id = '" + id + "'"));
  // A box that does not move: I = 0 in every sample after the first.
  rewrite_series(s.db, id, [](SeriesValues& row) {
    for (const char* tilt : {"xy", "xz", "yz"}) row[series_index(tilt)] = 0;
  });
  const fs::path report = s.dir.path() / "report";
  std::string out, err;
  EXPECT_EQ(s.run({"report", "--db", s.db.string(), "--out", report.string(), "--series", id}, &out,
                  &err),
            0)
      << err;
  EXPECT_TRUE(contains(err, "1 point with I <= 0 (or not a number) are left out")) << err;
  const std::string index = read_file(report / "index.html");
  EXPECT_TRUE(contains(index, "<img src=\"mu_I.svg\"")) << index.substr(0, 300);
  EXPECT_TRUE(contains(index, "<img src=\"series_" + id + ".svg\""));
  EXPECT_TRUE(fs::exists(report / ("series_" + id + ".svg")));
}

// --- 8. what the database says about a job is checked against its identity ----------------

TEST(Hostile, AnEditedSpecOrJobDirectoryInTheDatabaseIsNotRun) {
  Sweep s;
  s.write_campaign({0.1, 0.2, 0.3});
  s.env["RHEO_FAKE_MODE"] = "fail";
  ASSERT_EQ(s.start_run({"--max-attempts", "1"})->wait(60s), 1);
  const auto ids = s.rows("SELECT job_id FROM jobs ORDER BY job_id");
  const std::string a = ids[0][0].get<std::string>(), b = ids[1][0].get<std::string>();
  // An existing directory of the user's (a missing one would be taken for a moved sweep).
  const fs::path elsewhere = s.dir.path() / "elsewhere";
  fs::create_directories(elsewhere / b);
  write_file(elsewhere / b / "mine.txt", "mine\n");
  ASSERT_NO_FATAL_FAILURE(
      tamper(s.db, "UPDATE jobs SET spec = json_set(spec, '$.N', 777777777) WHERE job_id = '" + a +
                       "'; UPDATE jobs SET job_dir = '" + (elsewhere / b).string() +
                       "' WHERE job_id = '" + b + "'"));
  s.env["RHEO_FAKE_MODE"] = "succeed";
  std::string err;
  EXPECT_EQ(s.run({"run", s.campaign.string(), "--db", s.db.string(), "--worker", RHEO_FAKE_WORKER,
                   "--retry-delay", "0.05"},
                  nullptr, &err),
            1)
      << err;
  const auto reason = [&](const std::string& id) {
    return s.rows("SELECT reason FROM runs WHERE job_id = '" + id + "'")[0][0].get<std::string>();
  };
  EXPECT_TRUE(
      contains(reason(a), "the stored spec of job " + a + " is not that job's (N=777777777"))
      << reason(a);
  EXPECT_TRUE(contains(reason(b), "is not <tree>.jobs/<job id> (the database was edited)"))
      << reason(b);
  EXPECT_FALSE(fs::exists(elsewhere / b / "JOB.json"));
  EXPECT_EQ(read_file(elsewhere / b / "mine.txt"), "mine\n");
  EXPECT_FALSE(
      contains(read_file(s.job_dir_of_mu(0.1).parent_path() / a / "JOB.json"), "777777777"));
  EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), 1);  // the third job ran
}

// --- 13. a campaign whose jobs a later campaign shares -------------------------------------

TEST(Hostile, ACampaignWhoseJobsALaterOneSharesKeepsThemInItsReport) {
  Sweep s;
  s.write_campaign({0.1, 0.2}, 1, "first");
  ASSERT_EQ(s.start_run()->wait(60s), 0);
  s.write_campaign({0.1, 0.2}, 1, "second");  // the same jobs under another name
  ASSERT_EQ(s.start_run()->wait(60s), 0);
  ASSERT_EQ(s.scalar("SELECT count(*) FROM jobs"), 2);
  const fs::path report = s.dir.path() / "report";
  std::string out, err;
  EXPECT_EQ(
      s.run({"report", "--db", s.db.string(), "--out", report.string(), "--campaign", "first"},
            &out, &err),
      0)
      << err;
  EXPECT_TRUE(contains(read_file(report / "index.html"), "2 jobs: 2 done")) << out;
  const std::string jobs = read_file(report / "jobs.csv");
  EXPECT_EQ(std::count(jobs.begin(), jobs.end(), '\n'), 3) << jobs;  // header + 2 jobs
}

// --- minor: progress counters at the end ---------------------------------------------------

TEST(Hostile, TheLastProgressLineCountsNoJobAsRunning) {
  Sweep s;
  s.write_campaign({0.1, 0.2, 0.3});
  auto run = s.start_run({"-j", "1"});
  ASSERT_EQ(run->wait(60s), 0) << run->err();
  const std::string err = run->err();
  EXPECT_TRUE(contains(err, "[done 3 | running 0 | failed 0 | left 0 | ETA 0s]")) << err;
}

TEST(Hostile, AReportFolderOfAnEarlierVersionIsStillReplacedByTheReport) {
  FinishedSweep s;
  const fs::path old = s.dir.path() / "old-report";
  fs::create_directories(old);
  // What a report wrote before the .rheosweep-report marker existed.
  write_file(old / "index.html",
             "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
             "<title>rheosweep report: test</title>\n");
  write_file(old / "points.csv", "P,N\n");
  std::string out, err;
  EXPECT_EQ(s.run({"report", "--db", s.db.string(), "--out", old.string()}, &out, &err), 0) << err;
  EXPECT_TRUE(fs::exists(old / ".rheosweep-report"));
  EXPECT_TRUE(contains(read_file(old / "points.csv"), "mu_ext"));
}

// --- issue 19: retiring a recorded job's files removes only its own -------------------------

TEST(Hostile, RetiringARecordedJobRemovesOnlyFilesOfItsOwnDirectory) {
  TempDir tmp;
  const fs::path job = tmp.path() / "job";
  const fs::path outside = tmp.path() / "precious";
  fs::create_directories(job);
  std::ofstream(outside) << "keep";
  std::ofstream(job / "series.csv") << "step\n1\n";
  std::ofstream(job / "log.lammps") << std::string(100000, 'x');
  std::ofstream(job / "checkpoint.json") << R"({"restart_file": "c-2.restart"})";
  std::ofstream(job / "c-2.restart") << "new";
  std::ofstream(job / "c-1.restart") << "old";
  std::ofstream(job / "checkpoint.prev.json")
      << R"({"restart_file": "c-1.restart", "half_step_file": "../precious"})";
  // A result naming a path outside its directory as its series removes nothing of it.
  rheo::retire_recorded_series(job, "../precious");
  EXPECT_TRUE(fs::exists(outside));
  EXPECT_TRUE(fs::exists(job / "series.csv"));
  rheo::retire_recorded_series(job, "series.csv");
  EXPECT_FALSE(fs::exists(job / "series.csv"));
  EXPECT_FALSE(fs::exists(job / "log.lammps"));
  EXPECT_TRUE(fs::exists(job / "log.lammps.zst"));
  EXPECT_LT(fs::file_size(job / "log.lammps.zst"), 1000u);
  EXPECT_TRUE(fs::exists(job / "c-2.restart"));
  EXPECT_FALSE(fs::exists(job / "c-1.restart"));
  EXPECT_FALSE(fs::exists(job / "checkpoint.prev.json"));
  EXPECT_TRUE(fs::exists(outside)) << "a checkpoint file name outside the directory was removed";
}
