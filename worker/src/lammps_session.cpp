#include "lammps_session.hpp"

#define LAMMPS_LIB_MPI 1
#include <lammps/library.h>
#include <mpi.h>

#include <utility>

#include "rheo/worker/lammps_input.hpp"
#include "worker_error.hpp"

namespace rheo::worker {
namespace {

/// OUT = the 3-vectors V of the N local atoms with IDS, by atom ID (3 values per ID of the
/// ATOMS, zero for atoms other ranks own).
void copy_by_id(int n, const int* ids, double* const* v, std::int64_t atoms,
                std::vector<double>& out) {
  out.assign(static_cast<std::size_t>(3 * atoms), 0.0);
  for (int i = 0; i < n; ++i) {
    const auto k = 3 * static_cast<std::size_t>(ids[i] - 1);
    out[k] = v[i][0];
    out[k + 1] = v[i][1];
    out[k + 2] = v[i][2];
  }
}

}  // namespace

// ---- Comm ----------------------------------------------------------------------------------

void Comm::broadcast(int& value) const {
  if (use_mpi) MPI_Bcast(&value, 1, MPI_INT, 0, MPI_COMM_WORLD);
}

void Comm::barrier() const {
  if (use_mpi) MPI_Barrier(MPI_COMM_WORLD);
}

void Comm::sum_to_rank0(std::vector<double>& values) const {
  if (!use_mpi) return;
  std::vector<double> total(rank == 0 ? values.size() : 0);
  MPI_Reduce(values.data(), rank == 0 ? total.data() : nullptr, static_cast<int>(values.size()),
             MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD);
  if (rank == 0) values = std::move(total);
}

// ---- Lammps --------------------------------------------------------------------------------

Lammps::Lammps(const std::vector<std::string>& args, bool use_mpi) {
  std::vector<char*> argv;
  storage_ = args;
  for (auto& a : storage_) argv.push_back(a.data());
  const int argc = static_cast<int>(argv.size());
  handle_ = use_mpi ? lammps_open(argc, argv.data(), MPI_COMM_WORLD, nullptr)
                    : lammps_open_no_mpi(argc, argv.data(), nullptr);
  if (handle_ == nullptr) throw WorkerError("lammps", "lammps_open failed");
}

Lammps::~Lammps() {
  lammps_close(handle_);
}

void Lammps::command(const std::string& line) {
  lammps_command(handle_, line.c_str());
}

void Lammps::commands(const std::vector<std::string>& lines) {
  for (const auto& l : lines) command(l);
}

int Lammps::version() {
  return lammps_version(handle_);
}

int Lammps::local_atoms() {
  return lammps_extract_setting(handle_, "nlocal");
}

const int* Lammps::atom_ids() {
  return static_cast<const int*>(lammps_extract_atom(handle_, "id"));
}

double** Lammps::velocities() {
  return static_cast<double**>(lammps_extract_atom(handle_, "v"));
}

std::vector<double> Lammps::velocities_by_id(std::int64_t atoms) {
  std::vector<double> out;
  copy_by_id(local_atoms(), atom_ids(), velocities(), atoms, out);
  return out;
}

void Lammps::set_velocities_by_id(const std::vector<double>& by_id) {
  const int n = local_atoms();
  const int* id = atom_ids();
  double** v = velocities();
  for (int i = 0; i < n; ++i) {
    const auto k = 3 * static_cast<std::size_t>(id[i] - 1);
    v[i][0] = by_id[k];
    v[i][1] = by_id[k + 1];
    v[i][2] = by_id[k + 2];
  }
}

std::int64_t Lammps::step() {
  return *static_cast<std::int64_t*>(lammps_extract_global(handle_, "ntimestep"));
}

RawState Lammps::read_state(double dt) {
  RawState raw;
  raw.step = step();
  raw.time = static_cast<double>(raw.step) * dt;
  double lo[3], hi[3], xy = 0, yz = 0, xz = 0;
  int periodic[3], box_change = 0;
  lammps_extract_box(handle_, lo, hi, &xy, &yz, &xz, periodic, &box_change);
  raw.cell = Cell{hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], xy, xz, yz};
  const auto* pressure = static_cast<double*>(
      lammps_extract_compute(handle_, kStressFixPressure, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR));
  if (pressure == nullptr) throw WorkerError("internal", "no pressure tensor from fix nph");
  for (int i = 0; i < 6; ++i) raw.pressure[static_cast<std::size_t>(i)] = pressure[i];
  raw.contact_sum = global_scalar(kContactSumCompute);
  const auto* fabric = static_cast<double*>(
      lammps_extract_compute(handle_, kFabricCompute, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR));
  if (fabric == nullptr) throw WorkerError("internal", "no vector from compute fabric");
  for (int i = 0; i < 6; ++i) raw.fabric[static_cast<std::size_t>(i)] = fabric[i];
  raw.kinetic_energy = global_scalar(kKineticCompute);
  raw.atoms = lammps_get_natoms(handle_);
  return raw;
}

std::vector<std::string> Lammps::packages() {
  std::vector<std::string> out;
  char name[256];
  for (int i = 0; i < lammps_config_package_count(); ++i) {
    if (lammps_config_package_name(i, name, sizeof name)) out.emplace_back(name);
  }
  return out;
}

double Lammps::global_scalar(const char* id) {
  const auto* v =
      static_cast<double*>(lammps_extract_compute(handle_, id, LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR));
  if (v == nullptr) throw WorkerError("internal", std::string("no scalar from compute ") + id);
  return *v;
}

// ---- HalfStepCapture -----------------------------------------------------------------------

HalfStepCapture::HalfStepCapture(Lammps& lammps, std::int64_t atoms)
    : lammps_(lammps), atoms_(atoms) {
  lammps_.command(std::string("fix ") + kFix + " all external pf/callback 1 " +
                  std::to_string(kApplyEvery));
  lammps_.command(std::string("fix_modify ") + kFix + " energy no virial no");
  lammps_set_fix_external_callback(lammps_.handle(), kFix, &HalfStepCapture::on_forces, this);
}

std::optional<HalfStepVelocities> HalfStepCapture::gathered(std::int64_t step, const Comm& comm) {
  int ok = captured_step_ == step ? 1 : 0;
  if (comm.use_mpi) MPI_Allreduce(MPI_IN_PLACE, &ok, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  if (ok == 0) return std::nullopt;
  HalfStepVelocities out;
  out.step = step;
  out.by_atom_id = by_id_;
  comm.sum_to_rank0(out.by_atom_id);
  return out;
}

void HalfStepCapture::on_forces(void* self, std::int64_t step, int nlocal, int* ids, double** /*x*/,
                                double** fexternal) {
  auto* capture = static_cast<HalfStepCapture*>(self);
  if (step % kApplyEvery == 0) {
    for (int i = 0; i < nlocal; ++i) fexternal[i][0] = fexternal[i][1] = fexternal[i][2] = 0.0;
  }
  if (step != capture->at_step_) return;
  copy_by_id(nlocal, ids, capture->lammps_.velocities(), capture->atoms_, capture->by_id_);
  capture->captured_step_ = step;
}

}  // namespace rheo::worker
