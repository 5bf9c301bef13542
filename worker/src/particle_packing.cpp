#include "rheo/worker/particle_packing.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace rheo::worker {
namespace {

/// splitmix64-seeded xoshiro256**: fully specified, so packings are portable.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) {
    for (auto& s : state_) s = splitmix(seed);
  }
  std::uint64_t next() {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static std::uint64_t splitmix(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  std::uint64_t state_[4]{};
};

double minimum_image(double d, double length) {
  return d - length * std::nearbyint(d / length);
}

/// Cubic cell list over [0, L)^3 with cells at least `min_cell` wide.
class CellList {
 public:
  CellList(double box_length, double min_cell)
      : length_(box_length),
        cells_per_side_(std::max<std::int64_t>(
            1, static_cast<std::int64_t>(std::floor(box_length / min_cell)))),
        heads_(static_cast<std::size_t>(cells_per_side_ * cells_per_side_ * cells_per_side_), -1) {}

  std::int64_t side() const { return cells_per_side_; }
  std::int64_t coordinate(double x) const {
    auto c =
        static_cast<std::int64_t>(std::floor(x / length_ * static_cast<double>(cells_per_side_)));
    return std::clamp<std::int64_t>(c, 0, cells_per_side_ - 1);
  }
  std::size_t index(std::int64_t cx, std::int64_t cy, std::int64_t cz) const {
    auto wrap = [this](std::int64_t c) {
      return ((c % cells_per_side_) + cells_per_side_) % cells_per_side_;
    };
    return static_cast<std::size_t>((wrap(cx) * cells_per_side_ + wrap(cy)) * cells_per_side_ +
                                    wrap(cz));
  }
  void insert(std::size_t cell, std::int64_t sphere) {
    next_.push_back(heads_[cell]);
    heads_[cell] = sphere;
  }
  std::int64_t head(std::size_t cell) const { return heads_[cell]; }
  std::int64_t next(std::int64_t sphere) const { return next_[static_cast<std::size_t>(sphere)]; }

 private:
  double length_;
  std::int64_t cells_per_side_;
  std::vector<std::int64_t> heads_;
  std::vector<std::int64_t> next_;
};

}  // namespace

double Packing::sum_d3() const {
  double sum = 0;
  for (const auto& s : spheres) sum += s.diameter * s.diameter * s.diameter;
  return sum;
}

double Packing::mean_diameter() const {
  if (spheres.empty()) return 0;
  double sum = 0;
  for (const auto& s : spheres) sum += s.diameter;
  return sum / static_cast<double>(spheres.size());
}

Packing pack_spheres(const PackingRequest& request) {
  if (request.count < 1) throw std::invalid_argument("particle packing: count must be >= 1");
  if (!(request.d_min > 0) || !(request.d_max >= request.d_min)) {
    throw std::invalid_argument("particle packing: need 0 < d_min <= d_max");
  }
  if (!(request.volume_fraction > 0) || request.volume_fraction > 0.3) {
    throw std::invalid_argument("particle packing: volume fraction must be in (0, 0.3]");
  }
  Rng rng(request.seed);
  Packing packing;
  const auto n = static_cast<std::size_t>(request.count);
  std::vector<double> diameters(n);
  double sum_d3 = 0;
  for (auto& d : diameters) {
    d = request.d_min + (request.d_max - request.d_min) * rng.uniform();
    sum_d3 += d * d * d;
  }
  const double volume = std::numbers::pi / 6.0 * sum_d3 / request.volume_fraction;
  const double length = std::cbrt(volume);
  packing.box_length = length;
  packing.spheres.reserve(n);

  // Any overlapping pair has centre distance < d_max, so neighbours lie in adjacent cells.
  CellList cells(length, request.d_max);
  const std::int64_t reach = cells.side() >= 3 ? 1 : 0;  // tiny boxes: one cell, scan all
  for (std::size_t i = 0; i < n; ++i) {
    const double d = diameters[i];
    bool placed = false;
    for (std::int64_t attempt = 0; attempt < request.max_attempts_per_sphere && !placed;
         ++attempt) {
      Sphere s{rng.uniform() * length, rng.uniform() * length, rng.uniform() * length, d};
      const auto cx = cells.coordinate(s.x), cy = cells.coordinate(s.y), cz = cells.coordinate(s.z);
      bool overlaps = false;
      for (std::int64_t ix = -reach; ix <= reach && !overlaps; ++ix) {
        for (std::int64_t iy = -reach; iy <= reach && !overlaps; ++iy) {
          for (std::int64_t iz = -reach; iz <= reach && !overlaps; ++iz) {
            for (auto j = cells.head(cells.index(cx + ix, cy + iy, cz + iz)); j >= 0;
                 j = cells.next(j)) {
              const Sphere& o = packing.spheres[static_cast<std::size_t>(j)];
              const double dx = minimum_image(s.x - o.x, length);
              const double dy = minimum_image(s.y - o.y, length);
              const double dz = minimum_image(s.z - o.z, length);
              const double contact = 0.5 * (s.diameter + o.diameter);
              if (dx * dx + dy * dy + dz * dz < contact * contact) {
                overlaps = true;
                break;
              }
            }
          }
        }
      }
      if (!overlaps) {
        cells.insert(cells.index(cx, cy, cz), static_cast<std::int64_t>(packing.spheres.size()));
        packing.spheres.push_back(s);
        placed = true;
      }
    }
    if (!placed) {
      throw std::runtime_error("particle packing: could not place sphere " + std::to_string(i + 1) +
                               " of " + std::to_string(n) + " after " +
                               std::to_string(request.max_attempts_per_sphere) + " attempts");
    }
  }
  return packing;
}

double smallest_gap(const Packing& packing) {
  double best = std::numeric_limits<double>::infinity();
  const double length = packing.box_length;
  for (std::size_t i = 0; i < packing.spheres.size(); ++i) {
    for (std::size_t j = i + 1; j < packing.spheres.size(); ++j) {
      const auto& a = packing.spheres[i];
      const auto& b = packing.spheres[j];
      const double dx = minimum_image(a.x - b.x, length);
      const double dy = minimum_image(a.y - b.y, length);
      const double dz = minimum_image(a.z - b.z, length);
      best =
          std::min(best, std::sqrt(dx * dx + dy * dy + dz * dz) - 0.5 * (a.diameter + b.diameter));
    }
  }
  return best;
}

void write_lammps_data(const std::filesystem::path& file, const Packing& packing, double density) {
  std::FILE* out = std::fopen(file.c_str(), "w");
  if (out == nullptr) throw std::runtime_error(file.string() + ": cannot open for writing");
  const double length = packing.box_length;
  std::fprintf(out, "rheosweep-worker initial packing (random sequential addition)\n\n");
  std::fprintf(out, "%zu atoms\n1 atom types\n\n", packing.spheres.size());
  std::fprintf(out, "0 %.17g xlo xhi\n0 %.17g ylo yhi\n0 %.17g zlo zhi\n0 0 0 xy xz yz\n\n", length,
               length, length);
  std::fprintf(out, "Atoms # sphere\n\n");
  std::size_t id = 1;
  for (const auto& s : packing.spheres) {
    std::fprintf(out, "%zu 1 %.17g %.17g %.17g %.17g %.17g 0 0 0\n", id++, s.diameter, density, s.x,
                 s.y, s.z);
  }
  const bool ok = std::fflush(out) == 0;
  if (std::fclose(out) != 0 || !ok) throw std::runtime_error(file.string() + ": write failed");
}

}  // namespace rheo::worker
