// End-to-end tests of the real rheosweep-worker (LAMMPS through its library): a short physical
// run, SIGTERM + --resume, a bad specification, a LAMMPS error, and serial vs MPI trajectories.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

#include "rheo/json_schema.hpp"
#include "rheo/protocol.hpp"
#include "rheo/run_analysis.hpp"
#include "rheo/series_codec.hpp"
#include "rheo/worker/sample.hpp"
#include "rheo/worker/series_file.hpp"
#include "worker_e2e_harness.hpp"

namespace rheo::worker {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using namespace e2e;

/// What the database keeps of FILE (the worker's series.csv) gives every row back bit for bit:
/// the measured columns through the block codec, the derived ones recomputed from them
/// (series_derive.hpp) after the first row, which the Store keeps whole.
void expect_series_recomputes_bit_for_bit(const fs::path& file, double mean_diameter) {
  std::vector<SeriesRow> rows;
  scan_series(file, 0, [&](std::int64_t, const SeriesRow& row) { rows.push_back(row); });
  ASSERT_GT(rows.size(), 2u);
  SeriesBlock block;
  for (const SeriesRow& row : rows) block.push_back(static_cast<std::int64_t>(row[0]), row);
  const EncodedSeriesBlock encoded = encode_series_block(block, 300);
  SeriesBlock decoded;
  decode_series_block(encoded.bytes, decoded);
  SampleHistory history = history_after_first_sample(rows[0]);
  for (std::size_t i = 1; i < rows.size(); ++i) {
    SeriesRow row;
    row.fill(std::nan(""));
    decoded.fill_row(i, row);
    derive_series_columns(row, mean_diameter, 1.91, history);
    for (std::size_t c = 0; c < row.size(); ++c) {
      ASSERT_EQ(std::bit_cast<std::uint64_t>(row[c]), std::bit_cast<std::uint64_t>(rows[i][c]))
          << kSeriesColumns[c] << " of row " << i << ": " << row[c] << " vs " << rows[i][c];
    }
  }
  // Far below the 778 bytes a sample takes in series.csv.
  EXPECT_LT(encoded.bytes.size(), 200 * rows.size());
}

TEST(WorkerEndToEnd, ShortDenseRunIsPhysical) {
  Job job("physical");
  job.write_spec(base_spec(job.dir(), 300, 1e-2, 0.2));
  const Outcome o = job.run_worker();
  ASSERT_EQ(o.exit_code, kExitOk) << o.stderr_text;
  ASSERT_FALSE(o.events.empty());
  const json& hello = o.events.front();
  EXPECT_EQ(hello.at("event"), "hello");
  EXPECT_EQ(hello.at("protocol"), kProtocolVersion);
  EXPECT_GT(hello.at("lammps_version").get<int>(), 20200000);
  EXPECT_EQ(hello.at("resumed"), false);
  EXPECT_NE(hello.at("packages").dump().find("GRANULAR"), std::string::npos);
  ASSERT_FALSE(of_type(o, "progress").empty());
  const auto results = of_type(o, "result");
  ASSERT_EQ(results.size(), 1u);
  const json& r = *results.front();
  json event_fields = r;
  event_fields.erase("v");
  event_fields.erase("event");
  EXPECT_EQ(event_fields, json::parse(std::ifstream(job.file("result.json"))));
  EXPECT_EQ(r.at("steps"), 12000);
  EXPECT_EQ(r.at("series_file"), "series.csv");
  const json& s = r.at("stats");
  for (auto name : kStatObservables) EXPECT_TRUE(s.contains(std::string(name))) << name;
  const double phi = s.at("phi").at("mean"), mu = s.at("mu").at("mean"), Z = s.at("Z").at("mean");
  EXPECT_GT(phi, 0.55);
  EXPECT_LT(phi, 0.66);
  EXPECT_GT(mu, 0.0);
  EXPECT_LT(mu, 0.2);
  EXPECT_GT(Z, 4.0);
  EXPECT_GT(std::fabs(s.at("beta").at("mean").get<double>()), 0.9);
  EXPECT_EQ(r.at("analysis_version"), kAnalysisVersion);
  EXPECT_EQ(r.at("stop"), "max_steps");  // 12,000 steps cannot meet the precision targets
  EXPECT_EQ(r.at("converged"), false);
  EXPECT_NEAR(s.at("pressure").at("mean").get<double>(), 1e-2, 1e-3);
  EXPECT_EQ(column(job.file("series.csv"), "step").size(), 120u);
  expect_series_recomputes_bit_for_bit(job.file("series.csv"), r.at("mean_diameter").get<double>());
  const std::string log = read_text(job.file("log.lammps"));
  EXPECT_NE(log.find("nph/sphere"), std::string::npos);
}

// The jamming reference: compressed at P without shear until jammed (docs/physics.md).
TEST(WorkerEndToEnd, IsotropicRunJamsNearIsostaticity) {
  Job job("isotropic");
  json spec = base_spec(job.dir(), 100, 1e-3, 0.0);
  spec["kind"] = "isotropic";
  spec["run"]["max_steps"] = 2000000;
  job.write_spec(spec);
  const Outcome o = job.run_worker();
  ASSERT_EQ(o.exit_code, kExitOk) << o.stderr_text;
  const auto results = of_type(o, "result");
  ASSERT_EQ(results.size(), 1u);
  const json& r = *results.front();
  EXPECT_EQ(r.at("status"), "done") << r.at("reason");
  EXPECT_EQ(r.at("kind"), "isotropic");
  EXPECT_EQ(r.at("stop"), "jammed");
  EXPECT_EQ(r.at("converged"), true);
  EXPECT_LT(r.at("steps").get<std::int64_t>(), 2000000);
  const json& s = r.at("stats");
  for (auto name : kStatObservables) EXPECT_TRUE(s.contains(std::string(name))) << name;
  EXPECT_TRUE(s.at("mu").at("mean").is_null());  // no flow: no flow observables
  const double Z = s.at("Z").at("mean"), phi = s.at("phi").at("mean");
  // Frictionless, rattlers counted: Z_J a little below 6 as P -> 0, ~6.2 at P = 1e-3 (N = 200
  // measured 6.22 and 6.30, docs/validation.md); random close packing phi_J ~ 0.64.
  EXPECT_GT(Z, 5.6);
  EXPECT_LT(Z, 6.8);
  EXPECT_GT(phi, 0.61);
  EXPECT_LT(phi, 0.67);
  EXPECT_NEAR(s.at("pressure").at("mean").get<double>(), 1e-3, 1e-3 * 1e-4);
  const json& jam = r.at("jamming");
  EXPECT_LT(jam.at("ke_ratio").get<double>(), 1e-8);
  EXPECT_LT(jam.at("rate").get<double>(), 1e-4);
  // No shear was imposed: the box never tilts.
  for (const char* tilt : {"xy", "xz", "yz"}) {
    for (double v : column(job.file("series.csv"), tilt)) ASSERT_EQ(v, 0.0) << tilt;
  }
  const std::string log = read_text(job.file("log.lammps"));
  EXPECT_NE(log.find("nph/sphere x 0.001 0.001 0.2256 y"), std::string::npos);
  EXPECT_EQ(log.find(" xy "), std::string::npos);
}

TEST(WorkerEndToEnd, IsotropicRunThatDoesNotJamFailsWithItsReason) {
  Job job("isotropic_short");
  json spec = base_spec(job.dir(), 100, 1e-3, 0.0);
  spec["kind"] = "isotropic";
  spec["run"]["min_steps"] = 1000;
  spec["run"]["max_steps"] = 3000;
  job.write_spec(spec);
  const Outcome o = job.run_worker();
  ASSERT_EQ(o.exit_code, kExitOk) << o.stderr_text;
  const auto results = of_type(o, "result");
  ASSERT_EQ(results.size(), 1u);
  const json& r = *results.front();
  EXPECT_EQ(r.at("status"), "failed");
  EXPECT_EQ(r.at("stop"), "max_steps");
  EXPECT_NE(r.at("reason").get<std::string>().find("did not jam in 30 samples"), std::string::npos)
      << r.at("reason");
}

TEST(WorkerEndToEnd, SigtermCheckpointsAndResumeCompletesWithoutGapOrDuplicate) {
  Job job("resume");
  json spec = base_spec(job.dir(), 300, 1e-2, 0.2);
  spec["run"]["checkpoint_interval"] = 1000;
  spec["run"]["min_steps"] = 20000;
  spec["run"]["max_steps"] = 20000;
  job.write_spec(spec);
  bool sent = false;
  const Outcome first = job.run_worker(false, {}, [&](const json& e, pid_t pid) {
    if (!sent && e.at("event") == "progress" && e.at("step").get<int>() >= 1500) {
      ::kill(pid, SIGTERM);
      sent = true;
    }
  });
  ASSERT_TRUE(sent);
  ASSERT_EQ(first.exit_code, kExitCheckpointed) << first.stderr_text;
  const auto checkpoints = of_type(first, "checkpoint");
  ASSERT_FALSE(checkpoints.empty());
  const json& last = *checkpoints.back();
  EXPECT_EQ(last.at("reason"), "signal");
  EXPECT_TRUE(fs::exists(last.at("file").get<std::string>()));
  EXPECT_TRUE(of_type(first, "result").empty());
  const int stopped_at = last.at("step");
  EXPECT_LT(stopped_at, 20000);
  EXPECT_EQ(last.at("series_rows").get<int>(), stopped_at / 100);

  const Outcome second = job.run_worker(true);
  ASSERT_EQ(second.exit_code, kExitOk)
      << second.stderr_text << (second.events.empty() ? "" : second.events.back().dump());
  EXPECT_EQ(second.events.front().at("resumed"), true);
  ASSERT_EQ(of_type(second, "result").size(), 1u);
  EXPECT_EQ(of_type(second, "result").front()->at("steps"), 20000);
  const std::vector<double> steps = column(job.file("series.csv"), "step");
  ASSERT_EQ(steps.size(), 200u);
  for (std::size_t i = 0; i < steps.size(); ++i)
    EXPECT_EQ(steps[i], 100.0 * static_cast<double>(i + 1)) << i;
  // The strain accumulates across the restart (one run, not two).
  const std::vector<double> strain = column(job.file("series.csv"), "strain");
  for (std::size_t i = 1; i < strain.size(); ++i) EXPECT_GT(strain[i], strain[i - 1]) << i;
  // Across the resume too, the database's recomputation gives the worker's rows.
  expect_series_recomputes_bit_for_bit(
      job.file("series.csv"), of_type(second, "result").front()->at("mean_diameter").get<double>());
}

// ---- unusable checkpoints (issue 8) -------------------------------------------------------

/// The files a --resume reads, saved so that each scenario starts from the same checkpoint.
class Snapshot {
 public:
  explicit Snapshot(const Job& job) : job_(job) {
    for (const auto& entry : fs::directory_iterator(job.dir())) {
      const std::string name = entry.path().filename().string();
      if (name.starts_with("checkpoint") || name == "series.csv" || name == "log.lammps")
        files_.emplace_back(name, read_bytes(entry.path()));
    }
  }
  /// Puts back exactly the saved files (and removes checkpoint files written since).
  void restore() const {
    for (const auto& entry : fs::directory_iterator(job_.dir())) {
      const std::string name = entry.path().filename().string();
      if (name.starts_with("checkpoint") || name == "result.json") fs::remove(entry.path());
    }
    for (const auto& [name, bytes] : files_) write_bytes(job_.dir() / name, bytes);
  }
  static std::string read_bytes(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }
  static void write_bytes(const fs::path& file, const std::string& bytes) {
    std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
  }

