#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "rheo/worker/particle_packing.hpp"

namespace rheo::worker {
namespace {

PackingRequest request(std::int64_t count, double phi, std::uint64_t seed) {
  PackingRequest r;
  r.count = count;
  r.volume_fraction = phi;
  r.seed = seed;
  return r;
}

TEST(ParticlePacking, NoOverlapsAndRequestedVolumeFraction) {
  for (double phi : {0.05, 0.2}) {
    const Packing p = pack_spheres(request(500, phi, 42));
    ASSERT_EQ(p.spheres.size(), 500u);
    EXPECT_GE(smallest_gap(p), 0.0) << "phi " << phi;
    const double volume = p.box_length * p.box_length * p.box_length;
    EXPECT_NEAR(std::numbers::pi / 6.0 * p.sum_d3() / volume, phi, 1e-12);
    for (const auto& s : p.spheres) {
      EXPECT_GE(s.x, 0.0);
      EXPECT_LT(s.x, p.box_length);
      EXPECT_GE(s.diameter, 0.9);
      EXPECT_LE(s.diameter, 1.1);
    }
  }
}

TEST(ParticlePacking, DiametersSpanTheUniformRange) {
  const Packing p = pack_spheres(request(2000, 0.05, 1));
  EXPECT_NEAR(p.mean_diameter(), 1.0, 0.01);
  double lo = 2, hi = 0;
  for (const auto& s : p.spheres) {
    lo = std::min(lo, s.diameter);
    hi = std::max(hi, s.diameter);
  }
  EXPECT_LT(lo, 0.91);
  EXPECT_GT(hi, 1.09);
}

TEST(ParticlePacking, ReproducibleBySeed) {
  const Packing a = pack_spheres(request(300, 0.05, 7));
  const Packing b = pack_spheres(request(300, 0.05, 7));
  const Packing c = pack_spheres(request(300, 0.05, 8));
  ASSERT_EQ(a.spheres.size(), b.spheres.size());
  EXPECT_EQ(a.box_length, b.box_length);
  for (std::size_t i = 0; i < a.spheres.size(); ++i) {
    EXPECT_EQ(a.spheres[i].x, b.spheres[i].x);
    EXPECT_EQ(a.spheres[i].diameter, b.spheres[i].diameter);
  }
  EXPECT_NE(a.spheres[0].x, c.spheres[0].x);
}

TEST(ParticlePacking, TinySystemsAndBadRequests) {
  const Packing two = pack_spheres(request(2, 0.05, 3));
  EXPECT_EQ(two.spheres.size(), 2u);
  EXPECT_GE(smallest_gap(two), 0.0);
  EXPECT_THROW(pack_spheres(request(0, 0.05, 1)), std::invalid_argument);
  EXPECT_THROW(pack_spheres(request(10, 0.5, 1)), std::invalid_argument);
  PackingRequest impossible = request(50, 0.3, 1);
  impossible.max_attempts_per_sphere = 1;
  EXPECT_THROW(pack_spheres(impossible), std::runtime_error);
}

TEST(ParticlePacking, DataFileListsEveryAtomWithDensity) {
  const Packing p = pack_spheres(request(20, 0.05, 5));
  const auto file = std::filesystem::temp_directory_path() / "rheo_particle_packing_test.data";
  write_lammps_data(file, p, 1.91);
  std::ifstream in(file);
  std::string line;
  int atoms = 0;
  bool in_atoms = false, saw_tilt = false;
  while (std::getline(in, line)) {
    if (line.find("xy xz yz") != std::string::npos) saw_tilt = true;
    if (line.starts_with("Atoms")) {
      in_atoms = true;
      continue;
    }
    if (in_atoms && !line.empty()) {
      ++atoms;
      EXPECT_NE(line.find(" 1.9099999999999999 "), std::string::npos) << line;
    }
  }
  EXPECT_TRUE(saw_tilt);
  EXPECT_EQ(atoms, 20);
  std::filesystem::remove(file);
}

}  // namespace
}  // namespace rheo::worker
