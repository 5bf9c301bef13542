#include "rheo/local_executor.hpp"

// Boost.Process 1.74 enables bp::posix::use_vfork only for pre-2008 POSIX feature levels,
// although glibc declares vfork() under _GNU_SOURCE (which g++ defines). Launch latency on a
// busy machine drops from ~4 ms to ~0.4 ms with it.
#ifndef BOOST_POSIX_HAS_VFORK
#define BOOST_POSIX_HAS_VFORK 1
#endif

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <boost/process/args.hpp>
#include <boost/process/child.hpp>
#include <boost/process/exe.hpp>
#include <boost/process/extend.hpp>
#include <boost/process/io.hpp>
#include <boost/process/posix.hpp>
#include <boost/process/start_dir.hpp>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "rheo/job_files.hpp"
#include "rheo/start_gate.hpp"

namespace rheo {
namespace {

namespace bp = boost::process;

/// Runs in the child between vfork and exec: new process group, stdout to the pipe, stderr to
/// the job's worker.stderr, a gated launch's gate as kStartGateFd. Only system calls (the child
/// shares the parent's memory).
struct ChildSetup : bp::extend::handler {
  int stdout_fd = -1;
  int stderr_fd = -1;
  int gate_fd = -1;  ///< the child's end of the gate, or -1
  template <class Exec>
  void on_exec_setup(Exec& exec) const {
    // The orchestrator ignores SIGPIPE and SIGXFSZ and may block signals; a worker starts
    // with defaults.
    ::signal(SIGPIPE, SIG_DFL);
    ::signal(SIGXFSZ, SIG_DFL);
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    if (::setpgid(0, 0) != 0 || ::dup2(stdout_fd, STDOUT_FILENO) < 0 ||
        ::dup2(stderr_fd, STDERR_FILENO) < 0) {
      exec.set_error(std::error_code(errno, std::system_category()), "child setup");
      return;
    }
    // After stdout and stderr: their descriptors may be the one kStartGateFd replaces. dup2
    // clears close-on-exec on the copy; a descriptor that already is kStartGateFd keeps it.
    if (gate_fd >= 0 && (gate_fd == kStartGateFd ? ::fcntl(gate_fd, F_SETFD, 0)
                                                 : ::dup2(gate_fd, kStartGateFd)) < 0) {
      exec.set_error(std::error_code(errno, std::system_category()), "child setup: start gate");
    }
  }
};

std::string host_name() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "localhost";
  return buf;
}

struct Fd {
  int fd = -1;
  Fd() = default;
  explicit Fd(int f) : fd(f) {}
  Fd(Fd&& o) noexcept : fd(o.fd) { o.fd = -1; }
  Fd& operator=(Fd&& o) noexcept {
    reset();
    fd = o.fd;
    o.fd = -1;
    return *this;
  }
  ~Fd() { reset(); }
  void reset() {
    if (fd >= 0) ::close(fd);
    fd = -1;
  }
};

}  // namespace

/// Bounds of the lines queued between two polls (all workers together).
constexpr std::size_t kMaxQueuedLines = 8192;
constexpr std::size_t kMaxQueuedBytes = std::size_t{16} << 20;

struct LocalExecutor::Impl {
  struct Worker {
    pid_t pid = 0;
    bool exited = false;  ///< the process is a zombie or reaped: never signal its pid again
    std::thread reader;
    Fd gate;  ///< the orchestrator's end of a gate not yet opened or cancelled
  };

  int cores = 1;
  std::string host = host_name();
  mutable std::mutex mutex;
  std::condition_variable ready;
  std::deque<ExecutorEvent> events;
  // Lines queued for poll(), bounded: a worker that prints faster than the orchestrator handles
  // its lines (millions of non-protocol lines) waits on its pipe instead of growing memory.
  std::condition_variable space;
  std::size_t queued_lines = 0, queued_bytes = 0;
  bool closing = false;  ///< the destructor runs: readers queue without waiting
  std::map<LaunchId, Worker> workers;
  std::vector<std::thread> finished_readers;  ///< joined by poll()
  LaunchId next_id = 1;
  std::size_t unreported = 0;  ///< launched, exit not yet returned by poll()