 private:
  const Job& job_;
  std::vector<std::pair<std::string, std::string>> files_;
};

json read_json(const fs::path& file) {
  return json::parse(read_text(file));
}

void write_json(const fs::path& file, const json& j) {
  std::ofstream(file, std::ios::trunc) << j.dump(1) << "\n";
}

/// Deterministic garbage (a fixed LCG), so that a failure can be reproduced.
std::string garbage(std::size_t size, std::uint32_t seed) {
  std::string out(size, '\0');
  for (auto& c : out) {
    seed = seed * 1664525u + 1013904223u;
    c = static_cast<char>(seed >> 24);
  }
  return out;
}

/// Runs the job until SIGTERM after the sample at STEP; returns the checkpoint event's step.
int run_until_sigterm(Job& job, int step) {
  bool sent = false;
  const Outcome o = job.run_worker(false, {}, [&](const json& e, pid_t pid) {
    if (!sent && e.at("event") == "progress" && e.at("step").get<int>() >= step) {
      ::kill(pid, SIGTERM);
      sent = true;
    }
  });
  EXPECT_TRUE(sent);
  EXPECT_EQ(o.exit_code, kExitCheckpointed) << o.stderr_text;
  const auto checkpoints = of_type(o, "checkpoint");
  if (checkpoints.empty()) {
    ADD_FAILURE() << "no checkpoint event";
    return -1;
  }
  return checkpoints.back()->at("step").get<int>();
}

/// The single error event of O (kind and message), after checking that O failed cleanly with it.
std::pair<std::string, std::string> the_error(const Outcome& o) {
  EXPECT_EQ(o.exit_code, kExitFailed) << "not a clean failure (128 + signal?)\n" << o.stderr_text;
  const auto errors = of_type(o, "error");
  if (errors.size() != 1u) {
    ADD_FAILURE() << errors.size() << " error events\n" << o.stderr_text;
    return {"", ""};
  }
  EXPECT_TRUE(of_type(o, "result").empty());
  return {errors[0]->at("kind").get<std::string>(), errors[0]->at("message").get<std::string>()};
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(WorkerEndToEnd, UnreadableRestartFileIsACheckpointErrorNamingIt) {
  // One checkpoint generation (written at SIGTERM), no older one to fall back to.
  Job job("bad_restart");
  json spec = base_spec(job.dir(), 100, 1e-2, 0.2);
  spec["run"]["min_steps"] = 3000;
  spec["run"]["max_steps"] = 3000;
  job.write_spec(spec);
  const int step = run_until_sigterm(job, 500);
  ASSERT_GT(step, 0);
  const fs::path restart = job.file(("checkpoint-" + std::to_string(step) + ".restart").c_str());
  ASSERT_TRUE(fs::exists(restart));
  EXPECT_FALSE(fs::exists(job.file("checkpoint.prev.json")));
  const Snapshot snapshot(job);
  const std::string original = Snapshot::read_bytes(restart);
  ASSERT_GT(original.size(), 64u);

  auto expect_checkpoint_error = [&](const char* scenario, const Outcome& o,
                                     const std::string& names) {
    SCOPED_TRACE(scenario);
    const auto [kind, message] = the_error(o);
    EXPECT_EQ(kind, "checkpoint") << message;
    EXPECT_TRUE(contains(message, names)) << message;
  };
  // A checkpoint of an older worker records neither the restart file's size nor its checksum:
  // only LAMMPS (or the magic-string check) can find the damage.
  auto drop_fingerprint = [&] {
    json state = read_json(job.file("checkpoint.json"));
    state.erase("restart_bytes");
    state.erase("restart_checksum");
    write_json(job.file("checkpoint.json"), state);
  };

  // Truncated to half: caught by the recorded size before LAMMPS sees it.
  Snapshot::write_bytes(restart, original.substr(0, original.size() / 2));
  Outcome o = job.run_worker(true);
  expect_checkpoint_error("truncated", o, restart.string());
  EXPECT_TRUE(contains(the_error(o).second, "truncated")) << the_error(o).second;
  EXPECT_TRUE(contains(the_error(o).second, "no older checkpoint")) << the_error(o).second;

  // Same size, other bytes: caught by the checksum.
  snapshot.restore();
  std::string flipped = original;
  flipped[flipped.size() / 2] = static_cast<char>(~flipped[flipped.size() / 2]);
  Snapshot::write_bytes(restart, flipped);
  o = job.run_worker(true);
  expect_checkpoint_error("one byte changed", o, restart.string());
  EXPECT_TRUE(contains(the_error(o).second, "checksum")) << the_error(o).second;

  // Truncated, no fingerprint: LAMMPS's read_restart fails; its error is the checkpoint's.
  snapshot.restore();
  drop_fingerprint();
  Snapshot::write_bytes(restart, original.substr(0, original.size() / 2));
  o = job.run_worker(true);
  expect_checkpoint_error("truncated, read by LAMMPS", o, restart.string());
  EXPECT_TRUE(contains(the_error(o).second, "LAMMPS cannot read the restart file"))
      << the_error(o).second;

  // Random bytes, no fingerprint: no magic string.
  snapshot.restore();
  drop_fingerprint();
  Snapshot::write_bytes(restart, garbage(original.size(), 7));
  o = job.run_worker(true);
  expect_checkpoint_error("random bytes", o, restart.string());
  EXPECT_TRUE(contains(the_error(o).second, "not a LAMMPS restart file")) << the_error(o).second;

  // The magic string and byte-order flag kept, garbage after them, no fingerprint: whatever
  // LAMMPS does with it (an error, a huge allocation, a crash) ends as a checkpoint error, exit 1.
  for (const std::uint32_t seed : {1u, 2u, 3u}) {
    snapshot.restore();
    drop_fingerprint();
    Snapshot::write_bytes(restart, original.substr(0, 20) + garbage(original.size() - 20, seed));
    o = job.run_worker(true);
    expect_checkpoint_error(
        ("garbage after the magic string, seed " + std::to_string(seed)).c_str(), o,
        restart.string());
  }
  // The same after the header's first entries: past the version string and the int sizes.
  snapshot.restore();
  drop_fingerprint();
  Snapshot::write_bytes(restart,
                        original.substr(0, 96) + std::string(original.size() - 96, '\xff'));
  o = job.run_worker(true);
  expect_checkpoint_error("0xff after the header's start", o, restart.string());

  // A missing restart file (the existing contract) still names it.
  snapshot.restore();
  fs::remove(restart);
  o = job.run_worker(true);
  expect_checkpoint_error("missing", o, restart.string());

  // The undamaged checkpoint still resumes.
  snapshot.restore();
  o = job.run_worker(true);
  ASSERT_EQ(o.exit_code, kExitOk) << o.stderr_text;
  EXPECT_EQ(o.events.front().at("resumed_from"), "checkpoint.json");
  EXPECT_FALSE(o.events.front().contains("checkpoint_fallback"));
}

TEST(WorkerEndToEnd, SigtermEndsAResumeStuckReadingAGarbageRestartFile) {
  // Garbage past the header can keep read_restart looping (seen with this job: N 50, seed 11,
  // the interval checkpoint at step 1000, LCG garbage seed 1 from byte 1500). The worker's
  // SIGTERM handler only sets a flag that is read between samples, so such a resume used to
  // ignore SIGTERM; during the read it must end the process at once.
  Job job("stuck_restart");
  json spec = base_spec(job.dir(), 50, 1e-3, 0.2);
  spec["run"]["checkpoint_interval"] = 1000;
  spec["run"]["min_steps"] = 1000;
  spec["run"]["max_steps"] = 2000;
  job.write_spec(spec);
  ASSERT_EQ(job.run_worker().exit_code, kExitOk);
  const fs::path restart = job.file("checkpoint-1000.restart");
  ASSERT_TRUE(fs::exists(restart));
  json state = read_json(job.file("checkpoint.json"));
  state.erase("restart_bytes");  // an older worker's checkpoint: the bytes reach LAMMPS
  state.erase("restart_checksum");
  write_json(job.file("checkpoint.json"), state);
  const std::string original = Snapshot::read_bytes(restart);
  ASSERT_GT(original.size(), 1500u);
  Snapshot::write_bytes(restart, original.substr(0, 1500) + garbage(original.size() - 1500, 1));

  const auto started = std::chrono::steady_clock::now();
  // timeout: SIGTERM after 3 s (exit 124 once the worker has ended by it), SIGKILL 20 s later
  // (exit 137: SIGTERM was ignored).
  const Outcome o = job.run({"/usr/bin/timeout", "-s", "TERM", "-k", "20", "3", RHEO_WORKER_EXE,
                             "--job", (job.dir() / "JOB.json").string(), "--resume"});
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (o.exit_code == kExitFailed) {
    // This LAMMPS build stopped on the garbage by itself: then it is a checkpoint error.
    EXPECT_EQ(the_error(o).first, "checkpoint") << the_error(o).second;
  } else {
    EXPECT_EQ(o.exit_code, 124) << "SIGTERM did not end the read (" << seconds << " s)\n"
                                << o.stderr_text;
    EXPECT_LT(seconds, 10.0);
    EXPECT_TRUE(o.events.empty()) << o.events.front().dump();  // no hello before the read
  }
}

TEST(WorkerEndToEnd, TamperedSeriesCountIsACheckpointErrorNamingSeriesCsv) {
  Job job("bad_series_count");
  json spec = base_spec(job.dir(), 100, 1e-2, 0.2);
  spec["run"]["min_steps"] = 3000;
  spec["run"]["max_steps"] = 3000;
  job.write_spec(spec);
  const int step = run_until_sigterm(job, 500);
  ASSERT_GT(step, 0);
  const Snapshot snapshot(job);
  const json state = read_json(job.file("checkpoint.json"));
  const std::string series = job.file("series.csv").string();

  // One row more than series.csv holds up to series_bytes: the result would be computed from a
  // series with a row missing or duplicated.
  json tampered = state;
  tampered["series_rows"] = state.at("series_rows").get<int>() + 1;
  write_json(job.file("checkpoint.json"), tampered);
  Outcome o = job.run_worker(true);
  auto [kind, message] = the_error(o);
  EXPECT_EQ(kind, "checkpoint") << message;
  EXPECT_TRUE(contains(message, series)) << message;
  EXPECT_TRUE(contains(message, "expected " + std::to_string(step / 100 + 1) +
                                    " data rows, found " + std::to_string(step / 100)))
      << message;

  // A byte count inside a row.
  snapshot.restore();
  tampered = state;
  tampered["series_bytes"] = state.at("series_bytes").get<std::uint64_t>() - 7;
  write_json(job.file("checkpoint.json"), tampered);
  o = job.run_worker(true);
  std::tie(kind, message) = the_error(o);
  EXPECT_EQ(kind, "checkpoint") << message;
  EXPECT_TRUE(contains(message, series)) << message;
  EXPECT_TRUE(contains(message, "not at a line end")) << message;

  // The rejected resumes left series.csv alone: the untampered checkpoint completes the run.
  write_json(job.file("checkpoint.json"), state);
  o = job.run_worker(true);
  ASSERT_EQ(o.exit_code, kExitOk) << o.stderr_text;
  const std::vector<double> steps = column(job.file("series.csv"), "step");
  ASSERT_EQ(steps.size(), 30u);
  for (std::size_t i = 0; i < steps.size(); ++i)
    EXPECT_EQ(steps[i], 100.0 * static_cast<double>(i + 1)) << i;
}

TEST(WorkerEndToEnd, ResumeFallsBackToThePreviousCheckpointGeneration) {
  Job job("fallback");
  json spec = base_spec(job.dir(), 100, 1e-2, 0.2);
  spec["run"]["checkpoint_interval"] = 1000;
  spec["run"]["min_steps"] = 5000;
  spec["run"]["max_steps"] = 5000;
  job.write_spec(spec);
  const int newest_step = run_until_sigterm(job, 2500);
  ASSERT_GT(newest_step, 2000);
  ASSERT_LT(newest_step, 5000);

  // Two generations on disk, each with its restart file; the one before them is gone.
  const json newest = read_json(job.file("checkpoint.json"));
  const json previous = read_json(job.file("checkpoint.prev.json"));
  EXPECT_EQ(newest.at("step"), newest_step);
  const int previous_step = previous.at("step");
  EXPECT_LT(previous_step, newest_step);
  EXPECT_EQ(previous_step % 1000, 0);
  std::vector<std::string> restarts;
  for (const auto& entry : fs::directory_iterator(job.dir())) {
    const std::string name = entry.path().filename().string();
    if (name.ends_with(".restart")) restarts.push_back(name);
  }
  std::sort(restarts.begin(), restarts.end());
  std::vector<std::string> expected{previous.at("restart_file"), newest.at("restart_file")};
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(restarts, expected);
  const fs::path newest_restart = job.file(newest.at("restart_file").get<std::string>().c_str());
  const Snapshot snapshot(job);

  auto expect_completed_from_previous = [&](const Outcome& o, const std::string& why) {
    ASSERT_EQ(o.exit_code, kExitOk)
        << o.stderr_text << (o.events.empty() ? "" : o.events.back().dump());
    const json& hello = o.events.front();
    EXPECT_EQ(hello.at("event"), "hello");
    EXPECT_EQ(hello.at("resumed"), true);
    EXPECT_EQ(hello.at("resumed_from"), "checkpoint.prev.json");
    ASSERT_TRUE(hello.contains("checkpoint_fallback"));
    const std::string fallback = hello.at("checkpoint_fallback");
    EXPECT_TRUE(contains(fallback, why)) << fallback;
    EXPECT_TRUE(contains(o.stderr_text, "resumed from the older checkpoint")) << o.stderr_text;
    EXPECT_TRUE(contains(read_text(job.file("log.lammps")), "resumed from the older checkpoint"));
    // The next checkpoint event carries the reason too.
    const auto checkpoints = of_type(o, "checkpoint");
    ASSERT_FALSE(checkpoints.empty());
    EXPECT_EQ(checkpoints.front()->at("step"), previous_step + 1000);
    EXPECT_EQ(checkpoints.front()->at("checkpoint_fallback"), fallback);
    ASSERT_EQ(of_type(o, "result").size(), 1u);
    EXPECT_EQ(of_type(o, "result").front()->at("steps"), 5000);
    // No gap, no duplicate: the rows after the previous generation were replaced.
    const std::vector<double> steps = column(job.file("series.csv"), "step");
    ASSERT_EQ(steps.size(), 50u);
    for (std::size_t i = 0; i < steps.size(); ++i)
      EXPECT_EQ(steps[i], 100.0 * static_cast<double>(i + 1)) << i;
    // The damaged generation is gone after the next checkpoint.
    EXPECT_FALSE(fs::exists(newest_restart) &&
                 newest_step % 1000 != 0)  // an interval step is written again
        << newest_restart;
  };

  {
    SCOPED_TRACE("newest restart overwritten with garbage");
    Snapshot::write_bytes(newest_restart,
                          garbage(static_cast<std::size_t>(fs::file_size(newest_restart)), 5));
    expect_completed_from_previous(job.run_worker(true), newest_restart.string());
  }
  {
    SCOPED_TRACE("newest restart truncated");
    snapshot.restore();
    const std::string bytes = Snapshot::read_bytes(newest_restart);
    Snapshot::write_bytes(newest_restart, bytes.substr(0, bytes.size() / 2));
    expect_completed_from_previous(job.run_worker(true), "truncated");
  }
  {
    SCOPED_TRACE("checkpoint.json unparsable");
    snapshot.restore();
    Snapshot::write_bytes(job.file("checkpoint.json"), "{\"format\": \"rheosweep.wor");
    expect_completed_from_previous(job.run_worker(true), "checkpoint.json: unusable checkpoint");
  }
  {
    SCOPED_TRACE("series_rows of checkpoint.json tampered");
    snapshot.restore();
    json tampered = newest;
    tampered["series_rows"] = newest.at("series_rows").get<int>() - 1;
    write_json(job.file("checkpoint.json"), tampered);
    expect_completed_from_previous(job.run_worker(true), "data rows");
  }
  {
    // Consistent with series.csv and the restart file's fingerprint, but not with LAMMPS's step:
    // found only after read_restart, so LAMMPS is started again for the older generation.
    // (Without its half-step file, as an older worker's checkpoint: that file records the
    // step too and would give the tampering away before LAMMPS starts, as the next case shows.)
    SCOPED_TRACE("step of checkpoint.json tampered");
    snapshot.restore();
    json tampered = newest;
    tampered["step"] = newest_step + 50;
    tampered["half_step_file"] = "";
    tampered["half_step_checksum"] = "";
    write_json(job.file("checkpoint.json"), tampered);
    expect_completed_from_previous(job.run_worker(true),
                                   "says " + std::to_string(newest_step + 50));
  }
  {
    SCOPED_TRACE("step of checkpoint.json tampered, half-step file present");
    snapshot.restore();
    json tampered = newest;
    tampered["step"] = newest_step + 50;
    write_json(job.file("checkpoint.json"), tampered);
    expect_completed_from_previous(job.run_worker(true),
                                   "the checkpoint of step " + std::to_string(newest_step + 50));
  }
  {
    SCOPED_TRACE("half-step file damaged");
    snapshot.restore();
    const fs::path half_step = job.file(newest.at("half_step_file").get<std::string>().c_str());
    std::string bytes = Snapshot::read_bytes(half_step);
    bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0x55);
    Snapshot::write_bytes(half_step, bytes);
    expect_completed_from_previous(job.run_worker(true), "(damaged)");
  }
  {
    // Both generations unusable: a checkpoint error listing both.
    snapshot.restore();
    fs::remove(newest_restart);
    fs::remove(job.file(previous.at("restart_file").get<std::string>().c_str()));
    const auto [kind, message] = the_error(job.run_worker(true));
    EXPECT_EQ(kind, "checkpoint") << message;
    EXPECT_TRUE(contains(message, newest.at("restart_file").get<std::string>())) << message;
    EXPECT_TRUE(contains(message, previous.at("restart_file").get<std::string>())) << message;
  }
  {
    // A fresh start removes both generations.
    snapshot.restore();
    spec["run"]["checkpoint_interval"] = 0;
    spec["run"]["max_steps"] = 200;
    spec["run"]["min_steps"] = 200;
    job.write_spec(spec);
    const Outcome o = job.run_worker(false);
    ASSERT_EQ(o.exit_code, kExitOk) << o.stderr_text;
    for (const auto& entry : fs::directory_iterator(job.dir())) {
      EXPECT_FALSE(entry.path().filename().string().starts_with("checkpoint")) << entry.path();
    }
  }
}

TEST(WorkerEndToEnd, BadSpecExitsTwoAndWritesNothing) {
  Job job("badspec");
  json spec = base_spec(job.dir(), 300, -1.0, 0.2);
  job.write_spec(spec);
  const Outcome o = job.run_worker();
  EXPECT_EQ(o.exit_code, kExitBadSpec);
  EXPECT_NE(o.stderr_text.find("/P"), std::string::npos) << o.stderr_text;
  ASSERT_EQ(o.events.size(), 1u);
  EXPECT_EQ(o.events[0].at("event"), "error");
  EXPECT_EQ(o.events[0].at("kind"), "spec");
  EXPECT_NE(o.events[0].at("message").get<std::string>().find("/P"), std::string::npos);
  for (const auto& entry : fs::directory_iterator(job.dir())) {
    const auto name = entry.path().filename().string();
    EXPECT_TRUE(name == "JOB.json" || name.starts_with("stdout") || name.starts_with("stderr"))
        << name;
  }
  // A job directory that is a file is a bad spec too.
  std::ofstream(job.file("not_a_dir")) << "x";
  spec = base_spec(job.file("not_a_dir"), 300, 1e-3, 0.2);
  job.write_spec(spec);
  const Outcome o2 = job.run_worker();
  EXPECT_EQ(o2.exit_code, kExitBadSpec);
  EXPECT_NE(o2.stderr_text.find("/job_dir"), std::string::npos) << o2.stderr_text;
  // Usage errors as well.
  const Outcome o3 = job.run({RHEO_WORKER_EXE, "--no-such-flag"});
  EXPECT_EQ(o3.exit_code, kExitBadSpec);
}

TEST(WorkerEndToEnd, LammpsErrorBecomesAnErrorEventWithItsMessage) {
  Job job("lammps_error");
  job.write_spec(base_spec(job.dir(), 50, 1e-3, 0.2));
  const Outcome o =
      job.run_worker(false, {"RHEO_WORKER_EXTRA_COMMAND=fix broken all no_such_fix_style"});
  EXPECT_EQ(o.exit_code, kExitFailed) << o.stderr_text;
  const auto errors = of_type(o, "error");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0]->at("kind"), "lammps");
  const std::string message = errors[0]->at("message");
  EXPECT_NE(message.find("ERROR: Unrecognized fix style"), std::string::npos) << message;
  EXPECT_NE(message.find("no_such_fix_style"), std::string::npos) << message;
  EXPECT_TRUE(of_type(o, "result").empty());
}

