#include "database_reads.hpp"

namespace rheo::cli {

std::unique_ptr<Store> open_existing(const std::filesystem::path& db) {
  if (!std::filesystem::exists(db)) throw StoreError(db.string() + ": no such database");
  return Store::open(db, Store::Mode::read_only);
}

std::string output_stopped_after(std::int64_t rows) {
  if (rows == 0) return "; nothing was printed";
  return "; the output stops after row " + std::to_string(rows) + " and is incomplete";
}

}  // namespace rheo::cli
