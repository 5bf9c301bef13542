#include "rheo/worker/worker.hpp"

#define LAMMPS_LIB_MPI 1
#include <lammps/library.h>
#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "rheo/jamming.hpp"
#include "rheo/job_spec.hpp"
#include "rheo/protocol.hpp"
#include "rheo/run_analysis.hpp"
#include "rheo/series_format.hpp"
#include "rheo/start_gate.hpp"
#include "rheo/util/atomic_file.hpp"
#include "rheo/worker/half_step_velocities.hpp"
#include "rheo/worker/lammps_input.hpp"
#include "rheo/worker/placement.hpp"
#include "rheo/worker/run_monitor.hpp"
#include "rheo/worker/series_file.hpp"

namespace rheo::worker {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

constexpr const char* kCheckpointFormat = "rheosweep.worker-checkpoint/1";

// ---- process-wide state used by the signal and atexit handlers ----------------------------

std::atomic<int> g_stop_signal{0};

void on_stop_signal(int signal) {
  g_stop_signal.store(signal);
}

/// While armed, an exit() from inside LAMMPS (its error path: no C++ exceptions in Debian's
/// build) is turned into an `error` event carrying LAMMPS's message from the job's log.
struct ExitReporter {
  bool armed = false;
  bool emits = true;  ///< rank 0
  char log_file[4096] = {0};
  /// Set while LAMMPS reads this restart file: an error then is the checkpoint's (kind
  /// "checkpoint", the message names the file), so the orchestrator starts the job afresh.
  char restart_file[4096] = {0};
};
ExitReporter g_exit_reporter;

/// The `error` line written when LAMMPS crashes (SIGSEGV, SIGBUS, SIGFPE, SIGILL, or SIGABRT
/// from an uncaught std::bad_alloc) while reading a restart file: a restart file that passed the
/// cheap checks but is garbage inside ends as an unusable checkpoint, not as a crash.
char g_crash_line[8192];
std::size_t g_crash_line_size = 0;

void on_crash_reading_restart(int) {
  if (g_crash_line_size > 0 && ::write(STDOUT_FILENO, g_crash_line, g_crash_line_size) < 0) {
    // nothing more can be done inside a signal handler
  }
  ::_exit(kExitFailed);
}

/// SIGTERM/SIGINT while LAMMPS reads a restart file: garbage can keep read_restart looping, and
/// there is nothing to checkpoint yet, so the signal ends the process as by default (the
/// checkpoint on disk is untouched) instead of waiting for a sample that never comes.
void on_stop_reading_restart(int signal) {
  ::signal(signal, SIG_DFL);
  ::raise(signal);
}

void emit_line(EventType type, const json& fields) {
  const std::string line = encode_event(type, fields) + "\n";
  std::fwrite(line.data(), 1, line.size(), stdout);
  std::fflush(stdout);
}

}  // namespace

void report_exit_inside_lammps() {
  if (!g_exit_reporter.armed || !g_exit_reporter.emits) return;
  g_exit_reporter.armed = false;
  g_crash_line_size = 0;  // an abort() after this report must not add a second error line
  std::string message = lammps_error_from_log(g_exit_reporter.log_file);
  if (message.empty()) {
    message = "LAMMPS ended the process without an ERROR line in " +
              std::string(g_exit_reporter.log_file);
  }
  const bool reading_restart = g_exit_reporter.restart_file[0] != '\0';
  if (reading_restart) {
    message = std::string(g_exit_reporter.restart_file) +
              ": unusable checkpoint: LAMMPS cannot read the restart file: " + message;
  }
  emit_line(EventType::error,
            {{"message", message}, {"kind", reading_restart ? "checkpoint" : "lammps"}});
}

}  // namespace rheo::worker

/// LAMMPS's per-rank errors (error->one: neighbor list overflow, ...) end in MPI_Abort, which
/// skips atexit handlers. This definition interposes the MPI library's (the executable's symbol
/// wins for calls from liblammps) so that such an error, too, becomes an `error` event with
/// LAMMPS's message; then it aborts through the profiling interface as MPI_Abort would.
extern "C" int MPI_Abort(MPI_Comm comm, int errorcode) {
  std::fflush(nullptr);  // LAMMPS's log stream holds the ERROR line
  rheo::worker::report_exit_inside_lammps();
  return PMPI_Abort(comm, errorcode);
}

namespace rheo::worker {
namespace {

// ---- small helpers -----------------------------------------------------------------------

class Emitter {
 public:
  explicit Emitter(bool active) : active_(active) {}
  void operator()(EventType type, const json& fields) const {
    if (active_) emit_line(type, fields);
  }
  bool active() const { return active_; }

