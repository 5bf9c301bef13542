// The checkpoint generations of a job directory (worker/src/checkpoint_store.hpp), on real files
// and without LAMMPS: a restart file here is LAMMPS's header followed by bytes of our choosing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>

#include "checkpoint_store.hpp"
#include "rheo/util/atomic_file.hpp"
#include "rheo/worker/worker.hpp"
#include "worker_error.hpp"

namespace rheo::worker {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr std::int64_t kAtoms = 2;

/// The first 20 bytes LAMMPS's write_restart writes: its magic string and the int 1.
std::string restart_header() {
  const int one = 1;
  std::string head("LammpS RestartT", 16);  // NOLINT(bugprone-string-constructor): its '\0' too
  head.append(reinterpret_cast<const char*>(&one), sizeof one);
  return head;
}

std::string read_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

SeriesRow row_at(std::int64_t step) {
  SeriesRow r{};
  r.fill(0.5);
  r[series_column("step")] = static_cast<double>(step);
  return r;
}

/// What WorkerError F throws; fails the test when it throws nothing or something else.
WorkerError error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const WorkerError& e) {
    return e;
  }
  ADD_FAILURE() << "expected a WorkerError";
  return WorkerError("", "");
}

class CheckpointStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rheo_checkpoint_store_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    series_.emplace(SeriesWriter::create(dir_ / kSeriesFile));
  }
  void TearDown() override {
    series_.reset();
    fs::remove_all(dir_);
  }

  /// Samples up to STEP, then the checkpoint files of STEP as Run::checkpoint writes them, and
  /// their state, committed to STORE.
  RunState checkpoint_at(CheckpointStore& store, std::int64_t step) {
    series_->append(row_at(step));
    series_->flush();
    const CheckpointFileNames names = checkpoint_file_names(step);
    util::write_file_atomically(dir_ / names.restart,
                                restart_header() + "state of step " + std::to_string(step));
    HalfStepVelocities half_step;
    half_step.step = step;
    half_step.by_atom_id = {1, 2, 3, 4, 5, static_cast<double>(step)};
    write_half_step_file(dir_ / names.half_step, half_step);
    RunState s;
    s.step = step;
    s.series_rows = series_->rows();
    s.series_bytes = series_->bytes();
    s.restart_file = names.restart;
    s.restart_bytes = fs::file_size(dir_ / names.restart);
    s.restart_checksum = file_checksum(dir_ / names.restart);
    s.half_step_file = names.half_step;
    s.half_step_checksum = file_checksum(dir_ / names.half_step);
    s.packing = PackingProperties{kAtoms, 2.0, 1.0, 1.91};
    s.history.strain = 0.01 * static_cast<double>(step);
    s.wall_s_before = 3.5;
    s.monitor = json{{"samples", step}};
    store.commit(s);
    return s;
  }

  std::int64_t step_in(const char* state_file) const {
    return json::parse(read_file(dir_ / state_file)).at("step").get<std::int64_t>();
  }

  std::set<std::string> checkpoint_files() const {
    std::set<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir_)) {
      const std::string name = entry.path().filename().string();
      if (name.starts_with("checkpoint")) names.insert(name);
    }
    return names;
  }

  fs::path dir_;
  std::optional<SeriesWriter> series_;
};

TEST(CheckpointFiles, NamesCarryTheStep) {
  EXPECT_EQ(checkpoint_file_names(42).restart, "checkpoint-42.restart");
  EXPECT_EQ(checkpoint_file_names(42).half_step, "checkpoint-42.vhalf");
}

TEST_F(CheckpointStoreTest, RunStateRoundTripsThroughJson) {
  CheckpointStore store(dir_);
  const RunState saved = checkpoint_at(store, 10);
  const RunState back = parse_checkpoint(dir_ / kCheckpointStateFile);
  EXPECT_EQ(back.to_json(), saved.to_json());
  EXPECT_EQ(back.restart_file, "checkpoint-10.restart");
  EXPECT_EQ(back.packing.atoms, kAtoms);
  EXPECT_DOUBLE_EQ(back.history.strain, 0.1);

  json other = saved.to_json();
  other["format"] = "something/2";
  EXPECT_EQ(error_of([&] { RunState::from_json(other); }).kind(), "io");
}

