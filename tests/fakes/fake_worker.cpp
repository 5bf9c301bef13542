// rheosweep-fake-worker: a test double of rheosweep-worker. It speaks the real protocol
// (rheo/protocol.hpp), reads the real JOB.json, writes series.csv / result.json like the real
// worker, and behaves as told, so the orchestrator can be tested without LAMMPS.
//
// Usage: rheosweep-fake-worker --job <job_dir>/JOB.json [--resume] [--start-gate FD]
//
// --start-gate FD: as the real worker (docs/worker-protocol.md): reads JOB.json and its mode,
// then waits for one byte on FD; end of file: exit 76, nothing written or printed. Its run time
// and wall_s count from the gate's opening.
//
// What it does (first match wins):
//   <job_dir>/fake.json   {"mode": "...", "seconds": S}
//   RHEO_FAKE_MODES       JSON object mapping a job's mu_ext (as written by "%g") to a mode,
//                         e.g. {"0.3":"arrest","0.4":"crash"}
//   RHEO_FAKE_MODE        the mode for every other job (default "succeed")
//   RHEO_FAKE_SECONDS     run time of the succeeding modes (default 0)
// Modes:
//   succeed     run S seconds (checkpoint every quarter), write series + result, exit 0
//   slow        same as succeed (S defaults to 2)
//   arrest      like succeed, result status "arrested"
//   garbage     prints lines that are not protocol events, then succeeds
//   crash       hello, then abort() (SIGABRT)
//   crash-once  crash on the first attempt of this job dir, succeed afterwards
//   crash-at-gate  with --start-gate: abort() before waiting at the gate (a worker that dies
//               while loading); without: like succeed
//   fail        error event (kind "lammps") and exit 1
//   exit0       exits 0 without a result (protocol violation)
//   badspec     exit 2 with a message on stderr
//   hang        never finishes
//   hang-hard   never finishes and ignores SIGTERM
//   rheology    a known flow rule: I(mu_ext) = ((mu_ext - mu_c) / A)^(1/alpha) above
//               mu_arrest (result "done" with that I, I_paper = I/4, relative error I_rel_err,
//               times a log-normal noise of relative width `noise` drawn from the job's seed),
//               "arrested" below. Parameters: RHEO_FAKE_RHEOLOGY, a JSON object with mu_c (0.1),
//               A (0.4), alpha (0.45), mu_arrest (mu_c), noise (0), I_rel_err (0.02). Also
//               appends "mu_ext seed" to $RHEO_FAKE_PROBE_LOG when set.
//   bad-checkpoint  with --resume: an error event of kind "checkpoint" naming fake.state, exit
//               1 (a corrupt checkpoint); without --resume: like succeed
//   older-checkpoint  with --resume: hello says it resumed from checkpoint.prev.json because the
//               newest checkpoint was unusable (as the real worker's fallback does), then like
//               succeed
// SIGTERM/SIGINT (all modes but hang-hard): write fake.state, emit a checkpoint event, exit 75.
// --resume continues from fake.state. Every completed run appends one line to
// <job_dir>/completions.log (tests check that no job completes twice).
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>

#include "rheo/job_spec.hpp"
#include "rheo/protocol.hpp"
#include "rheo/run_analysis.hpp"
#include "rheo/series_format.hpp"
#include "rheo/start_gate.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::atomic<bool> g_stop{false};
/// A job's run time counts from here (main(), or the opening of its start gate), so that "a job
/// of S seconds" lives S seconds whatever starting and parsing JOB.json cost.
auto g_started = std::chrono::steady_clock::now();

void on_signal(int) {
  g_stop = true;
}

void emit(rheo::EventType type, const json& fields) {
  std::cout << rheo::encode_event(type, fields) << '\n' << std::flush;
}

std::string env_or(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : fallback;
}

std::string mu_key(double mu) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", mu);
  return buf;
}

void write_atomically(const fs::path& file, const std::string& text) {
  const fs::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << text;
  }
  fs::rename(tmp, file);
}

std::int64_t read_state(const fs::path& dir) {
  std::ifstream in(dir / "fake.state");
  std::int64_t step = 0;
  if (in) in >> step;
  return step;
}

