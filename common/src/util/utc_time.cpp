#include "rheo/util/utc_time.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>

namespace rheo::util {
namespace {

std::string utc_text(std::chrono::system_clock::time_point when, bool with_ms) {
  const std::time_t seconds = std::chrono::system_clock::to_time_t(when);
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char text[40];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &tm);
  if (!with_ms) return std::string(text) + "Z";
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(when.time_since_epoch()).count() % 1000;
  char out[48];
  std::snprintf(out, sizeof out, "%s.%03dZ", text, static_cast<int>(ms));
  return out;
}

}  // namespace

std::string utc_now() {
  return utc_text(std::chrono::system_clock::now(), false);
}

std::string utc_now_ms() {
  return utc_text(std::chrono::system_clock::now(), true);
}

}  // namespace rheo::util
