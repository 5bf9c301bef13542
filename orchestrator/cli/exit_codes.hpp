#pragma once
// rheosweep's exit codes (docs/cli.md): 0 success, 1 runtime failure, 2 bad input.
#include <stdexcept>

namespace rheo::cli {

inline constexpr int kExitSuccess = 0;
inline constexpr int kExitRuntime = 1;
inline constexpr int kExitBadInput = 2;

/// Bad input (exit 2) found by the CLI itself.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace rheo::cli