/// Keeps the header and the rows with step <= LAST (a resumed run continues with no duplicate).
void truncate_series(const fs::path& file, std::int64_t last) {
  std::ifstream in(file);
  if (!in) return;
  std::ostringstream kept;
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (header || std::stoll(line) <= last) kept << line << '\n';
    header = false;
  }
  in.close();
  write_atomically(file, kept.str());
}

json stats_for(double mu_ext) {
  json stats = json::object();
  for (auto name : rheo::kStatObservables) {
    const double mean = name == "mu" ? mu_ext : 1.0;
    stats[std::string(name)] = {{"mean", mean}, {"var", 0.01}, {"err", 0.001},
                                {"n", 20},      {"n_eff", 10}, {"plateau", true}};
  }
  return stats;
}

/// The flow rule of mode "rheology" (see the usage above).
struct FlowRule {
  double mu_c = 0.1, A = 0.4, alpha = 0.45, mu_arrest = 0.1, noise = 0, I_rel_err = 0.02;
};

FlowRule flow_rule() {
  FlowRule rule;
  const char* text = std::getenv("RHEO_FAKE_RHEOLOGY");
  json doc = text ? json::parse(text, nullptr, false) : json::object();
  if (!doc.is_object()) doc = json::object();
  rule.mu_c = doc.value("mu_c", rule.mu_c);
  rule.A = doc.value("A", rule.A);
  rule.alpha = doc.value("alpha", rule.alpha);
  rule.mu_arrest = doc.value("mu_arrest", rule.mu_c);
  rule.noise = doc.value("noise", rule.noise);
  rule.I_rel_err = doc.value("I_rel_err", rule.I_rel_err);
  return rule;
}

