#include "checkpoint_store.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>
#include <utility>
#include <vector>

#include "rheo/util/atomic_file.hpp"
#include "rheo/worker/worker.hpp"
#include "worker_error.hpp"

namespace rheo::worker {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json cell_to_json(const Cell& c) {
  return {{"lx", c.lx}, {"ly", c.ly}, {"lz", c.lz}, {"xy", c.xy}, {"xz", c.xz}, {"yz", c.yz}};
}

Cell cell_from_json(const json& j) {
  return Cell{j.at("lx").get<double>(), j.at("ly").get<double>(), j.at("lz").get<double>(),
              j.at("xy").get<double>(), j.at("xz").get<double>(), j.at("yz").get<double>()};
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw WorkerError("io", file.string() + ": cannot open for reading");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

/// util::write_file_atomically, its failure as WorkerError kind "io".
void write_state_file(const fs::path& file, const json& state) {
  try {
    util::write_file_atomically(file, state.dump(1) + "\n");
  } catch (const std::system_error& e) {
    throw WorkerError("io", e.what());
  }
}

}  // namespace

json RunState::to_json() const {
  return {{"format", kCheckpointFormat},
          {"step", step},
          {"series_rows", series_rows},
          {"series_bytes", series_bytes},
          {"restart_file", restart_file},
          {"restart_bytes", restart_bytes},
          {"restart_checksum", restart_checksum},
          {"half_step_file", half_step_file},
          {"half_step_checksum", half_step_checksum},
          {"previous_cell", cell_to_json(history.unwrapped)},
          {"previous_time", history.time},
          {"strain", history.strain},
          {"atoms", packing.atoms},
          {"sum_d3", packing.sum_d3},
          {"mean_diameter", packing.mean_diameter},
          {"rho_p", packing.rho_p},
          {"wall_s", wall_s_before},
          {"monitor", monitor}};
}

RunState RunState::from_json(const json& j) {
  if (j.value("format", "") != kCheckpointFormat) {
    throw WorkerError(
        "io", std::string("checkpoint.json: /format: expected \"") + kCheckpointFormat + "\"");
  }
  RunState s;
  s.step = j.at("step").get<std::int64_t>();
  s.series_rows = j.at("series_rows").get<std::int64_t>();
  s.series_bytes = j.at("series_bytes").get<std::uintmax_t>();
  s.restart_file = j.at("restart_file").get<std::string>();
  s.restart_bytes = j.value("restart_bytes", std::uintmax_t{0});
  s.restart_checksum = j.value("restart_checksum", std::string());
  s.half_step_file = j.value("half_step_file", std::string());
  s.half_step_checksum = j.value("half_step_checksum", std::string());
  s.history.unwrapped = cell_from_json(j.at("previous_cell"));
  s.history.time = j.at("previous_time").get<double>();
  s.history.strain = j.at("strain").get<double>();
  s.packing.atoms = j.at("atoms").get<std::int64_t>();
  s.packing.sum_d3 = j.at("sum_d3").get<double>();
  s.packing.mean_diameter = j.at("mean_diameter").get<double>();
  s.packing.rho_p = j.at("rho_p").get<double>();
  s.wall_s_before = j.at("wall_s").get<double>();
  s.monitor = j.at("monitor");
  return s;
}

RunState parse_checkpoint(const fs::path& file) {
  try {
    return RunState::from_json(json::parse(read_text(file)));
  } catch (const json::exception& e) {
    throw WorkerError("checkpoint", file.string() + ": unusable checkpoint: " + e.what());
  } catch (const WorkerError& e) {
    throw WorkerError("checkpoint", file.string() + ": unusable checkpoint: " + e.what());
  }
}

CheckpointFileNames checkpoint_file_names(std::int64_t step) {
  const std::string stem = "checkpoint-" + std::to_string(step);
  return {stem + ".restart", stem + ".vhalf"};
}

std::string restart_file_problem(const fs::path& restart) {
  // write_restart begins with the magic string (with its '\0') and the int 1 in the writer's
  // byte order (LAMMPS's read_restart.cpp).
  static constexpr char kMagic[] = "LammpS RestartT";
  char head[sizeof kMagic + sizeof(int)] = {0};
  std::ifstream in(restart, std::ios::binary);
  if (!in) return restart.string() + ": cannot open for reading";
  in.read(head, sizeof head);
  if (in.gcount() != static_cast<std::streamsize>(sizeof head) ||
      std::memcmp(head, kMagic, sizeof kMagic) != 0) {
    return restart.string() + ": not a LAMMPS restart file (no magic string at its start)";
  }
  int endian = 0;
  std::memcpy(&endian, head + sizeof kMagic, sizeof endian);
  if (endian != 1) {
    return restart.string() + ": a LAMMPS restart file of another byte order or damaged (flag " +
           std::to_string(endian) + ")";
  }
  return "";
}

std::string file_checksum(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot open for reading");
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  std::vector<char> buffer(1 << 16);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    const auto got = static_cast<std::size_t>(in.gcount());
    for (std::size_t i = 0; i < got; ++i) {
      hash ^= static_cast<unsigned char>(buffer[i]);
      hash *= 0x100000001b3ULL;
    }
  }
  if (in.bad()) throw std::runtime_error(file.string() + ": read failed");
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(hash));
  return text;
}

