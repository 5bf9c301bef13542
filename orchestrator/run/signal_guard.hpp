#pragma once
// SignalGuard: SIGINT, SIGTERM and SIGHUP stop a run gracefully (workers checkpoint); a second
// one kills the workers. The handler only records the signal; run_campaign's loop reads it.
#include <atomic>
#include <csignal>

namespace rheo::run_detail {

/// The last stop signal received (0: none) and how many were received, since the newest
/// SignalGuard was made.
extern std::atomic<int> g_signal;
extern std::atomic<int> g_signal_count;

/// Installs SIGINT/SIGTERM/SIGHUP handlers for the life of the object; ignores SIGPIPE. A hang-up
/// (the terminal or ssh session of `run` closed) stops like SIGTERM: workers checkpoint.
class SignalGuard {
 public:
  SignalGuard();
  ~SignalGuard();
  SignalGuard(const SignalGuard&) = delete;
  SignalGuard& operator=(const SignalGuard&) = delete;

 private:
  struct sigaction old_int_ {
  }, old_term_{}, old_hup_{}, old_pipe_{};
};

}  // namespace rheo::run_detail
