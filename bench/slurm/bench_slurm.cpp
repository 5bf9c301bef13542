// Benchmark of the Slurm executor on a real Slurm: how fast jobs get submitted and how much
// CPU the orchestrator itself spends per 1,000 jobs (getrusage: its own process, and the Slurm
// client commands it runs). Workers are the tests' protocol-speaking shell script, so the
// figures measure the executor and Slurm, not LAMMPS.
//
//   bench_slurm [--jobs N] [--mode packed|allocation|single] [--dir DIR] [--poll-interval S]
// packed: job arrays; allocation: pack_mode "allocation" with 2 slots; single: one sbatch each.
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "rheo/slurm_executor.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double cpu_seconds(int who) {
  rusage usage{};
  getrusage(who, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) * 1e-6;
}

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

[[noreturn]] void usage_error(const std::string& message) {
  std::cerr << "bench_slurm: " << message
            << "\nusage: bench_slurm [--jobs N] [--mode packed|allocation|single] [--dir DIR] "
               "[--poll-interval S]\n";
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t jobs = 1000;
  std::string mode = "packed";
  fs::path dir = fs::temp_directory_path() / "rheo-bench-slurm";
  double poll_interval = 2.0;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage_error(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "--jobs")
      jobs = std::stoul(value());
    else if (arg == "--mode")
      mode = value();
    else if (arg == "--dir")
      dir = value();
    else if (arg == "--poll-interval")
      poll_interval = std::stod(value());
    else
      usage_error("unknown argument " + arg);
  }
  if (mode != "packed" && mode != "single" && mode != "allocation")
    usage_error("--mode must be packed, allocation or single");

  rheo::SlurmSettings settings;
  settings.pack_max_seconds = mode == "single" ? 0 : 3600;
  settings.pack_mode = mode == "allocation" ? "allocation" : "array";
  settings.pack_slots = 2;     // the cores of the test node
  settings.pack_wait_s = 0.0;  // every job is launched before the first poll anyway
  settings.poll_interval_s = poll_interval;
  settings.size_classes = {rheo::SlurmSizeClass{1'000'000, "00:10:00", 1, 1}};
  settings.max_queued_cores = static_cast<int>(jobs);
  fs::remove_all(dir);
  fs::create_directories(dir / "jobs");

  try {
    rheo::SlurmExecutor executor(settings);
    const double cpu_self_0 = cpu_seconds(RUSAGE_SELF);
    const double cpu_children_0 = cpu_seconds(RUSAGE_CHILDREN);
    const auto start = Clock::now();
    for (std::size_t i = 0; i < jobs; ++i) {
      rheo::LaunchRequest request;
      request.job_id = "bench" + std::to_string(i);
      request.job_dir = dir / "jobs" / request.job_id;
      fs::create_directories(request.job_dir);
      request.argv = {RHEO_TEST_WORKER, request.job_id, "ok"};
      executor.launch(request);
    }
    std::size_t exited = 0, failed = 0, lines = 0;
    auto events = executor.poll(std::chrono::milliseconds(0));  // packed: the sbatch happens here
    const double submit_seconds = seconds_since(start);
    const auto submitted = executor.submissions();
    while (true) {
      for (const auto& event : events) {
        if (event.kind == rheo::ExecutorEvent::Kind::line) ++lines;
        if (event.kind == rheo::ExecutorEvent::Kind::exited) {
          ++exited;
          if (event.exit_code != 0) {
            ++failed;
            if (failed <= 3) std::cerr << "bench_slurm: " << event.reason << "\n";
          }
        }
      }
      if (exited == jobs) break;
      events = executor.poll(std::chrono::milliseconds(500));
    }
    const double total_seconds = seconds_since(start);
    const double cpu_self = cpu_seconds(RUSAGE_SELF) - cpu_self_0;
    const double cpu_children = cpu_seconds(RUSAGE_CHILDREN) - cpu_children_0;
    const double per_thousand = 1000.0 / static_cast<double>(jobs);
    std::printf("mode                         %s\n", mode.c_str());
    std::printf("jobs                         %zu (%zu failed), %zu protocol lines\n", jobs, failed,
                lines);
    std::printf("sbatch calls                 %zu\n", submitted);
    std::printf("submit phase                 %.2f s\n", submit_seconds);
    std::printf("jobs submitted per minute    %.0f\n",
                static_cast<double>(jobs) / submit_seconds * 60.0);
    std::printf("sbatch calls per minute      %.0f\n",
                static_cast<double>(submitted) / submit_seconds * 60.0);
    std::printf("all jobs finished after      %.1f s (%.1f jobs/min through Slurm)\n",
                total_seconds, static_cast<double>(jobs) / total_seconds * 60.0);
    std::printf("orchestrator CPU             %.3f s own + %.3f s Slurm client commands\n",
                cpu_self, cpu_children);
    std::printf("per 1,000 jobs               %.3f s own + %.3f s Slurm client commands\n",
                cpu_self * per_thousand, cpu_children * per_thousand);
    fs::remove_all(dir);
    return failed == 0 ? 0 : 1;
  } catch (const std::exception& error) {
    std::cerr << "bench_slurm: " << error.what() << "\n";
    return 1;
  }
}
