#pragma once
// Progress: the "done N | running N | failed N | left N | ETA ..." line of `rheosweep run`,
// redrawn in place on a terminal (live) or appended to each job's log line (plain).
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <string>

namespace rheo::run_detail {

/// "1h02m", "3m07s", "12s"; "?" for a negative or absurd duration.
std::string format_duration(double seconds);

class Progress {
 public:
  Progress(bool live, std::size_t total, double total_cost)
      : live_(live),
        total_(total),
        total_cost_(total_cost),
        started_(std::chrono::steady_clock::now()) {}

  void finished(double cost) {
    ++done_;
    done_cost_ += cost;
  }
  void failed(double cost) {
    ++failed_;
    done_cost_ += cost;
  }
  void set_running(std::size_t running) { running_ = running; }
  /// A job placement created during the run.
  void add_job(double cost) {
    ++total_;
    total_cost_ += cost;
  }

  /// Call before writing a log line (clears the live line).
  void clear() {
    if (live_ && shown_) {
      std::fputs("\r\033[K", stderr);
      shown_ = false;
    }
  }
  /// Redraws the live line (at most every 200 ms unless FORCE).
  void draw(bool force = false) {
    if (!live_) return;
    const auto now = std::chrono::steady_clock::now();
    if (!force && shown_ && now - last_draw_ < std::chrono::milliseconds(200)) return;
    last_draw_ = now;
    std::fprintf(stderr, "\r\033[K%s", line().c_str());
    std::fflush(stderr);
    shown_ = true;
  }
  void finish_line() {
    if (live_ && shown_) {
      std::fputc('\n', stderr);
      shown_ = false;
    }
  }
  /// In a log (no live line): " [done ... | ETA ...]" to append to a job's line.
  std::string plain_suffix() const { return live_ ? "" : " [" + line() + "]"; }
  std::string line() const {
    const std::size_t left = total_ - done_ - failed_;
    std::string eta = "?";
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
    if (done_cost_ > 0 && total_cost_ > done_cost_) {
      eta = format_duration(elapsed * (total_cost_ - done_cost_) / done_cost_);
    } else if (left == 0) {
      eta = "0s";
    }
    char buf[200];
    // running_ is the scheduler's count before the jobs that just ended are reported: a job
    // that is running is also left, so never more than `left` are running.
    std::snprintf(buf, sizeof buf, "done %zu | running %zu | failed %zu | left %zu | ETA %s", done_,
                  std::min(running_, left), failed_, left, eta.c_str());
    return buf;
  }

 private:
  bool live_;
  std::size_t total_, done_ = 0, failed_ = 0, running_ = 0;
  double total_cost_, done_cost_ = 0;
  std::chrono::steady_clock::time_point started_, last_draw_{};
  bool shown_ = false;
};

}  // namespace rheo::run_detail