TEST(WorkerEndToEnd, EarlyStopsAreClassifiedWithTheirReason) {
  // Thresholds set so that the first sample already trips them: the classification plumbing
  // (stop, result with status and reason, exit 0) without a long run.
  Job job("early_stops");
  json spec = base_spec(job.dir(), 50, 1e-3, 0.2);
  spec["run"]["min_box_height"] = 1000.0;
  job.write_spec(spec);
  Outcome o = job.run_worker();
  ASSERT_EQ(o.exit_code, kExitOk) << o.stderr_text;
  ASSERT_EQ(of_type(o, "result").size(), 1u);
  const json* r = of_type(o, "result").front();
  EXPECT_EQ(r->at("status"), "box_guard");
  EXPECT_NE(r->at("reason").get<std::string>().find("box height"), std::string::npos);
  EXPECT_EQ(r->at("steps"), 100);

  spec = base_spec(job.dir(), 50, 1e-3, 0.2);
  spec["run"]["arrest_shear_rate"] = 1e6;
  spec["run"]["arrest_min_phi"] = 0.0;
  spec["run"]["arrest_window_time"] = 10.0;
  job.write_spec(spec);
  o = job.run_worker();
  ASSERT_EQ(o.exit_code, kExitOk) << o.stderr_text;
  ASSERT_EQ(of_type(o, "result").size(), 1u);
  r = of_type(o, "result").front();
  EXPECT_EQ(r->at("status"), "arrested");
  EXPECT_NE(r->at("reason").get<std::string>().find("shear rate below"), std::string::npos);
  EXPECT_EQ(r->at("steps"), 600);  // window of 10 time units = 500 steps after the first sample
  EXPECT_EQ(json::parse(std::ifstream(job.file("result.json"))).at("status"), "arrested");
}