/// A standard normal number determined by SEED (splitmix64, Box-Muller).
double normal_from_seed(std::uint64_t seed) {
  auto next = [&seed]() {
    std::uint64_t z = (seed += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return double((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  };
  const double u1 = std::max(next(), 1e-300), u2 = next();
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
}

/// Result status and statistics of mode "rheology" for SPEC.
std::pair<std::string, json> rheology_result(const rheo::JobSpec& spec) {
  const FlowRule rule = flow_rule();
  json stats = stats_for(spec.mu_ext);
  if (spec.mu_ext < rule.mu_arrest || spec.mu_ext <= rule.mu_c) return {"arrested", stats};
  const double I = std::pow((spec.mu_ext - rule.mu_c) / rule.A, 1 / rule.alpha) *
                   std::exp(rule.noise * normal_from_seed(spec.seed));
  auto set = [&](const char* name, double mean) {
    stats[name]["mean"] = mean;
    stats[name]["err"] = rule.I_rel_err * mean;
    stats[name]["var"] = std::pow(rule.I_rel_err * mean, 2) * 10;
  };
  set("I", I);
  set("I_paper", I / 4);
  set("shear_rate", I);
  set("gdot_paper", I / 2);
  return {"done", stats};
}

struct Job {
  rheo::JobSpec spec;
  fs::path dir;
  std::string mode = "succeed";
  double seconds = 0;
  bool resume = false;
};

[[noreturn]] void checkpoint_and_exit(const Job& job, std::int64_t step) {
  write_atomically(job.dir / "fake.state", std::to_string(step) + "\n");
  emit(rheo::EventType::checkpoint,
       {{"step", step}, {"file", "fake.state"}, {"reason", "signal"}, {"series_rows", step / 100}});
  std::exit(rheo::kExitCheckpointed);
}

int run_to_result(const Job& job, std::string status) {
  constexpr std::int64_t kSteps = 2000, kInterval = 100;
  const fs::path series = job.dir / "series.csv";
  std::int64_t step = 0;
  if (job.resume && fs::exists(series)) {
    step = read_state(job.dir);
    truncate_series(series, step);
  } else {
    std::ofstream out(series, std::ios::trunc);
    for (std::size_t i = 0; i < rheo::kSeriesColumns.size(); ++i) {
      out << (i ? "," : "") << rheo::kSeriesColumns[i];
    }
    out << '\n';
  }
  const auto started = g_started;
  const auto budget =
      std::chrono::duration<double>(job.seconds * double(kSteps - step) / double(kSteps));
  std::ofstream out(series, std::ios::app);
  const std::int64_t first = step;
  std::int64_t next_checkpoint = first + kSteps / 4;
  while (step < kSteps) {
    // Time advances with the steps so that a signal lands between samples.
    const double fraction = double(step + kInterval - first) / double(kSteps - first);
    const auto due = started + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   budget * fraction);
    while (std::chrono::steady_clock::now() < due) {
      if (g_stop) checkpoint_and_exit(job, step);
      std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(
          due - std::chrono::steady_clock::now(), std::chrono::milliseconds(5)));
    }
    if (g_stop) checkpoint_and_exit(job, step);
    step += kInterval;
    out << step;
    for (std::size_t i = 1; i < rheo::kSeriesColumns.size(); ++i) {
      const auto col = rheo::kSeriesColumns[i];
      double v = 1.0;
      if (col == "time") v = double(step) * job.spec.protocol.dt;
      if (col == "mu") v = job.spec.mu_ext;
      if (col == "pressure") v = job.spec.P;
      out << ',' << v;
    }
    out << '\n';
    out.flush();
    if (step >= next_checkpoint && step < kSteps) {
      write_atomically(job.dir / "fake.state", std::to_string(step) + "\n");
      emit(rheo::EventType::checkpoint, {{"step", step},
                                         {"file", "fake.state"},
                                         {"reason", "interval"},
                                         {"series_rows", step / kInterval}});
      next_checkpoint += kSteps / 4;
    }
  }
  out.close();
  json stats = stats_for(job.spec.mu_ext);
  if (job.mode == "rheology") {
    std::tie(status, stats) = rheology_result(job.spec);
    if (const char* log = std::getenv("RHEO_FAKE_PROBE_LOG")) {
      std::ofstream(log, std::ios::app) << job.spec.mu_ext << ' ' << job.spec.seed << '\n';
    }
  }
  json result = {
      {"job_id", job.spec.job_id},
      {"status", status},
      {"reason", status == "done" ? "" : "fake worker told to " + job.mode},
      {"converged", status == "done"},
      {"steps", step},
      {"time", double(step) * job.spec.protocol.dt},
      {"strain", 1.0},
      {"transient_steps", 500},
      {"steady_samples", 15},
      {"wall_s",
       std::chrono::duration<double>(std::chrono::steady_clock::now() - g_started).count()},
      {"series_file", "series.csv"},
      {"analysis_version", rheo::kAnalysisVersion},
      {"stop", status == "done"       ? "converged"
               : status == "arrested" ? "arrested"
                                      : "max_steps"},
      {"stats", stats}};
  json file_doc = result;
  file_doc["v"] = rheo::kProtocolVersion;
  file_doc["event"] = "result";
  write_atomically(job.dir / "result.json", file_doc.dump(2) + "\n");
  {
    std::ofstream log(job.dir / "completions.log", std::ios::app);
    log << "completed pid=" << ::getpid() << " resume=" << job.resume << '\n';
  }
  emit(rheo::EventType::result, result);
  return rheo::kExitOk;
}

}  // namespace

