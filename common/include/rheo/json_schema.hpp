#pragma once
// JSON Schema validation (valijson, draft 7) with errors as JSON pointers.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace rheo {

struct SchemaIssue {
  std::string pointer;  ///< JSON pointer into the validated document ("" = root)
  std::string message;  ///< what was expected vs found
};

/// Validates DOC against SCHEMA_TEXT (a JSON Schema document). Returns every issue found, the
/// most specific first; empty means valid. Throws std::invalid_argument if the schema is bad.
std::vector<SchemaIssue> validate_against_schema(const nlohmann::json& doc,
                                                 const std::string& schema_text);

/// One JSON pointer reference token, escaped per RFC 6901 ('~' -> "~0", '/' -> "~1").
std::string escape_json_pointer_token(const std::string& token);

/// Short description of a JSON value's type ("string", "integer", "number", "object", ...).
std::string json_type_name(const nlohmann::json& value);

}  // namespace rheo