TEST(WorkerEndToEnd, AbsurdTimeStepFailsWithLammpsPerRankError) {
  // dt = 3 (contact time 2.26) blows the packing apart within the first chunk; LAMMPS stops with
  // a per-rank error (error->one -> MPI_Abort), which must still surface as an error event.
  Job job("absurd_dt");
  json spec = base_spec(job.dir(), 100, 1e-2, 0.3);
  spec["protocol"] = {{"dt", 3.0}};
  spec["run"]["min_steps"] = 1000;
  spec["run"]["max_steps"] = 5000;
  job.write_spec(spec);
  const Outcome o = job.run_worker();
  EXPECT_NE(o.exit_code, kExitOk);
  EXPECT_NE(o.exit_code, kExitBadSpec);
  const auto errors = of_type(o, "error");
  ASSERT_EQ(errors.size(), 1u) << o.stderr_text;
  EXPECT_EQ(errors[0]->at("kind"), "lammps");
  EXPECT_NE(errors[0]->at("message").get<std::string>().find("ERROR"), std::string::npos);
  EXPECT_TRUE(of_type(o, "result").empty());
}

TEST(WorkerEndToEnd, OneAndTwoMpiRanksFollowTheSameTrajectory) {
  const std::string mpirun = RHEO_MPIRUN;
  if (mpirun.empty()) GTEST_SKIP() << "no mpirun";
  Job serial("mpi1"), parallel("mpi2");
  for (Job* job : {&serial, &parallel}) {
    json spec = base_spec(job->dir(), 300, 1e-3, 0.3);
    spec["run"]["sample_interval"] = 50;
    spec["run"]["min_steps"] = 300;
    spec["run"]["max_steps"] = 300;
    job->write_spec(spec);
  }
  const Outcome one = serial.run_worker();
  ASSERT_EQ(one.exit_code, kExitOk) << one.stderr_text;
  const Outcome two =
      parallel.run({mpirun, "-np", "2", "--oversubscribe", "--allow-run-as-root", RHEO_WORKER_EXE,
                    "--job", (parallel.dir() / "JOB.json").string()},
                   {"OMPI_MCA_btl_vader_single_copy_mechanism=none"});
  ASSERT_EQ(two.exit_code, kExitOk) << two.stderr_text;
  ASSERT_EQ(of_type(two, "hello").size(), 1u) << "only rank 0 speaks";
  EXPECT_EQ(of_type(two, "hello").front()->at("mpi_ranks"), 2);
  ASSERT_EQ(of_type(two, "result").size(), 1u);
  std::vector<SeriesRow> a, b;
  scan_series(serial.file("series.csv"), 0,
              [&](std::int64_t, const SeriesRow& r) { a.push_back(r); });
  scan_series(parallel.file("series.csv"), 0,
              [&](std::int64_t, const SeriesRow& r) { b.push_back(r); });
  ASSERT_EQ(a.size(), 6u);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (const char* name : {"step", "phi", "pressure", "lx", "ly", "lz", "xy", "sigma_xy", "ke"}) {
      const double x = a[i][series_column(name)], y = b[i][series_column(name)];
      EXPECT_NEAR(x, y, 1e-6 * std::max(1.0, std::fabs(x)) + 1e-12) << name << " row " << i;
    }
  }
}

}  // namespace
}  // namespace rheo::worker

