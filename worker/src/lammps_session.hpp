#pragma once
// The LAMMPS instance of a run on its MPI ranks: the few library calls the worker needs, the
// collectives between its ranks, and the capture of the half-step velocities a checkpoint
// stores (rheo/worker/half_step_velocities.hpp).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rheo/worker/half_step_velocities.hpp"
#include "rheo/worker/sample.hpp"

namespace rheo::worker {

/// MPI collectives that degrade to no-ops in a serial run.
struct Comm {
  bool use_mpi = false;
  int rank = 0;
  int size = 1;
  void broadcast(int& value) const;
  void barrier() const;
  /// Rank 0 receives the element-wise sum of VALUES over the ranks (exact where only one rank
  /// holds a non-zero value, as for per-atom arrays filled by each atom's owner).
  void sum_to_rank0(std::vector<double>& values) const;
};

/// The LAMMPS instance (RAII) with the few calls the worker needs. Throws WorkerError kind
/// "lammps" when LAMMPS cannot be opened, kind "internal" when a compute the protocol defines
/// is missing.
class Lammps {
 public:
  /// ARGS: LAMMPS's command line (ARGS[0] the program name); USE_MPI: on MPI_COMM_WORLD, else
  /// serial.
  Lammps(const std::vector<std::string>& args, bool use_mpi);
  Lammps(const Lammps&) = delete;
  Lammps& operator=(const Lammps&) = delete;
  ~Lammps();

  void command(const std::string& line);
  void commands(const std::vector<std::string>& lines);
  int version();
  void* handle() { return handle_; }

  /// The local atoms' IDs and velocities (LAMMPS's own arrays: valid until the next command).
  int local_atoms();
  const int* atom_ids();
  double** velocities();

  /// The local atoms' velocities by atom ID (3 per atom, zero for atoms of other ranks).
  std::vector<double> velocities_by_id(std::int64_t atoms);
  /// Sets the local atoms' velocities from BY_ID (3 per atom ID, as velocities_by_id).
  void set_velocities_by_id(const std::vector<double>& by_id);

  std::int64_t step();
  /// The sample's raw state: box, fix nph's pressure tensor, the protocol's computes
  /// (rheo/worker/lammps_input.hpp), atom count; DT converts the step to time.
  RawState read_state(double dt);
  /// The packages this LAMMPS was built with.
  std::vector<std::string> packages();

 private:
  double global_scalar(const char* id);
  std::vector<std::string> storage_;
  void* handle_ = nullptr;
};

/// Copies the half-step velocities v(n - 1/2) of the local atoms at the force stage of one
/// chosen step n (rheo/worker/half_step_velocities.hpp says why a resume needs them). LAMMPS's
/// fix external calls back after the forces of every step; the copy is made only at the step
/// asked for, the end of each sampling chunk. The fix applies its (zero) forces only on steps
/// that are multiples of kApplyEvery, and contributes no energy or virial: the trajectory is
/// bit for bit the one without it.
class HalfStepCapture {
 public:
  static constexpr const char* kFix = "rheo_vhalf";
  static constexpr std::int64_t kApplyEvery = 2147483647;

  /// Defines the fix in LAMMPS, which must outlive this capture; ATOMS: the global atom count.
  HalfStepCapture(Lammps& lammps, std::int64_t atoms);
  HalfStepCapture(const HalfStepCapture&) = delete;
  HalfStepCapture& operator=(const HalfStepCapture&) = delete;

  void capture_at(std::int64_t step) { at_step_ = step; }

  /// Collective: the velocities captured at STEP, complete on rank 0; nullopt (on every rank)
  /// when the last capture was not at STEP.
  std::optional<HalfStepVelocities> gathered(std::int64_t step, const Comm& comm);

 private:
  static void on_forces(void* self, std::int64_t step, int nlocal, int* ids, double** x,
                        double** fexternal);

  Lammps& lammps_;
  std::int64_t atoms_;
  std::int64_t at_step_ = -1;
  std::int64_t captured_step_ = -1;
  std::vector<double> by_id_;
};

}  // namespace rheo::worker