 private:
  bool active_;
};

json cell_to_json(const Cell& c) {
  return {{"lx", c.lx}, {"ly", c.ly}, {"lz", c.lz}, {"xy", c.xy}, {"xz", c.xz}, {"yz", c.yz}};
}

Cell cell_from_json(const json& j) {
  return Cell{j.at("lx").get<double>(), j.at("ly").get<double>(), j.at("lz").get<double>(),
              j.at("xy").get<double>(), j.at("xz").get<double>(), j.at("yz").get<double>()};
}

/// A double for JSON: NaN and infinities become null.
json finite_or_null(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

/// Fails (WorkerError) with a protocol error kind.
class WorkerError : public std::runtime_error {
 public:
  WorkerError(std::string kind, const std::string& message)
      : std::runtime_error(message), kind_(std::move(kind)) {}
  const std::string& kind() const { return kind_; }

 private:
  std::string kind_;
};

/// While alive, LAMMPS is reading RESTART: its errors and crashes are reported as an unusable
/// checkpoint naming RESTART (kind "checkpoint"; a crash exits 1 after the `error` line), and
/// SIGTERM/SIGINT kill the process at once (on_stop_reading_restart).
class RestartReadGuard {
 public:
  RestartReadGuard(const fs::path& restart, bool emits) {
    std::snprintf(g_exit_reporter.restart_file, sizeof g_exit_reporter.restart_file, "%s",
                  restart.c_str());
    const std::string line =
        emits ? encode_event(EventType::error,
                             {{"message", restart.string() +
                                              ": unusable checkpoint: LAMMPS crashed reading the "
                                              "restart file"},
                              {"kind", "checkpoint"}}) +
                    "\n"
              : std::string();
    g_crash_line_size = std::min(line.size(), sizeof g_crash_line);
    std::memcpy(g_crash_line, line.data(), g_crash_line_size);
    struct sigaction crash {};
    crash.sa_handler = on_crash_reading_restart;
    sigemptyset(&crash.sa_mask);
    struct sigaction stop {};
    stop.sa_handler = on_stop_reading_restart;
    sigemptyset(&stop.sa_mask);
    for (std::size_t i = 0; i < kSignals.size(); ++i) {
      const bool is_stop = kSignals[i] == SIGTERM || kSignals[i] == SIGINT;
      ::sigaction(kSignals[i], is_stop ? &stop : &crash, &old_[i]);
    }
  }
  RestartReadGuard(const RestartReadGuard&) = delete;
  RestartReadGuard& operator=(const RestartReadGuard&) = delete;
  ~RestartReadGuard() {
    for (std::size_t i = 0; i < kSignals.size(); ++i) ::sigaction(kSignals[i], &old_[i], nullptr);
    g_crash_line_size = 0;
    g_exit_reporter.restart_file[0] = '\0';
  }

 private:
  static constexpr std::array<int, 7> kSignals{SIGSEGV, SIGBUS,  SIGFPE, SIGILL,
                                               SIGABRT, SIGTERM, SIGINT};
  std::array<struct sigaction, 7> old_{};
};

bool directory_writable(const fs::path& dir) {
  return ::access(dir.c_str(), W_OK | X_OK) == 0;
}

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

/// The LAMMPS instance (RAII) with the few calls the worker needs.
class Lammps {
 public:
  Lammps(const std::vector<std::string>& args, bool use_mpi) {
    std::vector<char*> argv;
    storage_ = args;
    for (auto& a : storage_) argv.push_back(a.data());
    const int argc = static_cast<int>(argv.size());
    handle_ = use_mpi ? lammps_open(argc, argv.data(), MPI_COMM_WORLD, nullptr)
                      : lammps_open_no_mpi(argc, argv.data(), nullptr);
    if (handle_ == nullptr) throw WorkerError("lammps", "lammps_open failed");
  }
  Lammps(const Lammps&) = delete;
  Lammps& operator=(const Lammps&) = delete;
  ~Lammps() { lammps_close(handle_); }

  void command(const std::string& line) { lammps_command(handle_, line.c_str()); }
  void commands(const std::vector<std::string>& lines) {
    for (const auto& l : lines) command(l);
  }
  int version() { return lammps_version(handle_); }
  void* handle() { return handle_; }

  /// The local atoms' IDs and velocities (LAMMPS's own arrays: valid until the next command).
  int local_atoms() { return lammps_extract_setting(handle_, "nlocal"); }
  const int* atom_ids() { return static_cast<const int*>(lammps_extract_atom(handle_, "id")); }
  double** velocities() { return static_cast<double**>(lammps_extract_atom(handle_, "v")); }

  /// The local atoms' velocities by atom ID (3 per atom, zero for atoms of other ranks).
  std::vector<double> velocities_by_id(std::int64_t atoms) {
    std::vector<double> out;
    copy_by_id(local_atoms(), atom_ids(), velocities(), atoms, out);
    return out;
  }
  /// Sets the local atoms' velocities from BY_ID (3 per atom ID, as velocities_by_id).
  void set_velocities_by_id(const std::vector<double>& by_id) {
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

  std::int64_t step() {
    return *static_cast<std::int64_t*>(lammps_extract_global(handle_, "ntimestep"));
  }

  RawState read_state(double dt) {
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

  std::vector<std::string> packages() {
    std::vector<std::string> out;
    char name[256];
    for (int i = 0; i < lammps_config_package_count(); ++i) {
      if (lammps_config_package_name(i, name, sizeof name)) out.emplace_back(name);
    }
    return out;
  }

 private:
  double global_scalar(const char* id) {
    const auto* v = static_cast<double*>(
        lammps_extract_compute(handle_, id, LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR));
    if (v == nullptr) throw WorkerError("internal", std::string("no scalar from compute ") + id);
    return *v;
  }
  std::vector<std::string> storage_;
  void* handle_ = nullptr;
};

/// MPI collectives that degrade to no-ops in a serial run.
struct Comm {
  bool use_mpi = false;
  int rank = 0;
  int size = 1;
  void broadcast(int& value) const {
    if (use_mpi) MPI_Bcast(&value, 1, MPI_INT, 0, MPI_COMM_WORLD);
  }
  void barrier() const {
    if (use_mpi) MPI_Barrier(MPI_COMM_WORLD);
  }
  /// Rank 0 receives the element-wise sum of VALUES over the ranks (exact where only one rank
  /// holds a non-zero value, as for per-atom arrays filled by each atom's owner).
  void sum_to_rank0(std::vector<double>& values) const {
    if (!use_mpi) return;
    std::vector<double> total(rank == 0 ? values.size() : 0);
    MPI_Reduce(values.data(), rank == 0 ? total.data() : nullptr, static_cast<int>(values.size()),
               MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD);
    if (rank == 0) values = std::move(total);
  }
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

  HalfStepCapture(Lammps& lammps, std::int64_t atoms) : lammps_(lammps), atoms_(atoms) {
    lammps_.command(std::string("fix ") + kFix + " all external pf/callback 1 " +
                    std::to_string(kApplyEvery));
    lammps_.command(std::string("fix_modify ") + kFix + " energy no virial no");
    lammps_set_fix_external_callback(lammps_.handle(), kFix, &HalfStepCapture::on_forces, this);
  }
  HalfStepCapture(const HalfStepCapture&) = delete;
  HalfStepCapture& operator=(const HalfStepCapture&) = delete;

  void capture_at(std::int64_t step) { at_step_ = step; }

  /// Collective: the velocities captured at STEP, complete on rank 0; nullopt (on every rank)
  /// when the last capture was not at STEP.
  std::optional<HalfStepVelocities> gathered(std::int64_t step, const Comm& comm) {
    int ok = captured_step_ == step ? 1 : 0;
    if (comm.use_mpi) MPI_Allreduce(MPI_IN_PLACE, &ok, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    if (ok == 0) return std::nullopt;
    HalfStepVelocities out;
    out.step = step;
    out.by_atom_id = by_id_;
    comm.sum_to_rank0(out.by_atom_id);
    return out;
  }

 private:
  static void on_forces(void* self, std::int64_t step, int nlocal, int* ids, double** /*x*/,
                        double** fexternal) {
    auto* capture = static_cast<HalfStepCapture*>(self);
    if (step % kApplyEvery == 0) {
      for (int i = 0; i < nlocal; ++i) fexternal[i][0] = fexternal[i][1] = fexternal[i][2] = 0.0;
    }
    if (step != capture->at_step_) return;
    copy_by_id(nlocal, ids, capture->lammps_.velocities(), capture->atoms_, capture->by_id_);
    capture->captured_step_ = step;
  }

  Lammps& lammps_;
  std::int64_t atoms_;
  std::int64_t at_step_ = -1;
  std::int64_t captured_step_ = -1;
  std::vector<double> by_id_;
};

/// Everything needed to continue a run, written at each checkpoint (checkpoint.json).
struct RunState {  // NOLINT(bugprone-exception-escape): implicit members only move and free
  std::int64_t step = 0;
  std::int64_t series_rows = 0;
  std::uintmax_t series_bytes = 0;
  std::string restart_file;          ///< name inside the job directory
  std::uintmax_t restart_bytes = 0;  ///< its size; 0: not recorded (an older worker's checkpoint)
  std::string restart_checksum;      ///< its file_checksum(); "": not recorded
  std::string half_step_file;        ///< v(n - 1/2) of this step; "": none (an older worker's)
  std::string half_step_checksum;    ///< its file_checksum()
  SampleHistory history;
  PackingProperties packing;
  double wall_s_before = 0;  ///< wall time of earlier invocations
  json monitor;

  json to_json() const {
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
  static RunState from_json(const json& j) {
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
};

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw WorkerError("io", file.string() + ": cannot open for reading");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

/// The checkpoint in FILE, parsed. Throws WorkerError kind "checkpoint" naming FILE when it cannot
/// be read or parsed or is not a checkpoint.
RunState parse_checkpoint(const fs::path& file) {
  try {
    return RunState::from_json(json::parse(read_text(file)));
  } catch (const json::exception& e) {
    throw WorkerError("checkpoint", file.string() + ": unusable checkpoint: " + e.what());
  } catch (const WorkerError& e) {
    throw WorkerError("checkpoint", file.string() + ": unusable checkpoint: " + e.what());
  }
}

std::string join(const std::vector<std::string>& parts, const char* separator) {
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : separator) + p;
  return out;
}

enum class Action : int { next = 0, converged = 1, max_steps = 2, stop_sample = 3, signal = 4 };

/// One run of the job, from setup to result.
class Run {
 public:
  Run(JobSpec spec, bool resume, const Comm& comm)
      : spec_(std::move(spec)), resume_(resume), comm_(comm), emit_(comm.rank == 0) {}

  int execute();

 private:
  fs::path job_path(const char* name) const { return spec_.job_dir / name; }
  void start_lammps(bool resumed);
  void say_hello(bool resumed);
  RunState usable_generation(const fs::path& state_file);
  void resume_from_checkpoint();
  void start_capture_and_checkpoint_schedule();
  void schedule_checkpoint_at(std::int64_t step);
  void set_up_from_half_step_velocities();
  void checkpoint(const std::string& reason, bool written_by_lammps);
  json finish(Classification status, const std::string& reason, bool converged);
  json finish_isotropic();
  bool isotropic() const { return spec_.kind == JobKind::isotropic; }
  double elapsed_s() const {
    return std::chrono::duration<double>(Clock::now() - started_).count();
  }

  JobSpec spec_;
  bool resume_;
  Comm comm_;
  Emitter emit_;
  Clock::time_point started_ = Clock::now();
  std::unique_ptr<Lammps> lammps_;
  std::unique_ptr<HalfStepCapture> capture_;
  std::optional<HalfStepVelocities> resume_half_step_;  ///< of the checkpoint resumed from
  std::optional<SeriesWriter> series_;
  std::optional<RunMonitor> monitor_;
  std::optional<JammingDetector> jamming_;  ///< isotropic jobs
  RunState state_;
  SeriesRow last_row_{};
  std::string resumed_from_;  ///< the checkpoint file this invocation resumed from
  std::string fallback_;      ///< why newer checkpoints were passed over ("": none was)
  json generation_;           ///< rank 0: the checkpoint in checkpoint.json (null: none yet)
  json previous_generation_;  ///< rank 0: the one in checkpoint.prev.json (null: none)
};

void Run::start_lammps(bool resumed) {
  const fs::path log = job_path(kLammpsLogFile);
  std::snprintf(g_exit_reporter.log_file, sizeof g_exit_reporter.log_file, "%s", log.c_str());
  g_exit_reporter.emits = comm_.rank == 0;
  g_exit_reporter.armed = true;
  // A resumed run appends to the log of the earlier invocations.
  std::vector<std::string> args{"rheosweep-worker", "-screen", "none",
                                "-nocite",          "-log",    resumed ? "none" : log.string()};
  lammps_ = std::make_unique<Lammps>(args, comm_.use_mpi);
  if (resumed) lammps_->command("log " + lammps_quote(log) + " append");
}

/// Interval checkpoints go through LAMMPS's own `restart N FILE` command, N the step of the
/// chunk end the checkpoint is due at: LAMMPS writes the restart file at the end of that step
/// and changes nothing. The command is defined after LAMMPS's setup, so LAMMPS does not force a
/// neighbor-list rebuild on restart steps (it decides that at setup): a checkpoint leaves the
/// trajectory bit for bit as it was. Atoms may then lie slightly outside the periodic box in
/// the file; read_restart's `remap` puts them back (lammps_input.cpp). Its next write would be
/// at 2N; the next checkpoint is due at or before that chunk end and redefines the command
/// first. (`write_restart` between `run ... pre no` chunks, which the worker used before,
/// re-creates the ghost atoms without rebuilding the neighbor lists: until the next rebuild,
/// contacts across the periodic boundary use stale indices; at low pressure that lasts
/// thousands of steps and ends in a burst of the box. docs/physics.md, "Checkpoints and
/// resumes".)
void Run::start_capture_and_checkpoint_schedule() {
  capture_ = std::make_unique<HalfStepCapture>(*lammps_, spec_.N);
}

void Run::schedule_checkpoint_at(std::int64_t step) {
  lammps_->command("restart " + std::to_string(step) + " " +
                   lammps_quote(job_path("checkpoint-*.restart")));
}

/// Resume: LAMMPS's setup computes the forces and the virial from the velocities it holds. It
/// gets the half-step velocities of the checkpoint's step for that (those the uninterrupted run
/// used for that step's forces), then v(n) back before the first step: the run continues as if
/// never stopped, to round-off.
void Run::set_up_from_half_step_velocities() {
  const std::vector<double> current = lammps_->velocities_by_id(spec_.N);
  lammps_->set_velocities_by_id(resume_half_step_->by_atom_id);
  lammps_->command("run 0 pre yes post no");
  lammps_->set_velocities_by_id(current);
}

void Run::checkpoint(const std::string& reason, bool written_by_lammps) {
  const std::int64_t step = lammps_->step();
  const std::string stem = "checkpoint-" + std::to_string(step);
  const std::string restart_name = stem + ".restart";
  const std::string half_step_name = stem + ".vhalf";
  const fs::path restart = job_path(restart_name.c_str());
  const fs::path tmp = restart.string() + ".tmp";
  if (comm_.rank == 0) series_->flush();
  if (!written_by_lammps) {
    // Only before the process ends (a signal): write_restart leaves the neighbor lists stale
    // for the run that would follow (see kCheckpointStepVariable).
    lammps_->command("write_restart " + lammps_quote(tmp));
  }
  const std::optional<HalfStepVelocities> half_step = capture_->gathered(step, comm_);
  comm_.barrier();
  if (comm_.rank == 0) {
    std::error_code ec;
    if (written_by_lammps) {
      try {
        util::fsync_file(restart);
      } catch (const std::exception& e) {
        throw WorkerError("io", e.what());
      }
    } else {
      fs::rename(tmp, restart, ec);
      if (ec) throw WorkerError("io", restart.string() + ": cannot rename: " + ec.message());
    }
    state_.step = step;
    state_.series_rows = series_->rows();
    state_.series_bytes = series_->bytes();
    state_.restart_file = restart_name;
    state_.restart_bytes = fs::file_size(restart, ec);
    if (ec) throw WorkerError("io", restart.string() + ": cannot stat: " + ec.message());
    try {
      state_.restart_checksum = file_checksum(restart);
      state_.half_step_file.clear();
      state_.half_step_checksum.clear();
      if (half_step) {
        const fs::path file = job_path(half_step_name.c_str());
        write_half_step_file(file, *half_step);
        state_.half_step_file = half_step_name;
        state_.half_step_checksum = file_checksum(file);
      } else {
        std::cerr << "rheosweep-worker: no half-step velocities of step " << step
                  << " were captured: a resume from this checkpoint continues statistically, "
                     "not exactly\n";
      }
    } catch (const std::runtime_error& e) {
      throw WorkerError("io", e.what());
    }
    state_.monitor = monitor_->to_json();
    if (jamming_) state_.monitor["jamming"] = jamming_->to_json();
    RunState saved = state_;
    saved.wall_s_before = state_.wall_s_before + elapsed_s();
    const json saved_json = saved.to_json();
    // Two generations stay on disk, each with its restart and half-step files: this one
    // (checkpoint.json) and the one before (checkpoint.prev.json), for --resume to fall back
    // to. A checkpoint at the newest one's step replaces it and keeps the one before. Older
    // files go.
    if (!generation_.is_null() && generation_.value("restart_file", "") != restart_name) {
      write_file_atomically(job_path(kPreviousCheckpointStateFile), generation_.dump(1) + "\n");
      previous_generation_ = generation_;
    }
    write_file_atomically(job_path(kCheckpointStateFile), saved_json.dump(1) + "\n");
    generation_ = saved_json;
    std::vector<std::string> keep{restart_name, half_step_name};
    if (!previous_generation_.is_null()) {
      keep.push_back(previous_generation_.value("restart_file", ""));
      keep.push_back(previous_generation_.value("half_step_file", ""));
    }
    for (const auto& entry : fs::directory_iterator(spec_.job_dir, ec)) {
      const std::string name = entry.path().filename().string();
      if (name.starts_with("checkpoint-") &&
          (name.ends_with(".restart") || name.ends_with(".vhalf")) &&
          std::find(keep.begin(), keep.end(), name) == keep.end()) {
        fs::remove(entry.path(), ec);
      }
    }
    json event = {{"step", step},
                  {"file", restart.string()},
                  {"reason", reason},
                  {"series_rows", series_->rows()}};
    if (!fallback_.empty()) event["checkpoint_fallback"] = fallback_;
    emit_(EventType::checkpoint, event);
  }
}

void Run::say_hello(bool resumed) {
  json hello = {{"protocol", kProtocolVersion},
                {"worker", std::string("rheosweep-worker ") + kWorkerVersion},
                {"lammps_version", lammps_->version()},
                {"packages", lammps_->packages()},
                {"job_id", spec_.job_id},
                {"pid", static_cast<std::int64_t>(::getpid())},
                {"resumed", resumed},
                {"mpi_ranks", comm_.size},
                {"start_gate", true}};
  if (resumed) hello["resumed_from"] = resumed_from_;
  if (!fallback_.empty()) hello["checkpoint_fallback"] = fallback_;
  emit_(EventType::hello, hello);
}

/// Rank 0. The state in STATE_FILE when that checkpoint generation can be resumed from: it
/// parses and is this job's, its restart file is there, of the recorded size and checksum and a
/// LAMMPS restart file, and series.csv holds exactly the rows it counts, none after its step.
/// series.csv is then truncated to those rows and series_ appends after them. Otherwise throws
/// WorkerError kind "checkpoint" naming the file at fault, with series.csv left as it was.
RunState Run::usable_generation(const fs::path& state_file) {
  const std::string name = state_file.filename().string();
  RunState s = parse_checkpoint(state_file);
  if (s.packing.atoms != spec_.N) {
    throw WorkerError("checkpoint", state_file.string() + ": /atoms: checkpoint has " +
                                        std::to_string(s.packing.atoms) + " atoms, job has " +
                                        std::to_string(spec_.N));
  }
  const fs::path restart = job_path(s.restart_file.c_str());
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
  resume_half_step_.reset();
  if (!s.half_step_file.empty()) {
    const fs::path file = job_path(s.half_step_file.c_str());
    try {
      if (const std::string sum = file_checksum(file);
          !s.half_step_checksum.empty() && sum != s.half_step_checksum) {
        throw std::runtime_error(file.string() + ": checksum " + sum + ", " + name + " recorded " +
                                 s.half_step_checksum + " (damaged)");
      }
      resume_half_step_ = read_half_step_file(file, spec_.N, s.step);
    } catch (const std::runtime_error& e) {
      throw WorkerError("checkpoint", std::string(e.what()) + " (named by " + name + ")");
    }
  }
  try {
    series_.reset();
    series_.emplace(
        SeriesWriter::resume(job_path(kSeriesFile), s.series_bytes, s.series_rows, s.step));
  } catch (const std::runtime_error& e) {
    throw WorkerError("checkpoint", std::string(e.what()) + " (" + name + ")");
  }
  return s;
}

/// Continues from the newest usable checkpoint generation (checkpoint.json, else
/// checkpoint.prev.json): LAMMPS reads its restart file and series.csv is truncated to it.
/// Throws WorkerError kind "checkpoint" with every generation's problem when none is usable.
void Run::resume_from_checkpoint() {
  const std::array<fs::path, 2> files{job_path(kCheckpointStateFile),
                                      job_path(kPreviousCheckpointStateFile)};
  std::vector<std::string> unusable;  // why newer generations were passed over
  for (int next = 0;;) {
    int chosen = -1;
    if (comm_.rank == 0) {
      for (int i = next; i < static_cast<int>(files.size()) && chosen < 0; ++i) {
        const fs::path& file = files[static_cast<std::size_t>(i)];
        std::error_code ec;
        if (!fs::exists(file, ec)) {
          if (i == 0) unusable.push_back(file.string() + ": missing");
          continue;
        }
        try {
          state_ = usable_generation(file);
          chosen = i;
        } catch (const WorkerError& e) {
          unusable.emplace_back(e.what());
        }
      }
    }
    comm_.broadcast(chosen);
    if (chosen < 0) {
      std::error_code ec;
      std::string message = join(unusable, "; ");
      if (!fs::exists(files[1], ec)) {
        message += "; no older checkpoint (" + files[1].filename().string() + ") to fall back to";
      }
      throw WorkerError("checkpoint", message);
    }
    const fs::path& file = files[static_cast<std::size_t>(chosen)];
    if (comm_.rank != 0) {
      state_ = parse_checkpoint(file);
      resume_half_step_.reset();
      if (!state_.half_step_file.empty()) {
        resume_half_step_ =
            read_half_step_file(job_path(state_.half_step_file.c_str()), spec_.N, state_.step);
      }
    }
    const fs::path restart = job_path(state_.restart_file.c_str());
    start_lammps(true);
    std::vector<std::string> commands = resume_commands(spec_, restart);
    bool at_other_step = false;
    {
      RestartReadGuard guard(restart, comm_.rank == 0);
      // LAMMPS read garbage and may have left its heap damaged: this process is not to be
      // trusted any more. Report and end at once, still under the guard, without closing that
      // LAMMPS instance (its destructor can crash) and without trying the older generation.
      auto abandon = [&](const std::string& why) {
        static_cast<void>(lammps_.release());
        emit_(EventType::error, {{"message", restart.string() + ": unusable checkpoint: " + why},
                                 {"kind", "checkpoint"}});
        std::_Exit(kExitFailed);
      };
      while (!commands.empty()) {
        const std::string line = commands.front();
        commands.erase(commands.begin());
        try {
          lammps_->command(line);
        } catch (const std::exception& e) {
          // LAMMPS has no error exceptions in this build; one escaping it is a std::bad_alloc
          // or std::length_error from a count read out of the garbage.
          abandon(std::string("LAMMPS failed reading the restart file: ") + e.what());
        }
        if (line.starts_with("read_restart ")) break;
      }
      if (lammps_->step() != state_.step) {
        const std::string why = "at step " + std::to_string(lammps_->step()) + ", " +
                                file.filename().string() + " says " + std::to_string(state_.step);
        if (state_.restart_checksum.empty()) {
          // Without a recorded checksum (an older worker's checkpoint) the file may be garbage.
          abandon(why +
                  " (the restart file has no recorded checksum: the older generation is "
                  "not tried)");
        }
        unusable.push_back(restart.string() + ": " + why);
        at_other_step = true;
      }
    }
    if (at_other_step) {
      // The restart file is the one the checkpoint recorded (checksum): LAMMPS read it without
      // harm, so a fresh instance can try the older generation.
      lammps_.reset();
      series_.reset();
      next = chosen + 1;
      continue;
    }
    lammps_->commands(commands);
    start_capture_and_checkpoint_schedule();
    resumed_from_ = file.filename().string();
    fallback_ = join(unusable, "; ");
    if (comm_.rank == 0) {
      generation_ = state_.to_json();
      std::error_code ec;
      if (chosen == 0 && fs::exists(files[1], ec)) {
        try {
          previous_generation_ = json::parse(read_text(files[1]));
        } catch (const std::exception&) {
          previous_generation_ = nullptr;  // replaced by the next checkpoint anyway
        }
      }
    }
    int fell_back = fallback_.empty() ? 0 : 1;  // rank 0 knows every reason
    comm_.broadcast(fell_back);
    if (fell_back != 0) {
      const std::string note = "rheosweep-worker: resumed from the older checkpoint " +
                               file.string() + " (step " + std::to_string(state_.step) +
                               "): " + fallback_;
      if (comm_.rank == 0) std::cerr << note << "\n";
      std::string printable = note;  // for LAMMPS's print (into log.lammps): no quotes or variables
      for (char& c : printable) {
        if (c == '"' || c == '$') c = '\'';
      }
      lammps_->command("print \"" + printable + "\" screen no");
    }
    return;
  }
}

/// The result of an isotropic run: the jamming analysis of its series (rheo/jamming.hpp).
json Run::finish_isotropic() {
  json result;
  if (comm_.rank == 0) series_->flush();
  if (comm_.rank != 0) return result;
  const fs::path series_file = job_path(kSeriesFile);
  const JammingAnalysis analysis = analyse_jamming(
      [&series_file](std::int64_t first_row,
                     const std::function<void(const SeriesValues&)>& visit) {
        scan_series(series_file, first_row,
                    [&visit](std::int64_t, const SeriesRow& row) { visit(row); });
      },
      series_->rows(), spec_, state_.packing.mean_diameter, state_.packing.rho_p);
  ResultEvent event = jamming_result_of(analysis, spec_, state_.packing.mean_diameter);
  event.job_id = spec_.job_id;
  event.steps = static_cast<std::int64_t>(last_row_[series_column("step")]);
  if (const double time = last_row_[series_column("time")]; std::isfinite(time)) event.time = time;
  event.wall_s = state_.wall_s_before + elapsed_s();
  event.series_file = kSeriesFile;
  result = encode_result_event(event);
  write_file_atomically(job_path(kResultFile), result.dump(1) + "\n");
  emit_(EventType::result, result);
  return result;
}

json Run::finish(Classification status, const std::string& reason, bool converged) {
  json result;
  if (comm_.rank == 0) series_->flush();
  if (comm_.rank != 0) return result;
  const StopCause stop = status == Classification::arrested    ? StopCause::arrested
                         : status == Classification::box_guard ? StopCause::box_guard
                         : converged                           ? StopCause::converged
                                                               : StopCause::max_steps;
  const fs::path series_file = job_path(kSeriesFile);
  const RunAnalysis analysis = analyse_run(
      stop, reason, monitor_->transient_end(), series_->rows(),
      [&series_file](std::int64_t first_row,
                     const std::function<void(const SeriesValues&)>& visit) {
        scan_series(series_file, first_row,
                    [&visit](std::int64_t, const SeriesRow& row) { visit(row); });
      },
      spec_.run, state_.packing.mean_diameter, state_.packing.rho_p);
  const std::int64_t step = static_cast<std::int64_t>(last_row_[series_column("step")]);
  ResultEvent event = result_of(analysis, spec_.run.sample_interval);
  event.job_id = spec_.job_id;
  event.steps = step;
  if (const double time = last_row_[series_column("time")]; std::isfinite(time)) event.time = time;
  event.wall_s = state_.wall_s_before + elapsed_s();
  event.series_file = kSeriesFile;
  result = encode_result_event(event);
  write_file_atomically(job_path(kResultFile), result.dump(1) + "\n");
  emit_(EventType::result, result);
  return result;
}

int Run::execute() {
  bool resumed = false;
  if (resume_) {
    std::error_code ec;
    resumed = fs::exists(job_path(kCheckpointStateFile), ec) ||
              fs::exists(job_path(kPreviousCheckpointStateFile), ec);
  }
  if (resumed) {
    // A checkpoint that cannot be used is reported as kind "checkpoint", naming the file: the
    // orchestrator then starts the job afresh instead of failing on it at every run.
    resume_from_checkpoint();
    say_hello(true);
  } else {
    if (comm_.rank == 0) {
      // A fresh run replaces whatever an earlier attempt left (both checkpoint generations).
      std::error_code ec;
      for (const auto& entry : fs::directory_iterator(spec_.job_dir, ec)) {
        const std::string name = entry.path().filename().string();
        if (name.starts_with("checkpoint") || name == kResultFile) fs::remove(entry.path(), ec);
      }
    }
    start_lammps(false);
    say_hello(false);
    PlacementRequest request;
    request.count = spec_.N;
    request.d_min = spec_.protocol.d_min;
    request.d_max = spec_.protocol.d_max;
    request.volume_fraction = spec_.protocol.phi_0;
    request.seed = spec_.seed;
    const Packing packing = place_spheres(request);
    const fs::path data = job_path(kInitialDataFile);
    if (comm_.rank == 0) write_lammps_data(data, packing, spec_.protocol.rho_p);
    comm_.barrier();
    state_.packing =
        PackingProperties{spec_.N, packing.sum_d3(), packing.mean_diameter(), spec_.protocol.rho_p};
    state_.history = SampleHistory{
        Cell{packing.box_length, packing.box_length, packing.box_length, 0, 0, 0}, 0.0, 0.0};
    lammps_->commands(fresh_start_commands(spec_, data));
    start_capture_and_checkpoint_schedule();
    if (comm_.rank == 0) series_.emplace(SeriesWriter::create(job_path(kSeriesFile)));
  }
  if (const char* extra = std::getenv(kExtraCommandEnv); extra != nullptr && *extra != '\0') {
    lammps_->command(extra);
  }
  monitor_.emplace(spec_.run, state_.packing.mean_diameter);
  if (resumed) monitor_->restore(state_.monitor);
  if (isotropic()) {
    jamming_.emplace(spec_.run.jamming, spec_.N, spec_.P, state_.packing.mean_diameter,
                     state_.packing.rho_p);
    if (resumed && state_.monitor.contains("jamming")) jamming_->restore(state_.monitor["jamming"]);
  }

  const RunParams& run = spec_.run;
  std::int64_t step = lammps_->step();
  std::int64_t next_checkpoint =
      run.checkpoint_interval > 0 ? (step / run.checkpoint_interval + 1) * run.checkpoint_interval
                                  : -1;
  bool first_chunk = true;
  if (resumed && resume_half_step_) {
    set_up_from_half_step_velocities();
    first_chunk = false;
  } else if (resumed && comm_.rank == 0) {
    std::cerr << "rheosweep-worker: " << resumed_from_
              << " has no half-step velocities (written by an older worker): the resumed run "
                 "continues statistically, not exactly\n";
  }
  std::int64_t scheduled_checkpoint = -1;  ///< the step LAMMPS writes a restart file at
  bool converged = false;
  Classification stop_status = Classification::done;
  std::string stop_reason;
  Clock::time_point last_progress = Clock::now() - std::chrono::hours(1);

  while (true) {
    const std::int64_t chunk = std::min(run.sample_interval, run.max_steps - step);
    if (chunk <= 0) break;
    const std::int64_t chunk_end = step + chunk;
    if (next_checkpoint > 0 && chunk_end >= next_checkpoint && chunk_end < run.max_steps &&
        scheduled_checkpoint != chunk_end) {
      schedule_checkpoint_at(chunk_end);
      scheduled_checkpoint = chunk_end;
    }
    capture_->capture_at(chunk_end);
    lammps_->command("run " + std::to_string(chunk) + (first_chunk ? " pre yes" : " pre no") +
                     " post no");
    first_chunk = false;
    const RawState raw = lammps_->read_state(spec_.protocol.dt);
    step = raw.step;

    int action = static_cast<int>(Action::next);
    if (!raw_state_finite(raw)) {
      stop_status = Classification::failed;
      stop_reason = "non-finite box, stress or kinetic energy at step " + std::to_string(step);
      action = static_cast<int>(Action::stop_sample);
    } else if (std::llround(raw.atoms) != spec_.N) {
      stop_status = Classification::failed;
      stop_reason = "lost atoms: " + std::to_string(std::llround(raw.atoms)) + " of " +
                    std::to_string(spec_.N) + " left at step " + std::to_string(step);
      action = static_cast<int>(Action::stop_sample);
    } else {
      last_row_ = make_sample(raw, state_.packing, state_.history);
      if (comm_.rank == 0) series_->append(last_row_);
      // An isotropic run has no flow to arrest or to converge: it stops once jammed.
      const SampleVerdict verdict = isotropic() ? SampleVerdict{} : monitor_->observe(last_row_);
      if (isotropic()) {
        if (jamming_->observe(last_row_)) {
          action = static_cast<int>(Action::converged);
        } else if (step >= run.max_steps) {
          action = static_cast<int>(Action::max_steps);
        } else if (g_stop_signal.load() != 0) {
          action = static_cast<int>(Action::signal);
        }
      } else if (verdict.stop != StopReason::none) {
        stop_status = verdict.stop == StopReason::arrested    ? Classification::arrested
                      : verdict.stop == StopReason::box_guard ? Classification::box_guard
                                                              : Classification::failed;
        stop_reason = verdict.reason;
        action = static_cast<int>(Action::stop_sample);
      } else if (comm_.rank == 0) {
        if (monitor_->decision_due(step)) {
          series_->flush();
          if (monitor_->check(job_path(kSeriesFile), state_.packing.rho_p).converged)
            action = static_cast<int>(Action::converged);
        }
        if (action == static_cast<int>(Action::next) && step >= run.max_steps) {
          action = static_cast<int>(Action::max_steps);
        }
        if (action == static_cast<int>(Action::next) && g_stop_signal.load() != 0) {
          action = static_cast<int>(Action::signal);
        }
      } else {
        monitor_->decision_due(step);  // keep the decision schedule identical on every rank
      }
    }
    comm_.broadcast(action);

    if (comm_.rank == 0 && series_->rows() > 0 &&
        Clock::now() - last_progress >= std::chrono::duration<double>(run.progress_interval_s)) {
      last_progress = Clock::now();
      emit_(EventType::progress, {{"step", step},
                                  {"strain", finite_or_null(last_row_[series_column("strain")])},
                                  {"phi", finite_or_null(last_row_[series_column("phi")])},
                                  {"I", finite_or_null(last_row_[series_column("I")])},
                                  {"mu", finite_or_null(last_row_[series_column("mu")])},
                                  {"Z", finite_or_null(last_row_[series_column("Z")])},
                                  {"time", last_row_[series_column("time")]},
                                  {"elapsed_s", elapsed_s()}});
    }

    const auto what = static_cast<Action>(action);
    if (what == Action::signal) {
      checkpoint("signal", scheduled_checkpoint == step);
      g_exit_reporter.armed = false;
      return kExitCheckpointed;
    }
    if (what == Action::converged) {
      converged = true;
      break;
    }
    if (what == Action::max_steps) break;
    if (what == Action::stop_sample) break;
    if (next_checkpoint > 0 && step >= next_checkpoint) {
      if (scheduled_checkpoint != step) {
        throw WorkerError("internal", "interval checkpoint due at step " + std::to_string(step) +
                                          " was not scheduled with LAMMPS");
      }
      checkpoint("interval", true);
      next_checkpoint = (step / run.checkpoint_interval + 1) * run.checkpoint_interval;
    }
  }

  if (comm_.rank == 0 && scheduled_checkpoint == step && state_.step != step) {
    // The run ended at a step LAMMPS wrote a restart file for: no checkpoint records it.
    std::error_code ec;
    fs::remove(job_path(("checkpoint-" + std::to_string(step) + ".restart").c_str()), ec);
  }
  if (comm_.rank == 0 && series_->rows() == 0) {
    throw WorkerError(stop_status == Classification::failed ? "numeric" : "internal",
                      stop_reason.empty() ? "no sample was taken" : stop_reason);
  }
  if (isotropic() && stop_status != Classification::failed) {
    finish_isotropic();
  } else {
    finish(stop_status, stop_reason, converged);
  }
  g_exit_reporter.armed = false;
  if (stop_status == Classification::failed) {
    emit_(EventType::error, {{"message", stop_reason}, {"kind", "numeric"}});
    return kExitFailed;
  }
  return kExitOk;
}

/// Loads and checks the spec; resolves a relative job_dir against the job file's directory.
JobSpec load_spec(const WorkerOptions& options) {
  JobSpec spec = load_job_spec(options.job_file);
  if (spec.job_dir.is_relative()) {
    spec.job_dir = fs::absolute(options.job_file).parent_path() / spec.job_dir;
  }
  spec.job_dir = fs::absolute(spec.job_dir).lexically_normal();
  if (!spec.job_dir.has_filename()) {
    spec.job_dir = spec.job_dir.parent_path();
  }
  std::error_code ec;
  const std::string source = options.job_file.string();
  if (fs::exists(spec.job_dir, ec)) {
    if (!fs::is_directory(spec.job_dir, ec)) {
      throw SpecError("/job_dir", "not a directory: " + spec.job_dir.string(), source);
    }
  } else if (!fs::create_directories(spec.job_dir, ec)) {
    throw SpecError("/job_dir", "cannot create " + spec.job_dir.string() + ": " + ec.message(),
                    source);
  }
  if (!directory_writable(spec.job_dir)) {
    throw SpecError("/job_dir", "directory not writable: " + spec.job_dir.string(), source);
  }
  return spec;
}

}  // namespace

bool launched_under_mpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", "MPI_LOCALNRANKS"}) {
    if (const char* v = std::getenv(name); v != nullptr && std::atoi(v) > 1) return true;
  }
  // srun with PMIx exports PMIX_RANK and the step's task count but none of the sizes above.
  const char* step_tasks = std::getenv("SLURM_STEP_NUM_TASKS");
  return std::getenv("PMIX_RANK") != nullptr && step_tasks != nullptr && std::atoi(step_tasks) > 1;
}

void write_file_atomically(const fs::path& file, const std::string& text) {
  const fs::path tmp = file.string() + ".tmp";
  {
    std::FILE* out = std::fopen(tmp.c_str(), "w");
    if (out == nullptr) throw WorkerError("io", tmp.string() + ": cannot open for writing");
    const bool ok = std::fwrite(text.data(), 1, text.size(), out) == text.size() &&
                    std::fflush(out) == 0 && ::fsync(::fileno(out)) == 0;
    if (std::fclose(out) != 0 || !ok) throw WorkerError("io", tmp.string() + ": write failed");
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) throw WorkerError("io", file.string() + ": cannot rename into place: " + ec.message());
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

std::string lammps_error_from_log(const fs::path& log_file) {
  std::ifstream in(log_file);
  if (!in) return "";
  std::string line, error, last_command;
  while (std::getline(in, line)) {
    if (line.starts_with("ERROR")) {
      error = line;
      last_command.clear();
    } else if (!error.empty() && line.starts_with("Last command:")) {
      last_command = line;
    }
  }
  if (error.empty()) return "";
  return last_command.empty() ? error : error + " | " + last_command;
}

int run_worker(const WorkerOptions& options, bool use_mpi) {
  Comm comm;
  comm.use_mpi = use_mpi;
  if (use_mpi) {
    MPI_Comm_rank(MPI_COMM_WORLD, &comm.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &comm.size);
  }
  const Emitter emit(comm.rank == 0);
  if (options.start_gate && use_mpi) {
    const std::string message = "usage: --start-gate is for a worker started alone, not under MPI";
    if (comm.rank == 0) std::cerr << "rheosweep-worker: " << message << "\n";
    emit(EventType::error, {{"message", message}, {"kind", "spec"}});
    return kExitBadSpec;
  }
  JobSpec spec;
  std::string spec_problem;
  try {
    spec = load_spec(options);
  } catch (const SpecError& e) {
    spec_problem = e.what();
  }
  // Everything above writes nothing into an existing job directory; a closed gate leaves it so.
  if (options.start_gate && !wait_for_start_gate(*options.start_gate)) return kExitNotStarted;
  if (!spec_problem.empty()) {
    if (comm.rank == 0) std::cerr << "rheosweep-worker: " << spec_problem << "\n";
    emit(EventType::error, {{"message", spec_problem}, {"kind", "spec"}});
    return kExitBadSpec;
  }

  static bool handlers_installed = false;
  if (!handlers_installed) {
    std::atexit(report_exit_inside_lammps);
    std::signal(SIGTERM, on_stop_signal);
    std::signal(SIGINT, on_stop_signal);
    handlers_installed = true;
  }
  try {
    Run run(std::move(spec), options.resume, comm);
    const int code = run.execute();
    g_exit_reporter.armed = false;
    return code;
  } catch (const WorkerError& e) {
    g_exit_reporter.armed = false;
    emit(EventType::error, {{"message", e.what()}, {"kind", e.kind()}});
  } catch (const std::exception& e) {
    g_exit_reporter.armed = false;
    emit(EventType::error, {{"message", e.what()}, {"kind", "internal"}});
  }
  return kExitFailed;
}

}  // namespace rheo::worker
