#pragma once
// What the reading commands (status, query, export) share: an existing database opened
// read-only, and the bounds on a query's or an export's rows and time.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "rheo/store.hpp"

namespace rheo::cli {

/// DB opened read-only; throws StoreError "DB: no such database" when it does not exist (it is
/// never created).
std::unique_ptr<Store> open_existing(const std::filesystem::path& db);

/// --max-rows and --timeout of query and export.
struct ReadBounds {
  std::int64_t max_rows = 0;  ///< 0: no bound
  double timeout_s = 0;       ///< 0: no limit
  Store::ReadLimits limits() const {
    return {max_rows, std::chrono::milliseconds(static_cast<std::int64_t>(timeout_s * 1000.0))};
  }
};

/// What a streamed output that stopped after ROWS rows has printed, for its error message
/// ("; nothing was printed", "; the output stops after row 12 and is incomplete").
std::string output_stopped_after(std::int64_t rows);

}  // namespace rheo::cli
