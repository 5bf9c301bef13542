// Watching submitted jobs: their directories (slurm.started, slurm.stdout) and squeue.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "slurm_impl.hpp"

namespace rheo {
namespace fs = std::filesystem;
using namespace slurm;
using Clock = SlurmExecutor::Impl::Clock;

int SlurmExecutor::Impl::query_partition_cpus() const {
  std::vector<std::string> argv{settings.sinfo, "-h", "-o", "%P %C"};
  if (!settings.partition.empty()) argv.insert(argv.end(), {"-p", settings.partition});
  const auto result = run_command(argv);
  if (!result.ok()) throw std::runtime_error(command_error(argv, result));
  std::istringstream lines(result.out);
  std::string line, chosen;
  while (std::getline(lines, line)) {
    std::istringstream fields(line);
    std::string partition, cpus;
    fields >> partition >> cpus;
    if (chosen.empty() || (!partition.empty() && partition.back() == '*')) chosen = cpus;
  }
  // %C is "allocated/idle/other/total".
  const auto slash = chosen.rfind('/');
  if (slash == std::string::npos)
    throw std::runtime_error(slurm::join_command(argv) + ": no partition found" +
                             (settings.partition.empty() ? "" : " named " + settings.partition));
  return std::max(1, std::stoi(chosen.substr(slash + 1)));
}

void SlurmExecutor::Impl::read_lines(Launch& launch, bool final,
                                     std::vector<ExecutorEvent>& events) {
  std::error_code no_file;
  const auto on_disk = fs::file_size(launch.job_dir / kStdoutFile, no_file);
  if (no_file || on_disk <= launch.offset) return;  // the common case: nothing new, no open()
  std::ifstream in(launch.job_dir / kStdoutFile, std::ios::binary);
  if (!in) return;
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::uint64_t>(in.tellg());
  if (size <= launch.offset) return;
  in.seekg(static_cast<std::streamoff>(launch.offset));
  std::string chunk(size - launch.offset, '\0');
  in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
  chunk.resize(static_cast<std::size_t>(in.gcount()));
  std::size_t begin = 0;
  while (true) {
    const auto newline = chunk.find('\n', begin);
    if (newline == std::string::npos) break;
    events.push_back(line_event(launch, chunk.substr(begin, newline - begin)));
    begin = newline + 1;
  }
  if (final && begin < chunk.size()) {
    events.push_back(line_event(launch, chunk.substr(begin)));
    begin = chunk.size();
  }
  launch.offset += begin;
}

ExecutorEvent SlurmExecutor::Impl::line_event(const Launch& launch, std::string text) {
  ExecutorEvent event;
  event.kind = ExecutorEvent::Kind::line;
  event.id = launch.id;
  event.text = std::move(text);
  event.external_id = launch.external_id;
  return event;
}

void SlurmExecutor::Impl::check_started(Launch& launch, std::vector<ExecutorEvent>& events) {
  if (launch.started) return;
  const auto text = read_small_file(launch.job_dir / kStartedFile);
  if (!text) return;
  std::istringstream fields(*text);
  std::string slurm_id, host;
  std::int64_t pid = 0;
  fields >> slurm_id >> host >> pid;
  if (slurm_id != launch.external_id) return;  // an earlier attempt's marker
  launch.started = true;
  ExecutorEvent event;
  event.kind = ExecutorEvent::Kind::started;
  event.id = launch.id;
  event.pid = pid;
  event.host = host;
  event.external_id = launch.external_id;
  events.push_back(std::move(event));
}

void SlurmExecutor::Impl::refresh_queue() {
  last_queue_refresh = Clock::now();
  queue_refresh_wanted = false;
  const std::vector<std::string> argv{settings.squeue, "-h", "-r", "-t", "all", "-u", user, "-o",
                                      "%i|%T|%l|%r"};
  const auto result = run_command(argv);
  if (!result.ok()) {
    spdlog::warn("slurm: {}", command_error(argv, result));
    return;
  }
  std::set<std::string> present;
  std::istringstream lines(result.out);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream fields(line);
    std::string id, state, limit, reason;
    std::getline(fields, id, '|');
    std::getline(fields, state, '|');
    std::getline(fields, limit, '|');
    std::getline(fields, reason);
    const auto [first, last] = by_external_id.equal_range(id);
    for (auto it = first; it != last; ++it) {
      auto launch = launches.find(it->second);
      if (launch == launches.end()) continue;
      present.insert(id);
      launch->second.slurm_state = state_word(state);
      launch->second.slurm_reason = reason;
      launch->second.seen_in_queue = true;
      if (!limit.empty() && limit != "UNLIMITED" && limit != "INVALID") {
        try {  // squeue prints "1:00" for one minute: show it as sbatch --time was given
          launch->second.time_limit = format_slurm_time(parse_slurm_time(limit));
        } catch (const std::invalid_argument&) {
          launch->second.time_limit = limit;
        }
      }
    }
  }
  for (auto& [id, launch] : launches) {
    if (!launch.submitted || present.count(launch.external_id) != 0) continue;
    // Slurm knows every job it accepted until MinJobAge after its end: absent from a
    // snapshot taken after the submission means it was purged.
    if (launch.submitted_at < last_queue_refresh) launch.gone_from_queue = true;
  }
}

void SlurmExecutor::Impl::scan(std::vector<ExecutorEvent>& events) {
  last_scan = Clock::now();
  const auto since_refresh = last_scan - last_queue_refresh;
  const bool refresh_due = (queue_refresh_wanted && since_refresh >= kMinQueueRefresh) ||
                           since_refresh >= std::chrono::duration<double>(settings.poll_interval_s);
  bool any_submitted = false;
  for (const auto& [id, launch] : launches) any_submitted |= launch.submitted;
  if (refresh_due && any_submitted) refresh_queue();
  std::vector<LaunchId> finished;
  for (auto& [id, launch] : launches) {
    // Jobs Slurm last saw pending cannot have written anything: their files are looked at
    // again once a queue snapshot shows them started (at most poll_interval_s later).
    if (launch.slurm_state == "PENDING" && !launch.dropped) continue;
    if (launch.submitted) {
      check_started(launch, events);
      if (launch.started) read_lines(launch, false, events);
    }
    if (auto event = check_exit(launch, events)) {
      events.push_back(std::move(*event));
      finished.push_back(id);
    }
  }
  for (const auto id : finished) {
    const auto [first, last] = by_external_id.equal_range(launches.at(id).external_id);
    for (auto it = first; it != last; ++it) {
      if (it->second != id) continue;
      by_external_id.erase(it);
      break;
    }
    launches.erase(id);
  }
}

}  // namespace rheo
