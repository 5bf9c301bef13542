// Writes the worker's exact protocol for a job as a plain LAMMPS input script, for the speed
// benchmark: worker_lmp_input JOB.json OUTDIR STEPS [THERMO_EVERY]
// OUTDIR gets initial.data (same placement as the worker) and in.lammps (the worker's setup
// commands, then `run STEPS`; with THERMO_EVERY > 0 the observables the worker samples are
// printed every THERMO_EVERY steps, which is what makes LAMMPS evaluate them like the worker).
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

#include "rheo/job_spec.hpp"
#include "rheo/worker/lammps_input.hpp"
#include "rheo/worker/particle_packing.hpp"

int main(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << "usage: worker_lmp_input JOB.json OUTDIR STEPS [THERMO_EVERY]\n";
    return 2;
  }
  try {
    const rheo::JobSpec spec = rheo::load_job_spec(argv[1]);
    const std::filesystem::path out = argv[2];
    const long steps = std::atol(argv[3]);
    const long every = argc > 4 ? std::atol(argv[4]) : 0;
    std::filesystem::create_directories(out);
    rheo::worker::PackingRequest request;
    request.count = spec.N;
    request.d_min = spec.protocol.d_min;
    request.d_max = spec.protocol.d_max;
    request.volume_fraction = spec.protocol.phi_0;
    request.seed = spec.seed;
    const auto packing = rheo::worker::pack_spheres(request);
    rheo::worker::write_lammps_data(out / "initial.data", packing, spec.protocol.rho_p);
    std::ofstream script(out / "in.lammps");
    for (const auto& c : rheo::worker::fresh_start_commands(spec, out / "initial.data")) {
      script << c << "\n";
    }
    if (every > 0) {
      script << "thermo_style custom step atoms press vol pxx pyy pzz pxy pxz pyz c_"
             << rheo::worker::kContactSumCompute << " c_" << rheo::worker::kFabricCompute
             << "[*] c_" << rheo::worker::kKineticCompute << " lx ly lz xy xz yz\n";
      // Round-trip digits: the thermo lines can then be compared with series.csv bit for bit
      // (bench/validation/compare_lmp.py).
      script << "thermo_modify format float %.17g\n";
      script << "thermo " << every << "\n";
    }
    script << "run " << steps << "\n";
  } catch (const std::exception& e) {
    std::cerr << "worker_lmp_input: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
