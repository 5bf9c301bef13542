#pragma once
// The half-step velocities v(n - 1/2) that LAMMPS's velocity Verlet used for the forces of step
// n. A restart file holds x(n) and v(n) only; the dashpot force of gran/hooke depends on the
// velocity, so a resumed run whose setup recomputes the forces from v(n) starts from forces
// (and a virial, hence a barostat force) other than the uninterrupted run's. Handing setup
// v(n - 1/2) instead, then putting v(n) back before the first step, reproduces them to
// round-off (docs/physics.md, "Checkpoints and resumes").
//
// File format (checkpoint-STEP.vhalf, native byte order, written only by this worker):
//   the 16 bytes of kHalfStepMagic, int64 step, int64 atoms, then 3 * atoms doubles:
//   vx vy vz of atom ID 1, then of atom ID 2, ...
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace rheo::worker {

inline constexpr char kHalfStepMagic[16] = "rheo-vhalf/1\0\0\0";

struct HalfStepVelocities {
  std::int64_t step = 0;
  std::vector<double> by_atom_id;  ///< 3 values per atom, atom ID k at index 3 * (k - 1)
  std::int64_t atoms() const { return static_cast<std::int64_t>(by_atom_id.size() / 3); }
};

/// Writes V to FILE atomically and durably (rheo/util/atomic_file.hpp). Throws
/// std::runtime_error (std::system_error) naming FILE.
void write_half_step_file(const std::filesystem::path& file, const HalfStepVelocities& v);

/// Reads FILE. Throws std::runtime_error naming FILE and what is wrong (missing, not this
/// format, another atom count or step than expected, truncated, non-finite values).
HalfStepVelocities read_half_step_file(const std::filesystem::path& file,
                                       std::int64_t expected_atoms, std::int64_t expected_step);

}  // namespace rheo::worker