  void push(ExecutorEvent e) {
    {
      std::lock_guard lock(mutex);
      events.push_back(std::move(e));
    }
    ready.notify_one();
  }

  /// Whether PID has exited (a zombie not yet reaped); does not reap it.
  static bool has_exited(pid_t pid) {
    siginfo_t info{};
    return ::waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOHANG | WNOWAIT) == 0 &&
           info.si_pid == pid;
  }

  /// Queues one stdout line; a line longer than kMaxWorkerLineBytes arrives as its first
  /// kMaxWorkerLineBytes bytes behind a "[line of N bytes truncated] " marker (not an event).
  void push_line(LaunchId id, std::string text, std::size_t dropped) {
    if (!text.empty() && text.back() == '\r') text.pop_back();
    ExecutorEvent e;
    e.kind = ExecutorEvent::Kind::line;
    e.id = id;
    e.text = dropped == 0 ? std::move(text)
                          : "[line of " + std::to_string(text.size() + dropped) +
                                " bytes truncated] " + text;
    {
      std::unique_lock lock(mutex);
      space.wait(lock, [&] {
        return closing || queued_lines == 0 ||
               (queued_lines < kMaxQueuedLines && queued_bytes < kMaxQueuedBytes);
      });
      ++queued_lines;
      queued_bytes += e.text.size();
      events.push_back(std::move(e));
    }
    ready.notify_one();
  }

  /// Reader thread: forwards stdout lines until the worker has exited and its output is read,
  /// then reports the exit. The end of the worker process ends the job even if a descendant
  /// that left its process group (setsid) still holds the pipe open: the reader then stops at
  /// the output that was there when the worker exited.
  void read_worker(LaunchId id, pid_t pid, int fd) {
    std::string pending;      // the current line, at most kMaxWorkerLineBytes of it
    std::size_t dropped = 0;  // bytes of the current line beyond the cap
    char buf[65536];
    bool worker_gone = false;
    auto last_check = std::chrono::steady_clock::now();
    for (;;) {
      if (!worker_gone) {
        pollfd p{fd, POLLIN, 0};
        const int ready_fds = ::poll(&p, 1, 100);
        if (ready_fds < 0 && errno != EINTR) break;
        const auto now = std::chrono::steady_clock::now();
        if (ready_fds <= 0 || now - last_check >= std::chrono::milliseconds(100)) {
          last_check = now;
          if (has_exited(pid)) {
            // Read what is in the pipe now, without waiting for writers that outlive it.
            worker_gone = true;
            ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
          }
        }
        if (ready_fds <= 0 && !worker_gone) continue;
      }
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;  // EOF, or (after the exit) nothing more buffered: EAGAIN
      // Only the new bytes are searched for newlines: a huge line costs linear time.
      std::size_t start = 0;
      const auto count = static_cast<std::size_t>(n);
      for (;;) {
        const void* nl_ptr = std::memchr(buf + start, '\n', count - start);
        const std::size_t end =
            nl_ptr ? static_cast<std::size_t>(static_cast<const char*>(nl_ptr) - buf) : count;
        const std::size_t room =
            kMaxWorkerLineBytes - std::min(kMaxWorkerLineBytes, pending.size());
        const std::size_t take = std::min(room, end - start);
        pending.append(buf + start, take);
        dropped += end - start - take;
        if (!nl_ptr) break;
        push_line(id, std::move(pending), dropped);
        pending.clear();
        dropped = 0;
        start = end + 1;
      }
    }
    ::close(fd);
    if (!pending.empty() || dropped > 0) push_line(id, std::move(pending), dropped);  // no '\n'

    // Wait without reaping, mark exited (so nobody signals a recycled pid), then reap.
    siginfo_t info{};
    while (::waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOWAIT) != 0 &&
           errno == EINTR) {
    }
    {
      std::lock_guard lock(mutex);
      workers[id].exited = true;
    }
    int status = 0;
    pid_t r;
    do {
      r = ::waitpid(pid, &status, 0);
    } while (r < 0 && errno == EINTR);

    ExecutorEvent e;
    e.kind = ExecutorEvent::Kind::exited;
    e.id = id;
    e.pid = pid;
    e.host = host;
    if (r == pid && WIFEXITED(status)) {
      e.exit_code = WEXITSTATUS(status);
    } else if (r == pid && WIFSIGNALED(status)) {
      e.signal = WTERMSIG(status);
    } else {
      e.cause = ExitCause::lost;
      e.reason = std::string("lost: waitpid failed: ") + std::strerror(errno);
      e.transient = true;
    }
    {
      std::lock_guard lock(mutex);
      auto it = workers.find(id);
      finished_readers.push_back(std::move(it->second.reader));
      workers.erase(it);  // closes a gate still held
      events.push_back(std::move(e));
    }
    ready.notify_one();
  }

  void signal_group(LaunchId id, int sig) {
    std::lock_guard lock(mutex);
    auto it = workers.find(id);
    if (it == workers.end() || it->second.exited) return;
    ::kill(-it->second.pid, sig);
  }
};

