#include "signal_guard.hpp"

namespace rheo::run_detail {

std::atomic<int> g_signal{0};
std::atomic<int> g_signal_count{0};

namespace {

extern "C" void on_stop_signal(int sig) {
  g_signal.store(sig);
  g_signal_count.fetch_add(1);
}

}  // namespace

SignalGuard::SignalGuard() {
  g_signal = 0;
  g_signal_count = 0;
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int_);
  sigaction(SIGTERM, &sa, &old_term_);
  sigaction(SIGHUP, &sa, &old_hup_);
  struct sigaction ign {};
  ign.sa_handler = SIG_IGN;
  sigemptyset(&ign.sa_mask);
  sigaction(SIGPIPE, &ign, &old_pipe_);
}

SignalGuard::~SignalGuard() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
  sigaction(SIGHUP, &old_hup_, nullptr);
  sigaction(SIGPIPE, &old_pipe_, nullptr);
}

}  // namespace rheo::run_detail