TEST_F(CheckpointStoreTest, AStateFileThatIsNoCheckpointIsUnusableNamingIt) {
  const fs::path file = dir_ / kCheckpointStateFile;
  std::ofstream(file) << "{\"format\": \"rheosweep.worker-checkpoint/1\", \"step\": 3}";
  const WorkerError missing_field = error_of([&] { parse_checkpoint(file); });
  EXPECT_EQ(missing_field.kind(), "checkpoint");
  EXPECT_TRUE(std::string(missing_field.what()).starts_with(file.string() + ": unusable"))
      << missing_field.what();
  std::ofstream(file, std::ios::trunc) << "not json";
  EXPECT_EQ(error_of([&] { parse_checkpoint(file); }).kind(), "checkpoint");
  fs::remove(file);
  EXPECT_NE(std::string(error_of([&] { parse_checkpoint(file); }).what()).find("cannot open"),
            std::string::npos);
}

TEST_F(CheckpointStoreTest, TwoGenerationsStayAndOlderFilesGo) {
  CheckpointStore store(dir_);
  checkpoint_at(store, 10);
  EXPECT_EQ(step_in(kCheckpointStateFile), 10);
  EXPECT_FALSE(fs::exists(dir_ / kPreviousCheckpointStateFile));

  checkpoint_at(store, 20);
  EXPECT_EQ(step_in(kCheckpointStateFile), 20);
  EXPECT_EQ(step_in(kPreviousCheckpointStateFile), 10);

  // A second checkpoint at the newest one's step replaces it and keeps the one before.
  checkpoint_at(store, 20);
  EXPECT_EQ(step_in(kCheckpointStateFile), 20);
  EXPECT_EQ(step_in(kPreviousCheckpointStateFile), 10);

  checkpoint_at(store, 30);
  EXPECT_EQ(step_in(kCheckpointStateFile), 30);
  EXPECT_EQ(step_in(kPreviousCheckpointStateFile), 20);
  const std::set<std::string> expected{"checkpoint.json",       "checkpoint.prev.json",
                                       "checkpoint-20.restart", "checkpoint-20.vhalf",
                                       "checkpoint-30.restart", "checkpoint-30.vhalf"};
  EXPECT_EQ(checkpoint_files(), expected);  // no checkpoint-10.* and no .tmp left
}

TEST_F(CheckpointStoreTest, AStateFileThatCannotBeWrittenIsAnIoError) {
  CheckpointStore store(dir_ / "missing");
  RunState s;
  s.restart_file = checkpoint_file_names(0).restart;
  const WorkerError e = error_of([&] { store.commit(s); });
  EXPECT_EQ(e.kind(), "io");
  EXPECT_NE(std::string(e.what()).find("checkpoint.json.tmp"), std::string::npos) << e.what();
}

TEST_F(CheckpointStoreTest, ACompleteGenerationOpensWithTheSeriesTruncatedToIt) {
  CheckpointStore store(dir_);
  const RunState saved = checkpoint_at(store, 10);
  series_->append(row_at(15));  // sampled after the checkpoint, before the process ended
  series_->flush();
  series_.reset();
  ASSERT_GT(fs::file_size(dir_ / kSeriesFile), saved.series_bytes);

  UsableGeneration generation = store.open_generation(dir_ / kCheckpointStateFile, kAtoms);
  EXPECT_EQ(generation.state.to_json(), saved.to_json());
  ASSERT_TRUE(generation.half_step.has_value());
  EXPECT_EQ(generation.half_step->step, 10);
  EXPECT_EQ(generation.half_step->by_atom_id.back(), 10.0);
  EXPECT_EQ(generation.series.rows(), saved.series_rows);
  EXPECT_EQ(fs::file_size(dir_ / kSeriesFile), saved.series_bytes);
}

