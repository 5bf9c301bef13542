#pragma once
// `rheosweep status`: the Store's typed summary as text (a table per campaign, the running
// attempts and every failed job with its reason) or as the JSON document of docs/database.md.
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>

#include "rheo/store.hpp"

namespace rheo::cli {

/// The `--json` document (docs/database.md, "status").
nlohmann::json status_to_json(const StatusSummary& summary);

/// The text of `rheosweep status --db DB_NAME`.
void print_status(const StatusSummary& summary, const std::string& db_name, std::ostream& out);

}  // namespace rheo::cli