LocalExecutor::LocalExecutor(int cores) : impl_(std::make_unique<Impl>()) {
  if (cores < 1) throw std::invalid_argument("LocalExecutor: cores must be >= 1");
  impl_->cores = cores;
}

LocalExecutor::~LocalExecutor() {
  std::vector<std::thread> readers;
  {
    std::lock_guard lock(impl_->mutex);
    impl_->closing = true;  // no poll() will make room any more
    for (auto& [id, w] : impl_->workers) {
      if (!w.exited) ::kill(-w.pid, SIGKILL);
    }
  }
  impl_->space.notify_all();
  // Readers finish once their worker is gone; they move themselves to finished_readers.
  for (;;) {
    std::unique_lock lock(impl_->mutex);
    for (auto& t : impl_->finished_readers) readers.push_back(std::move(t));
    impl_->finished_readers.clear();
    if (impl_->workers.empty()) break;
    impl_->ready.wait_for(lock, std::chrono::milliseconds(50));
  }
  for (auto& t : readers) {
    if (t.joinable()) t.join();
  }
  std::lock_guard lock(impl_->mutex);
  for (auto& t : impl_->finished_readers) {
    if (t.joinable()) t.join();
  }
}

int LocalExecutor::capacity() const {
  return impl_->cores;
}