CheckpointStore::CheckpointStore(fs::path job_dir)
    : job_dir_(std::move(job_dir)),
      files_{job_dir_ / kCheckpointStateFile, job_dir_ / kPreviousCheckpointStateFile} {}

UsableGeneration CheckpointStore::open_generation(const fs::path& state_file,
                                                  std::int64_t atoms) const {
  const std::string name = state_file.filename().string();
  RunState s = parse_checkpoint(state_file);
  if (s.packing.atoms != atoms) {
    throw WorkerError("checkpoint", state_file.string() + ": /atoms: checkpoint has " +
                                        std::to_string(s.packing.atoms) + " atoms, job has " +
                                        std::to_string(atoms));
  }
  const fs::path restart = job_dir_ / s.restart_file;
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(restart, ec);
  if (ec) {
    throw WorkerError("checkpoint",
                      restart.string() + ": restart file named by " + name + " is missing");
  }
  if (s.restart_bytes != 0 && size != s.restart_bytes) {
    throw WorkerError("checkpoint", restart.string() + ": " + std::to_string(size) + " bytes, " +
                                        name + " recorded " + std::to_string(s.restart_bytes) +
                                        " (truncated or replaced)");
  }
  if (const std::string problem = restart_file_problem(restart); !problem.empty()) {
    throw WorkerError("checkpoint", problem);
  }
  if (!s.restart_checksum.empty()) {
    std::string sum;
    try {
      sum = file_checksum(restart);
    } catch (const std::runtime_error& e) {
      throw WorkerError("checkpoint", e.what());
    }
    if (sum != s.restart_checksum) {
      throw WorkerError("checkpoint", restart.string() + ": checksum " + sum + ", " + name +
                                          " recorded " + s.restart_checksum + " (damaged)");
    }
  }
  std::optional<HalfStepVelocities> half_step;
  if (!s.half_step_file.empty()) {
    const fs::path file = job_dir_ / s.half_step_file;
    try {
      if (const std::string sum = file_checksum(file);
          !s.half_step_checksum.empty() && sum != s.half_step_checksum) {
        throw std::runtime_error(file.string() + ": checksum " + sum + ", " + name + " recorded " +
                                 s.half_step_checksum + " (damaged)");
      }
      half_step = read_half_step_file(file, atoms, s.step);
    } catch (const std::runtime_error& e) {
      throw WorkerError("checkpoint", std::string(e.what()) + " (named by " + name + ")");
    }
  }
  try {
    SeriesWriter series =
        SeriesWriter::resume(job_dir_ / kSeriesFile, s.series_bytes, s.series_rows, s.step);
    return UsableGeneration{std::move(s), std::move(half_step), std::move(series)};
  } catch (const std::runtime_error& e) {
    throw WorkerError("checkpoint", std::string(e.what()) + " (" + name + ")");
  }
}

void CheckpointStore::adopt(const RunState& resumed, std::size_t chosen) {
  newest_ = resumed.to_json();
  std::error_code ec;
  if (chosen == 0 && fs::exists(files_[1], ec)) {
    try {
      previous_ = json::parse(read_text(files_[1]));
    } catch (const std::exception&) {
      previous_ = nullptr;  // replaced by the next checkpoint anyway
    }
  }
}

void CheckpointStore::commit(const RunState& saved) {
  const CheckpointFileNames names = checkpoint_file_names(saved.step);
  const json saved_json = saved.to_json();
  // A checkpoint at the newest one's step replaces it and keeps the one before.
  if (!newest_.is_null() && newest_.value("restart_file", "") != names.restart) {
    write_state_file(files_[1], newest_);
    previous_ = newest_;
  }
  write_state_file(files_[0], saved_json);
  newest_ = saved_json;
  std::vector<std::string> keep{names.restart, names.half_step};
  if (!previous_.is_null()) {
    keep.push_back(previous_.value("restart_file", ""));
    keep.push_back(previous_.value("half_step_file", ""));
  }
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(job_dir_, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.starts_with("checkpoint-") &&
        (name.ends_with(".restart") || name.ends_with(".vhalf")) &&
        std::find(keep.begin(), keep.end(), name) == keep.end()) {
      fs::remove(entry.path(), ec);
    }
  }
}

}  // namespace rheo::worker
