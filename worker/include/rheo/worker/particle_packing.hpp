#pragma once
// Initial configuration: random sequential addition (RSA) of non-overlapping polydisperse
// spheres in a cubic, fully periodic box at a given volume fraction. Seeded and reproducible
// on every platform (own RNG arithmetic, no std:: distributions).
#include <cstdint>
#include <filesystem>
#include <vector>

namespace rheo::worker {

struct Sphere {
  double x = 0, y = 0, z = 0;
  double diameter = 0;
};

struct Packing {
  double box_length = 0;  ///< side of the cubic box [0, L)^3
  std::vector<Sphere> spheres;
  double sum_d3() const;
  double mean_diameter() const;
};

struct PackingRequest {
  std::int64_t count = 0;  ///< number of spheres, >= 1
  double d_min = 0.9;      ///< diameters uniform in [d_min, d_max]
  double d_max = 1.1;
  double volume_fraction = 0.05;  ///< target phi_0 = (pi/6) sum d^3 / L^3, in (0, 0.3]
  std::uint64_t seed = 1;
  std::int64_t max_attempts_per_sphere = 100000;
};

/// Places the spheres. The box side is chosen from the drawn diameters so that the volume
/// fraction is exactly `volume_fraction`. No two spheres overlap under the minimum-image
/// convention. Same request -> same packing, bit for bit.
/// Throws std::invalid_argument for a bad request and std::runtime_error when a sphere cannot
/// be placed within max_attempts_per_sphere.
Packing pack_spheres(const PackingRequest& request);

/// Smallest surface gap (centre distance - (d_i + d_j)/2) over all pairs under minimum image;
/// O(N^2), for tests and sanity checks of small packings.
double smallest_gap(const Packing& packing);

/// Writes a LAMMPS data file (atom_style sphere, one atom type, triclinic box with zero tilts)
/// with every sphere at DENSITY (mass = density pi d^3 / 6). Throws std::runtime_error on I/O
/// failure.
void write_lammps_data(const std::filesystem::path& file, const Packing& packing, double density);

}  // namespace rheo::worker