LaunchId LocalExecutor::launch(const LaunchRequest& request) {
  if (request.argv.empty()) throw std::runtime_error("job " + request.job_id + ": empty argv");
  const std::string exe = request.argv.front();
  const std::string context = "job " + request.job_id + ": cannot start " + exe + ": ";

  const auto stderr_path = request.job_dir / kWorkerStderrFile;
  Fd err(::open(stderr_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644));
  if (err.fd < 0) {
    throw std::runtime_error(context + stderr_path.string() + ": " + std::strerror(errno));
  }
  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) {
    throw std::runtime_error(context + "pipe: " + std::strerror(errno));
  }
  Fd read_end(pipe_fds[0]), write_end(pipe_fds[1]);
  // The gate is a socket pair, not a pipe: release() sends with MSG_NOSIGNAL, so a worker that
  // died at its gate costs an EPIPE instead of a SIGPIPE. Both ends are close-on-exec: no other
  // worker inherits the orchestrator's end, so the gate closes when the orchestrator dies.
  Fd gate_ours, gate_theirs;
  if (request.gated) {
    int gate_fds[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, gate_fds) != 0) {
      throw std::runtime_error(context + "start gate: " + std::strerror(errno));
    }
    gate_ours = Fd(gate_fds[0]);
    gate_theirs = Fd(gate_fds[1]);
  }

  ChildSetup setup;
  setup.stdout_fd = write_end.fd;
  setup.stderr_fd = err.fd;
  setup.gate_fd = gate_theirs.fd;
  std::vector<std::string> args(request.argv.begin() + 1, request.argv.end());

  LaunchId id = 0;
  pid_t pid = 0;
  {
    // Hold the lock across fork so the reader cannot report an exit before the worker entry
    // exists.
    std::lock_guard lock(impl_->mutex);
    try {
      // vfork: the parent waits only for the child's exec, not for a copy of its address space
      // (10x faster launches on a busy machine); ChildSetup makes only system calls.
      bp::child child(bp::exe = exe, bp::args = args, bp::std_in < bp::null,
                      bp::start_dir = request.job_dir.string(), setup, bp::posix::use_vfork);
      pid = child.id();
      child.detach();  // reaped by the reader thread with waitpid
    } catch (const std::exception& e) {
      throw std::runtime_error(context + e.what());
    }
    id = impl_->next_id++;
    ++impl_->unreported;
    auto& w = impl_->workers[id];
    w.pid = pid;
    w.gate = std::move(gate_ours);
    gate_theirs.reset();  // the child holds its end alone: its gate closes when ours does
    ExecutorEvent started;
    started.kind = ExecutorEvent::Kind::started;
    started.id = id;
    started.pid = pid;
    started.host = impl_->host;
    impl_->events.push_back(std::move(started));
    write_end.reset();  // the child holds the only write end now
    const int fd = read_end.fd;
    read_end.fd = -1;
    w.reader = std::thread([impl = impl_.get(), id, pid, fd] { impl->read_worker(id, pid, fd); });
  }
  impl_->ready.notify_one();
  return id;
}

std::vector<ExecutorEvent> LocalExecutor::poll(std::chrono::milliseconds timeout) {
  std::vector<ExecutorEvent> out;
  std::vector<std::thread> to_join;
  {
    std::unique_lock lock(impl_->mutex);
    impl_->ready.wait_for(lock, timeout, [&] { return !impl_->events.empty(); });
    out.assign(std::make_move_iterator(impl_->events.begin()),
               std::make_move_iterator(impl_->events.end()));
    impl_->events.clear();
    impl_->queued_lines = 0;
    impl_->queued_bytes = 0;
    for (const auto& e : out) {
      if (e.kind == ExecutorEvent::Kind::exited) --impl_->unreported;
    }
    to_join.swap(impl_->finished_readers);
  }
  impl_->space.notify_all();
  for (auto& t : to_join) {
    if (t.joinable()) t.join();
  }
  return out;
}

void LocalExecutor::terminate(LaunchId id) {
  impl_->signal_group(id, SIGTERM);
}

void LocalExecutor::kill(LaunchId id) {
  impl_->signal_group(id, SIGKILL);
}

bool LocalExecutor::supports_gated_launch() const {
  return true;
}

bool LocalExecutor::release(LaunchId id) {
  std::lock_guard lock(impl_->mutex);
  auto it = impl_->workers.find(id);
  if (it == impl_->workers.end() || it->second.gate.fd < 0) return false;
  const char go = 'g';
  ssize_t sent = 0;
  do {
    sent = ::send(it->second.gate.fd, &go, 1, MSG_NOSIGNAL);
  } while (sent < 0 && errno == EINTR);
  it->second.gate.reset();
  return sent == 1;
}

void LocalExecutor::cancel(LaunchId id) {
  std::lock_guard lock(impl_->mutex);
  auto it = impl_->workers.find(id);
  if (it != impl_->workers.end()) it->second.gate.reset();
}

std::size_t LocalExecutor::active() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->unreported;
}

int hardware_cores() {
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

}  // namespace rheo
