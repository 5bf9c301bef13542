#include "rheo/worker/half_step_velocities.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>

#include "rheo/util/atomic_file.hpp"

namespace rheo::worker {
namespace fs = std::filesystem;

namespace {

constexpr std::size_t kHeaderBytes = sizeof kHalfStepMagic + 2 * sizeof(std::int64_t);

[[noreturn]] void fail(const fs::path& file, const std::string& what) {
  throw std::runtime_error(file.string() + ": " + what);
}

}  // namespace

void write_half_step_file(const fs::path& file, const HalfStepVelocities& v) {
  const std::int64_t atoms = v.atoms();
  std::string bytes;
  bytes.reserve(kHeaderBytes + sizeof(double) * v.by_atom_id.size());
  bytes.append(kHalfStepMagic, sizeof kHalfStepMagic);
  bytes.append(reinterpret_cast<const char*>(&v.step), sizeof v.step);
  bytes.append(reinterpret_cast<const char*>(&atoms), sizeof atoms);
  bytes.append(reinterpret_cast<const char*>(v.by_atom_id.data()),
               sizeof(double) * v.by_atom_id.size());
  util::write_file_atomically(file, bytes);
}

HalfStepVelocities read_half_step_file(const fs::path& file, std::int64_t expected_atoms,
                                       std::int64_t expected_step) {
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file, "missing or unreadable");
  char magic[sizeof kHalfStepMagic] = {0};
  HalfStepVelocities v;
  std::int64_t atoms = 0;
  in.read(magic, sizeof magic);
  in.read(reinterpret_cast<char*>(&v.step), sizeof v.step);
  in.read(reinterpret_cast<char*>(&atoms), sizeof atoms);
  if (!in || std::memcmp(magic, kHalfStepMagic, sizeof magic) != 0) {
    fail(file, "not a half-step velocity file of this worker (no rheo-vhalf/1 header)");
  }
  if (atoms != expected_atoms) {
    fail(file, "holds " + std::to_string(atoms) + " atoms, the job has " +
                   std::to_string(expected_atoms));
  }
  if (v.step != expected_step) {
    fail(file, "is of step " + std::to_string(v.step) + ", the checkpoint of step " +
                   std::to_string(expected_step));
  }
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  const auto expected_size = kHeaderBytes + static_cast<std::uintmax_t>(3 * atoms) * sizeof(double);
  if (ec || size != expected_size) {
    fail(file, std::to_string(size) + " bytes, expected " + std::to_string(expected_size) +
                   " (truncated or padded)");
  }
  v.by_atom_id.resize(static_cast<std::size_t>(3 * atoms));
  in.read(reinterpret_cast<char*>(v.by_atom_id.data()),
          static_cast<std::streamsize>(v.by_atom_id.size() * sizeof(double)));
  if (!in) fail(file, "read failed");
  for (std::size_t i = 0; i < v.by_atom_id.size(); ++i) {
    if (!std::isfinite(v.by_atom_id[i])) {
      fail(file, "non-finite velocity of atom ID " + std::to_string(i / 3 + 1));
    }
  }
  return v;
}

}  // namespace rheo::worker
