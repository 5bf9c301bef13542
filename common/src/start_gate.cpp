#include "rheo/start_gate.hpp"

#include <unistd.h>

#include <cerrno>
#include <charconv>

namespace rheo {

std::optional<int> parse_start_gate(std::string_view text) {
  int fd = -1;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, fd);
  if (text.empty() || ec != std::errc() || ptr != end || fd < 0) return std::nullopt;
  return fd;
}

bool wait_for_start_gate(int fd) {
  char byte = 0;
  ssize_t n = 0;
  do {
    n = ::read(fd, &byte, 1);
  } while (n < 0 && errno == EINTR);
  ::close(fd);
  return n == 1;
}

}  // namespace rheo
