#pragma once
// Helpers for tests that run the real `rheosweep` executable with the fake worker.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "rheo/store.hpp"
#include "support/file_text.hpp"
#include "support/temp_dir.hpp"

namespace rheo::testing {

namespace fs = std::filesystem;

using test::read_file;
using test::TempDir;
using test::write_file;

/// A child process running ARGV with extra environment, stdout/stderr to files.
class Child {
 public:
  Child(const std::vector<std::string>& argv, const std::map<std::string, std::string>& env,
        const fs::path& out, const fs::path& err)
      : out_(out), err_(err) {
    pid_ = ::fork();
    if (pid_ == 0) {
      for (const auto& [k, v] : env) ::setenv(k.c_str(), v.c_str(), 1);
      const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(o, 1);
      ::dup2(e, 2);
      std::vector<char*> args;
      args.reserve(argv.size());
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
  }
  ~Child() {
    if (pid_ > 0 && !status_) {
      ::kill(pid_, SIGKILL);
      wait(std::chrono::seconds(10));
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  pid_t pid() const { return pid_; }
  void signal(int sig) const { ::kill(pid_, sig); }

  /// Exit code, 128 + signal if killed, or nullopt if still running after LIMIT.
  std::optional<int> wait(std::chrono::milliseconds limit) {
    if (status_) return status_;
    const auto end = std::chrono::steady_clock::now() + limit;
    for (;;) {
      int st = 0;
      const pid_t r = ::waitpid(pid_, &st, WNOHANG);
      if (r == pid_) {
        status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
        return status_;
      }
      if (std::chrono::steady_clock::now() >= end) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  std::string out() const { return read_file(out_); }
  std::string err() const { return read_file(err_); }

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
  fs::path out_, err_;
};

/// A campaign directory with the database and a way to run `rheosweep` on it.
struct Sweep {
  TempDir dir;
  fs::path campaign = dir.path() / "campaign.json";
  fs::path db = dir.path() / "sweep.db";
  std::map<std::string, std::string> env;
  int calls = 0;

  /// One state P=1e-4 N=300 with MU_EXT values, REALIZATIONS each.
  void write_campaign(const std::vector<double>& mu_ext, int realizations = 1,
                      const std::string& name = "test") {
    nlohmann::json doc = {{"name", name},
                          {"seed", 11},
                          {"realizations", realizations},
                          {"run", {{"min_steps", 1000}, {"max_steps", 2000}}},
                          {"states", {{{"P", 1e-4}, {"N", 300}, {"mu_ext", mu_ext}}}}};
    std::ofstream(campaign) << doc.dump(2);
  }

  std::unique_ptr<Child> start(std::vector<std::string> args) {
    std::vector<std::string> argv{RHEOSWEEP_EXE};
    argv.insert(argv.end(), args.begin(), args.end());
    ++calls;
    const std::string tag = std::to_string(calls);
    return std::make_unique<Child>(argv, env, dir.path() / ("out" + tag + ".txt"),
                                   dir.path() / ("err" + tag + ".txt"));
  }
  std::unique_ptr<Child> start_run(std::vector<std::string> extra = {}) {
    std::vector<std::string> args{"run",      campaign.string(), "--db",          db.string(),
                                  "--worker", RHEO_FAKE_WORKER,  "--retry-delay", "0.05"};
    args.insert(args.end(), extra.begin(), extra.end());
    return start(args);
  }
  /// Runs to the end (at most LIMIT) and returns the exit code.
  int run(std::vector<std::string> args, std::string* out = nullptr, std::string* err = nullptr,
          std::chrono::seconds limit = std::chrono::seconds(60)) {
    auto child = start(std::move(args));
    auto rc = child->wait(limit);
    if (out) *out = child->out();
    if (err) *err = child->err();
    return rc ? *rc : -1;
  }

  std::unique_ptr<Store> store() const { return Store::open(db, Store::Mode::read_only); }

  /// Rows of SQL on the database (read-only), cells as JSON.
  std::vector<std::vector<nlohmann::json>> rows(const std::string& sql) const {
    return store()->query(sql).rows;
  }
  std::int64_t scalar(const std::string& sql) const {
    auto r = rows(sql);
    return r.empty() ? -1 : r[0][0].get<std::int64_t>();
  }
  /// scalar(), or -1 while the database does not exist or has no schema yet.
  /// Polls SQL (a count) every 20 ms until it reaches AT_LEAST or LIMIT passes; returns whether
  /// it did.
  bool wait_for(const std::string& sql, std::int64_t at_least,
                std::chrono::milliseconds limit) const {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (poll_scalar(sql) < at_least) {
      if (std::chrono::steady_clock::now() >= end) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
  }
  std::int64_t poll_scalar(const std::string& sql) const {
    if (!fs::exists(db)) return -1;
    try {
      return scalar(sql);
    } catch (const StoreError&) {
      return -1;
    }
  }
  fs::path job_dir_of_mu(double mu) const {
    auto r = rows("SELECT job_dir FROM jobs WHERE abs(mu_ext - " + std::to_string(mu) +
                  ") < 1e-9 LIMIT 1");
    return r.empty() ? fs::path() : fs::path(r[0][0].get<std::string>());
  }
};

/// The end state every sweep of fake jobs must reach, however often it was interrupted: JOBS
/// jobs, one result each, all done, no attempt left open, the database intact, and each job's
/// 20 fake samples exactly once (a resumed series adds no duplicate).
inline void expect_each_job_done_once(const Sweep& s, std::int64_t jobs) {
  EXPECT_EQ(s.scalar("SELECT count(*) FROM jobs"), jobs);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), jobs);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM (SELECT job_id FROM results GROUP BY job_id "
                     "HAVING count(*) > 1)"),
            0);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM runs WHERE status <> 'done'"), 0);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts WHERE ended_at IS NULL"), 0);
  EXPECT_EQ(s.store()->integrity_check(), "ok");
  EXPECT_EQ(s.scalar("SELECT count(*) FROM samples"), 20 * jobs);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM (SELECT job_id, step FROM samples GROUP BY job_id, "
                     "step HAVING count(*) > 1)"),
            0);
}

}  // namespace rheo::testing
