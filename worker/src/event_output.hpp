#pragma once
// The protocol's event lines on stdout (docs/worker-protocol.md): only rank 0 writes them.
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "rheo/protocol.hpp"

namespace rheo::worker {

/// Writes the event TYPE with FIELDS as one line to stdout and flushes it.
inline void emit_event_line(EventType type, const nlohmann::json& fields) {
  const std::string line = encode_event(type, fields) + "\n";
  std::fwrite(line.data(), 1, line.size(), stdout);
  std::fflush(stdout);
}

/// emit_event_line on the rank that speaks the protocol (rank 0); a no-op on the others.
class Emitter {
 public:
  explicit Emitter(bool active) : active_(active) {}
  void operator()(EventType type, const nlohmann::json& fields) const {
    if (active_) emit_event_line(type, fields);
  }

 private:
  bool active_;
};

}  // namespace rheo::worker