namespace rheo::worker {
namespace {

std::vector<SeriesRow> read_rows(const fs::path& file) {
  std::vector<SeriesRow> rows;
  scan_series(file, 0, [&](std::int64_t, const SeriesRow& row) { rows.push_back(row); });
  return rows;
}

/// ROWS from FIRST on re-binned into bins of WIDTH samples: the first row stays (the window's
/// starting cell); each bin is one row with the cell and clock of its last sample and the mean
/// of its stresses and state variables, as a run sampled every WIDTH x 100 steps with averaging
/// would have recorded it. An incomplete last bin is dropped.
std::vector<SeriesRow> rebinned(const std::vector<SeriesRow>& rows, std::size_t first,
                                std::size_t width) {
  // Carry the unwrapped cell: the tilt moves by more than half a box length within a coarse bin,
  // which no sampling could unwrap afterwards.
  std::vector<SeriesRow> unwrapped = rows;
  Cell previous{rows[first][series_column("lx")], rows[first][series_column("ly")],
                rows[first][series_column("lz")], rows[first][series_column("xy")],
                rows[first][series_column("xz")], rows[first][series_column("yz")]};
  for (std::size_t i = first + 1; i < rows.size(); ++i) {
    const Cell next =
        unwrap_cell(previous, Cell{rows[i][series_column("lx")], rows[i][series_column("ly")],
                                   rows[i][series_column("lz")], rows[i][series_column("xy")],
                                   rows[i][series_column("xz")], rows[i][series_column("yz")]});
    unwrapped[i][series_column("xy")] = next.xy;
    unwrapped[i][series_column("xz")] = next.xz;
    unwrapped[i][series_column("yz")] = next.yz;
    previous = next;
  }
  std::vector<SeriesRow> out{rows[first]};
  static constexpr std::array<const char*, 15> kAveraged{
      "sigma_xx", "sigma_yy",  "sigma_zz",  "sigma_xy",  "sigma_xz",  "sigma_yz",  "phi",      "Z",
      "ke",       "fabric_xx", "fabric_yy", "fabric_zz", "fabric_xy", "fabric_xz", "fabric_yz"};
  for (std::size_t start = first + 1; start + width <= rows.size(); start += width) {
    SeriesRow bin = unwrapped[start + width - 1];
    for (const char* name : kAveraged) {
      double sum = 0;
      for (std::size_t i = start; i < start + width; ++i) sum += rows[i][series_column(name)];
      bin[series_column(name)] = sum / static_cast<double>(width);
    }
    out.push_back(bin);
  }
  return out;
}

RunAnalysis analyse_rows(const std::vector<SeriesRow>& rows, std::int64_t first_row,
                         const JobSpec& spec, double mean_diameter) {
  return analyse_run(
      StopCause::max_steps, "", first_row, static_cast<std::int64_t>(rows.size()),
      [&rows](std::int64_t first, const std::function<void(const SeriesValues&)>& visit) {
        for (auto i = static_cast<std::size_t>(first); i < rows.size(); ++i) visit(rows[i]);
      },
      spec.run, mean_diameter, spec.protocol.rho_p);
}

// Real short runs (N = 300, P = 1e-2): the barostat drag identity of docs/physics.md holds for
// the headline values, and re-binning the series from 100 to 1,000 and 10,000 steps changes the
// headline I, mu and beta by less than one standard error. A bin is only meaningful while the
// tilt moves by much less than a box length within it (flips cannot be undone beyond half a box
// length, and at 0.29 lx per bin the coarse finite difference of L was measured 9.5% off), so
// a width is tried where the mean flow moves the tilt by less than 0.15 lx per bin.
TEST(WorkerPhysics, DragIdentityAndRebinningInvarianceOnRealRuns) {
  int rebinnings = 0;
  for (const double mu_ext : {0.15, 0.2, 0.3}) {
    Job job("drag-" + std::to_string(mu_ext));
    json doc = base_spec(job.dir(), 300, 1e-2, mu_ext);
    doc["run"]["max_steps"] = 120000;
    doc["run"]["min_steps"] = 120000;  // a fixed length: this test needs the whole series
    job.write_spec(doc);
    const Outcome o = job.run_worker();
    ASSERT_EQ(o.exit_code, kExitOk) << o.stderr_text;
    const json result = json::parse(std::ifstream(job.file("result.json")));
    const JobSpec spec = load_job_spec(job.file("JOB.json"));
    ASSERT_TRUE(result.at("transient_found").get<bool>()) << result.dump(1);
    const auto rows = read_rows(job.file("series.csv"));
    const auto first = static_cast<std::int64_t>(result.at("transient_steps").get<double>() / 100);
    const double d = result.at("mean_diameter").get<double>();
    const RunAnalysis fine = analyse_rows(rows, first, spec, d);
    const auto& e = fine.window.estimates;

    // Drag identity: |sigma_xy| / P = mu_ext - 2 f_drag ptemp Pdamp (N/V) g / P.
    double inverse_volume = 0;
    std::int64_t n = 0;
    for (auto i = static_cast<std::size_t>(first); i < rows.size(); ++i) {
      inverse_volume += 1 / (rows[i][series_column("lx")] * rows[i][series_column("ly")] *
                             rows[i][series_column("lz")]);
      ++n;
    }
    const double number_density = 300 * inverse_volume / static_cast<double>(n);
    const double P = e.at("pressure").value, g = e.at("shear_rate").value;
    const double mu_xy = std::fabs(fine.window.mean_sigma[0][1]) / P;
    const double drag_term =
        2 * spec.protocol.drag * spec.protocol.ptemp * spec.protocol.Pdamp * number_density * g / P;
    EXPECT_NEAR(mu_xy, mu_ext - drag_term, 5e-4)
        << "mu_ext " << mu_ext << " mu_xy " << mu_xy << " drag term " << drag_term;
    EXPECT_LT(e.at("mu").value, mu_ext);

    // Re-binning to 1,000 and 10,000 steps.
    double lx = 0, ly = 0;
    for (auto i = static_cast<std::size_t>(first); i < rows.size(); ++i) {
      lx += rows[i][series_column("lx")];
      ly += rows[i][series_column("ly")];
    }
    for (const std::size_t width : {10U, 100U}) {
      const double tilt_per_bin = g * static_cast<double>(width) *
                                  static_cast<double>(spec.run.sample_interval) * spec.protocol.dt *
                                  ly / lx;
      if (tilt_per_bin >= 0.15) continue;
      ++rebinnings;
      const auto coarse_rows = rebinned(rows, static_cast<std::size_t>(first), width);
      const RunAnalysis coarse = analyse_rows(coarse_rows, 0, spec, d);
      for (const char* name : {"I", "mu", "beta"}) {
        const auto& a = e.at(name);
        const auto& b = coarse.window.estimates.at(name);
        EXPECT_LT(std::fabs(a.value - b.value), a.err)
            << name << " in bins of " << width << " samples: " << a.value << " vs " << b.value
            << " (err " << a.err << "), mu_ext " << mu_ext << " tilt/bin " << tilt_per_bin << " g "
            << g << " vs " << coarse.window.estimates.at("shear_rate").value << " L_yy "
            << fine.window.mean_L[1][1] << " vs " << coarse.window.mean_L[1][1] << " L_xy "
            << fine.window.mean_L[0][1] << " vs " << coarse.window.mean_L[0][1] << " L_xz "
            << fine.window.mean_L[0][2] << " vs " << coarse.window.mean_L[0][2] << " L_yz "
            << fine.window.mean_L[1][2] << " vs " << coarse.window.mean_L[1][2];
      }
    }
  }
  EXPECT_GE(rebinnings, 2);  // 1,000-step bins at mu_ext 0.15 and 0.2
}

}  // namespace
}  // namespace rheo::worker
