#include "rheo/worker/worker.hpp"

#define LAMMPS_LIB_MPI 1
#include <lammps/library.h>
#include <mpi.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "rheo/jamming.hpp"
#include "rheo/job_spec.hpp"
#include "rheo/protocol.hpp"
#include "rheo/run_analysis.hpp"
#include "rheo/series_format.hpp"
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
};
ExitReporter g_exit_reporter;

void emit_line(EventType type, const json& fields) {
  const std::string line = encode_event(type, fields) + "\n";
  std::fwrite(line.data(), 1, line.size(), stdout);
  std::fflush(stdout);
}

}  // namespace

void report_exit_inside_lammps() {
  if (!g_exit_reporter.armed || !g_exit_reporter.emits) return;
  g_exit_reporter.armed = false;
  std::string message = lammps_error_from_log(g_exit_reporter.log_file);
  if (message.empty()) {
    message = "LAMMPS ended the process without an ERROR line in " +
              std::string(g_exit_reporter.log_file);
  }
  emit_line(EventType::error, {{"message", message}, {"kind", "lammps"}});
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

bool directory_writable(const fs::path& dir) {
  return ::access(dir.c_str(), W_OK | X_OK) == 0;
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
};

/// Everything needed to continue a run, written at each checkpoint (checkpoint.json).
struct RunState {
  std::int64_t step = 0;
  std::int64_t series_rows = 0;
  std::uintmax_t series_bytes = 0;
  std::string restart_file;  ///< name inside the job directory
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
  void checkpoint(const std::string& reason);
  json finish(const std::string& status, const std::string& reason, bool converged);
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
  std::optional<SeriesWriter> series_;
  std::optional<RunMonitor> monitor_;
  std::optional<JammingDetector> jamming_;  ///< isotropic jobs
  RunState state_;
  SeriesRow last_row_{};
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

void Run::checkpoint(const std::string& reason) {
  const std::int64_t step = lammps_->step();
  const std::string restart_name = "checkpoint-" + std::to_string(step) + ".restart";
  const fs::path restart = job_path(restart_name.c_str());
  const fs::path tmp = restart.string() + ".tmp";
  if (comm_.rank == 0) series_->flush();
  lammps_->command("write_restart " + lammps_quote(tmp));
  comm_.barrier();
  if (comm_.rank == 0) {
    std::error_code ec;
    fs::rename(tmp, restart, ec);
    if (ec) throw WorkerError("io", restart.string() + ": cannot rename: " + ec.message());
    const std::string previous = state_.restart_file;
    state_.step = step;
    state_.series_rows = series_->rows();
    state_.series_bytes = series_->bytes();
    state_.restart_file = restart_name;
    state_.monitor = monitor_->to_json();
    if (jamming_) state_.monitor["jamming"] = jamming_->to_json();
    RunState saved = state_;
    saved.wall_s_before = state_.wall_s_before + elapsed_s();
    write_file_atomically(job_path(kCheckpointStateFile), saved.to_json().dump(1) + "\n");
    if (!previous.empty() && previous != restart_name) fs::remove(job_path(previous.c_str()), ec);
    emit_(EventType::checkpoint, {{"step", step},
                                  {"file", restart.string()},
                                  {"reason", reason},
                                  {"series_rows", series_->rows()}});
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
  result = jamming_result_fields(analysis, spec_, state_.packing.mean_diameter);
  result["job_id"] = spec_.job_id;
  result["steps"] = static_cast<std::int64_t>(last_row_[series_column("step")]);
  result["time"] = last_row_[series_column("time")];
  result["wall_s"] = state_.wall_s_before + elapsed_s();
  result["series_file"] = kSeriesFile;
  write_file_atomically(job_path(kResultFile), result.dump(1) + "\n");
  emit_(EventType::result, result);
  return result;
}

json Run::finish(const std::string& status, const std::string& reason, bool converged) {
  json result;
  if (comm_.rank == 0) series_->flush();
  if (comm_.rank != 0) return result;
  const StopCause stop = status == "arrested"    ? StopCause::arrested
                         : status == "box_guard" ? StopCause::box_guard
                         : converged             ? StopCause::converged
                                                 : StopCause::max_steps;
  const fs::path series_file = job_path(kSeriesFile);
  const RunAnalysis analysis = analyse_run(
      stop, reason, monitor_->transient_end(), series_->rows(),
      [&series_file](std::int64_t first_row, const std::function<void(const SeriesValues&)>& visit) {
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
  const fs::path state_file = job_path(kCheckpointStateFile);
  bool resumed = false;
  if (resume_) {
    std::error_code ec;
    resumed = fs::exists(state_file, ec);
  }
  if (resumed) {
    // A checkpoint that cannot be used is reported as kind "checkpoint", naming the file: the
    // orchestrator then starts the job afresh instead of failing on it at every run.
    try {
      state_ = RunState::from_json(json::parse(read_text(state_file)));
    } catch (const json::exception& e) {
      throw WorkerError("checkpoint", state_file.string() + ": unusable checkpoint: " + e.what());
    } catch (const WorkerError& e) {
      throw WorkerError("checkpoint", state_file.string() + ": unusable checkpoint: " + e.what());
    }
    if (state_.packing.atoms != spec_.N) {
      throw WorkerError("checkpoint", state_file.string() + ": /atoms: checkpoint has " +
                                          std::to_string(state_.packing.atoms) +
                                          " atoms, job has " + std::to_string(spec_.N));
    }
  } else if (comm_.rank == 0) {
    // A fresh run replaces whatever an earlier attempt left.
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(spec_.job_dir, ec)) {
      const std::string name = entry.path().filename().string();
      if (name.starts_with("checkpoint") || name == kResultFile) fs::remove(entry.path(), ec);
    }
  }

  start_lammps(resumed);
  emit_(EventType::hello, {{"protocol", kProtocolVersion},
                           {"worker", std::string("rheosweep-worker ") + kWorkerVersion},
                           {"lammps_version", lammps_->version()},
                           {"packages", lammps_->packages()},
                           {"job_id", spec_.job_id},
                           {"pid", static_cast<std::int64_t>(::getpid())},
                           {"resumed", resumed},
                           {"mpi_ranks", comm_.size}});

  if (resumed) {
    const fs::path restart = job_path(state_.restart_file.c_str());
    if (!fs::exists(restart)) {
      throw WorkerError("checkpoint",
                        restart.string() + ": restart file named by checkpoint.json is missing");
    }
    lammps_->commands(resume_commands(spec_, restart));
    if (lammps_->step() != state_.step) {
      throw WorkerError("checkpoint", restart.string() + ": at step " +
                                          std::to_string(lammps_->step()) +
                                          ", checkpoint.json says " + std::to_string(state_.step));
    }
    if (comm_.rank == 0) {
      series_.emplace(
          SeriesWriter::resume(job_path(kSeriesFile), state_.series_bytes, state_.series_rows));
    }
  } else {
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
  bool converged = false;
  std::string stop_status = "done";
  std::string stop_reason;
  Clock::time_point last_progress = Clock::now() - std::chrono::hours(1);

  while (true) {
    const std::int64_t chunk = std::min(run.sample_interval, run.max_steps - step);
    if (chunk <= 0) break;
    lammps_->command("run " + std::to_string(chunk) + (first_chunk ? " pre yes" : " pre no") +
                     " post no");
    first_chunk = false;
    const RawState raw = lammps_->read_state(spec_.protocol.dt);
    step = raw.step;

    int action = static_cast<int>(Action::next);
    if (!raw_state_finite(raw)) {
      stop_status = "failed";
      stop_reason = "non-finite box, stress or kinetic energy at step " + std::to_string(step);
      action = static_cast<int>(Action::stop_sample);
    } else if (std::llround(raw.atoms) != spec_.N) {
      stop_status = "failed";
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
        stop_status = verdict.stop == StopReason::arrested    ? "arrested"
                      : verdict.stop == StopReason::box_guard ? "box_guard"
                                                              : "failed";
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
      checkpoint("signal");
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
      checkpoint("interval");
      next_checkpoint = (step / run.checkpoint_interval + 1) * run.checkpoint_interval;
    }
  }

  if (comm_.rank == 0 && series_->rows() == 0) {
    throw WorkerError(stop_status == "failed" ? "numeric" : "internal",
                      stop_reason.empty() ? "no sample was taken" : stop_reason);
  }
  if (isotropic() && stop_status != "failed") {
    finish_isotropic();
  } else {
    finish(stop_status, stop_reason, converged);
  }
  g_exit_reporter.armed = false;
  if (stop_status == "failed") {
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
  JobSpec spec;
  try {
    spec = load_spec(options);
  } catch (const SpecError& e) {
    if (comm.rank == 0) std::cerr << "rheosweep-worker: " << e.what() << "\n";
    emit(EventType::error, {{"message", e.what()}, {"kind", "spec"}});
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
