// The LAMMPS session (worker/src/lammps_session.hpp) on a real serial LAMMPS instance: a few
// free particles (no interaction, fix nve), so every velocity stays what it was set to.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "lammps_session.hpp"

namespace rheo::worker {
namespace {

constexpr std::int64_t kAtoms = 8;

Lammps free_particles() {
  return Lammps({"rheo-worker-test", "-screen", "none", "-nocite", "-log", "none"}, false);
}

void set_up_free_particles(Lammps& lammps) {
  lammps.commands({"units lj", "atom_style atomic", "boundary p p p",
                   "region box block 0 10 0 10 0 10", "create_box 1 box",
                   "create_atoms 1 random " + std::to_string(kAtoms) + " 12345 box", "mass 1 1.0",
                   "velocity all create 1.0 4928 loop geom", "pair_style zero 1.0",
                   "pair_coeff * *", "fix integrate all nve", "timestep 0.001"});
}

TEST(LammpsSession, VelocitiesByAtomIdRoundTrip) {
  Lammps lammps = free_particles();
  set_up_free_particles(lammps);
  EXPECT_GT(lammps.version(), 20000000);
  EXPECT_EQ(lammps.local_atoms(), kAtoms);
  std::vector<double> v = lammps.velocities_by_id(kAtoms);
  ASSERT_EQ(v.size(), 3u * kAtoms);
  for (std::size_t k = 0; k < v.size(); ++k) v[k] = 0.25 * static_cast<double>(k);
  lammps.set_velocities_by_id(v);
  EXPECT_EQ(lammps.velocities_by_id(kAtoms), v);
  lammps.command("run 5");
  EXPECT_EQ(lammps.step(), 5);
  EXPECT_EQ(lammps.velocities_by_id(kAtoms), v);  // free particles keep their velocities
}

TEST(LammpsSession, HalfStepCaptureTakesTheVelocitiesOfTheStepAskedForOnly) {
  Lammps lammps = free_particles();
  set_up_free_particles(lammps);
  const std::vector<double> before = lammps.velocities_by_id(kAtoms);
  HalfStepCapture capture(lammps, kAtoms);
  const Comm serial;
  capture.capture_at(10);
  lammps.command("run 10");
  EXPECT_FALSE(capture.gathered(9, serial).has_value());
  const auto at_10 = capture.gathered(10, serial);
  ASSERT_TRUE(at_10.has_value());
  EXPECT_EQ(at_10->step, 10);
  EXPECT_EQ(at_10->by_atom_id, before);  // the fix adds no force: v(n - 1/2) = v(n) here
  EXPECT_EQ(lammps.velocities_by_id(kAtoms), before);

  lammps.command("run 5");  // no capture asked for at step 15
  EXPECT_FALSE(capture.gathered(15, serial).has_value());
}

}  // namespace
}  // namespace rheo::worker
