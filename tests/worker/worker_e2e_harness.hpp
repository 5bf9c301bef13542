#pragma once
// The real rheosweep-worker run on a job directory of its own, for the end-to-end tests: a Job
// writes JOB.json, runs the worker (or another command) with its stdout decoded as protocol
// events (each checked against the event schema) while it runs, and removes the directory
// unless the test failed.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "rheo/json_schema.hpp"
#include "rheo/protocol.hpp"
#include "rheo/worker/series_file.hpp"

namespace rheo::worker::e2e {

namespace fs = std::filesystem;
using nlohmann::json;

inline std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

inline const std::string& event_schema() {
  static const std::string text = read_text(RHEO_EVENT_SCHEMA);
  return text;
}

struct Outcome {
  int exit_code = -1;
  std::vector<json> events;  ///< every stdout line, decoded (a non-protocol line fails the test)
  std::string stderr_text;
};

class Job {
 public:
  explicit Job(const std::string& name) {
    dir_ =
        fs::temp_directory_path() / ("rheo_worker_e2e_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  ~Job() {
    if (!::testing::Test::HasFailure()) fs::remove_all(dir_);
  }
  const fs::path& dir() const { return dir_; }
  fs::path file(const char* name) const { return dir_ / name; }

  void write_spec(const json& spec) { std::ofstream(dir_ / "JOB.json") << spec.dump(1) << "\n"; }

  /// Runs COMMAND (argv) with stdout/stderr to files; when ON_LINE is set it is called with each
  /// stdout line as it appears and may send a signal to the child.
  Outcome run(const std::vector<std::string>& argv, const std::vector<std::string>& env = {},
              const std::function<void(const json&, pid_t)>& on_event = {}) {
    ++runs_;
    const fs::path out = dir_ / ("stdout" + std::to_string(runs_) + ".txt");
    const fs::path err = dir_ / ("stderr" + std::to_string(runs_) + ".txt");
    const pid_t pid = ::fork();
    if (pid == 0) {
      std::FILE* o = std::freopen(out.c_str(), "w", stdout);
      std::FILE* e = std::freopen(err.c_str(), "w", stderr);
      if (o == nullptr || e == nullptr) std::_Exit(127);
      for (const auto& kv : env) ::putenv(const_cast<char*>(kv.c_str()));
      std::vector<char*> args;
      args.reserve(argv.size());
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      std::_Exit(127);
    }
    Outcome outcome;
    std::size_t consumed = 0;
    int status = 0;
    auto drain = [&](bool final_pass) {
      const std::string text = read_text(out);
      while (true) {
        const auto nl = text.find('\n', consumed);
        if (nl == std::string::npos) break;
        const std::string line = text.substr(consumed, nl - consumed);
        consumed = nl + 1;
        const DecodedLine decoded = decode_event_line(line);
        EXPECT_TRUE(decoded.event.has_value())
            << "not a protocol line: " << line << " (" << decoded.error << ")";
        if (!decoded.event) continue;
        for (const auto& issue : validate_against_schema(decoded.event->body, event_schema())) {
          ADD_FAILURE() << "event violates schemas/worker-event.schema.json at " << issue.pointer
                        << ": " << issue.message << "\n"
                        << line;
        }
        outcome.events.push_back(decoded.event->body);
        if (on_event && !final_pass) on_event(decoded.event->body, pid);
      }
    };
    while (true) {
      const pid_t done = ::waitpid(pid, &status, WNOHANG);
      drain(done == pid);
      if (done == pid) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    outcome.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    outcome.stderr_text = read_text(err);
    return outcome;
  }

  Outcome run_worker(bool resume = false, const std::vector<std::string>& env = {},
                     const std::function<void(const json&, pid_t)>& on_event = {}) {
    std::vector<std::string> argv{RHEO_WORKER_EXE, "--job", (dir_ / "JOB.json").string()};
    if (resume) argv.emplace_back("--resume");
    return run(argv, env, on_event);
  }

 private:
  fs::path dir_;
  int runs_ = 0;
};

inline json base_spec(const fs::path& dir, std::int64_t N, double P, double mu_ext) {
  return {{"schema", "rheosweep.job/1"},
          {"job_id", "e2e"},
          {"N", N},
          {"P", P},
          {"mu_ext", mu_ext},
          {"seed", 11},
          {"job_dir", dir.string()},
          {"run",
           {{"sample_interval", 100},
            {"min_steps", 10000},
            {"max_steps", 12000},
            {"checkpoint_interval", 0},
            {"progress_interval_s", 0.0}}}};
}

inline std::vector<const json*> of_type(const Outcome& o, const char* type) {
  std::vector<const json*> out;
  for (const auto& e : o.events) {
    if (e.at("event") == type) out.push_back(&e);
  }
  return out;
}

inline std::vector<double> column(const fs::path& series, const char* name) {
  std::vector<double> out;
  const std::size_t c = series_column(name);
  scan_series(series, 0, [&](std::int64_t, const SeriesRow& row) { out.push_back(row[c]); });
  return out;
}

}  // namespace rheo::worker::e2e