int main(int argc, char** argv) try {
  Job job;
  fs::path job_file;
  std::optional<int> gate;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--job" && i + 1 < argc) {
      job_file = argv[++i];
    } else if (arg == "--resume") {
      job.resume = true;
    } else if (arg == "--start-gate" && i + 1 < argc) {
      gate = rheo::parse_start_gate(argv[++i]);
      if (!gate) {
        std::cerr << "rheosweep-fake-worker: --start-gate needs a descriptor, found " << argv[i]
                  << '\n';
        return rheo::kExitBadSpec;
      }
    } else {
      std::cerr << "rheosweep-fake-worker: unknown argument " << arg << '\n';
      return rheo::kExitBadSpec;
    }
  }
  if (job_file.empty()) {
    std::cerr << "usage: rheosweep-fake-worker --job JOB.json [--resume]\n";
    return rheo::kExitBadSpec;
  }
  std::string spec_problem;
  try {
    job.spec = rheo::load_job_spec(job_file);
  } catch (const std::exception& e) {
    spec_problem = e.what();
  }
  if (!spec_problem.empty()) {
    // Reported once started, like every other outcome.
    if (gate && !rheo::wait_for_start_gate(*gate)) return rheo::kExitNotStarted;
    std::cerr << "rheosweep-fake-worker: " << spec_problem << '\n';
    return rheo::kExitBadSpec;
  }
  job.dir = job.spec.job_dir.empty() ? job_file.parent_path() : job.spec.job_dir;

  job.mode = env_or("RHEO_FAKE_MODE", "succeed");
  job.seconds = std::stod(env_or("RHEO_FAKE_SECONDS", "0"));
  if (const char* modes = std::getenv("RHEO_FAKE_MODES")) {
    json m = json::parse(modes, nullptr, false);
    const std::string key = mu_key(job.spec.mu_ext);
    if (m.is_object() && m.contains(key)) job.mode = m[key].get<std::string>();
  }
  if (fs::exists(job.dir / "fake.json")) {
    std::ifstream in(job.dir / "fake.json");
    json f = json::parse(in, nullptr, false);
    if (f.is_object()) {
      job.mode = f.value("mode", job.mode);
      job.seconds = f.value("seconds", job.seconds);
    }
  }
  if (job.mode == "slow" && job.seconds == 0) job.seconds = 2;
  if (gate) {
    if (job.mode == "crash-at-gate") std::abort();
    if (!rheo::wait_for_start_gate(*gate)) return rheo::kExitNotStarted;
    g_started = std::chrono::steady_clock::now();
  }

  if (job.mode != "hang-hard") {
    std::signal(SIGTERM, on_signal);
    std::signal(SIGINT, on_signal);
  } else {
    std::signal(SIGTERM, SIG_IGN);
  }
  std::cerr << "fake worker pid " << ::getpid() << " mode " << job.mode
            << (job.resume ? " (resume)" : "") << '\n';

  const std::string& mode = job.mode;
  nlohmann::json hello = {{"protocol", rheo::kProtocolVersion},
                          {"worker", "rheosweep-fake-worker"},
                          {"lammps_version", "none"},
                          {"job_id", job.spec.job_id},
                          {"pid", ::getpid()},
                          {"resumed", job.resume},
                          {"start_gate", true}};
  if (mode == "older-checkpoint" && job.resume) {
    hello["resumed_from"] = "checkpoint.prev.json";
    hello["checkpoint_fallback"] =
        (job.dir / "checkpoint.json").string() + ": unusable checkpoint: truncated";
  }
  emit(rheo::EventType::hello, hello);

  if (mode == "bad-checkpoint") {
    if (!job.resume) return run_to_result(job, "done");
    emit(rheo::EventType::error,
         {{"message", (job.dir / "fake.state").string() + ": unusable checkpoint: truncated"},
          {"kind", "checkpoint"}});
    return rheo::kExitFailed;
  }
  if (mode == "succeed" || mode == "slow" || mode == "rheology" || mode == "older-checkpoint" ||
      mode == "crash-at-gate") {
    return run_to_result(job, "done");
  }
  if (mode == "arrest") return run_to_result(job, "arrested");
  if (mode == "garbage") {
    std::cout << "this is not JSON\n{\"v\":1,\"event\":\"nonsense\"}\n[1,2,3]\n" << std::flush;
    return run_to_result(job, "done");
  }
  if (mode == "crash") std::abort();
  if (mode == "crash-once") {
    const fs::path marker = job.dir / "fake.crashed-once";
    if (!fs::exists(marker)) {
      std::ofstream(marker) << "crashed\n";
      std::abort();
    }
    return run_to_result(job, "done");
  }
  if (mode == "fail") {
    emit(rheo::EventType::error,
         {{"message", "Lost atoms: original 300 current 299"}, {"kind", "lammps"}});
    return rheo::kExitFailed;
  }
  if (mode == "exit0") return rheo::kExitOk;
  if (mode == "badspec") {
    std::cerr << "rheosweep-fake-worker: told to reject the spec\n";
    return rheo::kExitBadSpec;
  }
  if (mode == "hang" || mode == "hang-hard") {
    for (;;) {
      if (g_stop) checkpoint_and_exit(job, read_state(job.dir));
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  std::cerr << "rheosweep-fake-worker: unknown mode " << mode << '\n';
  return rheo::kExitBadSpec;
} catch (const std::exception& e) {
  std::cerr << "rheosweep-fake-worker: " << e.what() << '\n';
  return rheo::kExitFailed;
}
