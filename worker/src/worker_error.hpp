#pragma once
// The worker's failure with the protocol's error kind: run_worker turns it into the `error`
// event {"message": what(), "kind": kind()} (docs/worker-protocol.md).
#include <stdexcept>
#include <string>
#include <utility>

namespace rheo::worker {

class WorkerError : public std::runtime_error {
 public:
  WorkerError(std::string kind, const std::string& message)
      : std::runtime_error(message), kind_(std::move(kind)) {}
  const std::string& kind() const { return kind_; }

 private:
  std::string kind_;
};

}  // namespace rheo::worker