TEST_F(CheckpointStoreTest, AnUnusableGenerationNamesTheFileAtFaultAndLeavesTheSeries) {
  CheckpointStore store(dir_);
  const RunState saved = checkpoint_at(store, 10);
  series_.reset();
  const fs::path state_file = dir_ / kCheckpointStateFile;
  const fs::path restart = dir_ / saved.restart_file;
  const fs::path half_step = dir_ / saved.half_step_file;
  const std::string restart_bytes = read_file(restart);
  const std::string half_step_bytes = read_file(half_step);
  std::uintmax_t series_bytes = fs::file_size(dir_ / kSeriesFile);

  const auto problem = [&](std::int64_t atoms = kAtoms) {
    const WorkerError e = error_of([&] { store.open_generation(state_file, atoms); });
    EXPECT_EQ(e.kind(), "checkpoint");
    EXPECT_EQ(fs::file_size(dir_ / kSeriesFile), series_bytes);
    return std::string(e.what());
  };
  EXPECT_NE(problem(kAtoms + 1).find("/atoms: checkpoint has 2 atoms, job has 3"),
            std::string::npos);

  fs::remove(restart);
  EXPECT_EQ(problem(), restart.string() + ": restart file named by checkpoint.json is missing");

  std::ofstream(restart, std::ios::binary) << restart_bytes << "more";
  EXPECT_NE(problem().find("(truncated or replaced)"), std::string::npos);

  std::string garbage(restart_bytes.size(), 'x');
  std::ofstream(restart, std::ios::binary | std::ios::trunc) << garbage;
  EXPECT_NE(problem().find("not a LAMMPS restart file"), std::string::npos);

  std::string damaged = restart_bytes;
  damaged.back() = '!';
  std::ofstream(restart, std::ios::binary | std::ios::trunc) << damaged;
  EXPECT_NE(problem().find(": checksum "), std::string::npos);
  EXPECT_NE(problem().find("(damaged)"), std::string::npos);
  std::ofstream(restart, std::ios::binary | std::ios::trunc) << restart_bytes;

  std::string other_velocities = half_step_bytes;
  other_velocities.back() = static_cast<char>(other_velocities.back() ^ 1);
  std::ofstream(half_step, std::ios::binary | std::ios::trunc) << other_velocities;
  const std::string half_step_problem = problem();
  EXPECT_TRUE(half_step_problem.starts_with(half_step.string())) << half_step_problem;
  EXPECT_NE(half_step_problem.find("(named by checkpoint.json)"), std::string::npos);
  std::ofstream(half_step, std::ios::binary | std::ios::trunc) << half_step_bytes;

  series_bytes -= 1;  // a series that lost a part of its last counted row
  fs::resize_file(dir_ / kSeriesFile, series_bytes);
  EXPECT_NE(problem().find("(checkpoint.json)"), std::string::npos);
}

TEST_F(CheckpointStoreTest, AResumeFromTheNewestKeepsTheOlderGenerationForTheNextCommit) {
  CheckpointStore first(dir_);
  checkpoint_at(first, 10);
  const RunState at_20 = checkpoint_at(first, 20);

  CheckpointStore resumed(dir_);
  resumed.adopt(at_20, 0);
  checkpoint_at(resumed, 30);
  EXPECT_EQ(step_in(kPreviousCheckpointStateFile), 20);
  EXPECT_FALSE(fs::exists(dir_ / "checkpoint-10.restart"));
  EXPECT_TRUE(fs::exists(dir_ / "checkpoint-20.restart"));
}

TEST_F(CheckpointStoreTest, AResumeFromTheOlderGenerationMakesItThePreviousOne) {
  CheckpointStore first(dir_);
  const RunState at_10 = checkpoint_at(first, 10);
  checkpoint_at(first, 20);

  CheckpointStore fell_back(dir_);
  fell_back.adopt(at_10, 1);
  checkpoint_at(fell_back, 30);
  EXPECT_EQ(step_in(kCheckpointStateFile), 30);
  EXPECT_EQ(step_in(kPreviousCheckpointStateFile), 10);
  EXPECT_TRUE(fs::exists(dir_ / "checkpoint-10.restart"));
  EXPECT_FALSE(fs::exists(dir_ / "checkpoint-20.restart"));
  EXPECT_FALSE(fs::exists(dir_ / "checkpoint-20.vhalf"));
}

TEST(RestartFile, MagicStringByteOrderAndChecksum) {
  const auto file =
      fs::temp_directory_path() / ("rheo_restart_probe_" + std::to_string(::getpid()));
  const int one = 1;
  std::string good("LammpS RestartT", 16);  // NOLINT(bugprone-string-constructor): its '\0' too
  good.append(reinterpret_cast<const char*>(&one), sizeof one);
  good += "rest of the file";
  std::ofstream(file, std::ios::binary) << good;
  EXPECT_EQ(restart_file_problem(file), "");
  std::string swapped = good;
  std::reverse(swapped.begin() + 16, swapped.begin() + 20);
  std::ofstream(file, std::ios::binary | std::ios::trunc) << swapped;
  EXPECT_NE(restart_file_problem(file).find("byte order"), std::string::npos);
  std::ofstream(file, std::ios::binary | std::ios::trunc) << "LammpS Restart";  // too short
  EXPECT_NE(restart_file_problem(file).find("not a LAMMPS restart file"), std::string::npos);
  std::ofstream(file, std::ios::binary | std::ios::trunc) << "abc";
  EXPECT_EQ(file_checksum(file), "e71fa2190541574b");  // FNV-1a 64 of "abc"
  fs::remove(file);
  EXPECT_NE(restart_file_problem(file).find("cannot open"), std::string::npos);
  EXPECT_THROW(file_checksum(file), std::runtime_error);
}

}  // namespace
}  // namespace rheo::worker
