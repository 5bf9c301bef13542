#pragma once
// rheosweep's log: spdlog to stderr, control characters of a message shown as escapes.

namespace rheo::cli {

/// Makes the default spdlog logger write to stderr ("level: message" on a terminal, with a
/// timestamp otherwise); a message's control characters other than newline and tab reach the
/// terminal as escapes.
void setup_logging();

}  // namespace rheo::cli
