#include "rheo/json_schema.hpp"

#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validation_results.hpp>
#include <valijson/validator.hpp>

namespace rheo {
namespace {

// valijson reports contexts like ["<root>", "[states]", "[3]", "[P]"]; turn them into
// "/states/3/P" (RFC 6901 escaping).
std::string context_to_pointer(const std::vector<std::string>& context) {
  std::string pointer;
  for (const auto& part : context) {
    if (part == "<root>") continue;
    std::string token = part;
    if (token.size() >= 2 && token.front() == '[' && token.back() == ']') {
      token = token.substr(1, token.size() - 2);
    }
    if (token.size() >= 2 && token.front() == '"' && token.back() == '"') {
      token = token.substr(1, token.size() - 2);
    }
    pointer += "/" + escape_json_pointer_token(token);
  }
  return pointer;
}

}  // namespace

std::string escape_json_pointer_token(const std::string& token) {
  std::string escaped;
  for (char c : token) {
    if (c == '~') {
      escaped += "~0";
    } else if (c == '/') {
      escaped += "~1";
    } else {
      escaped += c;
    }
  }
  return escaped;
}

std::string json_type_name(const nlohmann::json& value) {
  if (value.is_null()) return "null";
  if (value.is_boolean()) return "boolean";
  if (value.is_number_integer()) return "integer";
  if (value.is_number()) return "number";
  if (value.is_string()) return "string";
  if (value.is_array()) return "array";
  return "object";
}

namespace {

/// SCHEMA_TEXT parsed, once per distinct text for the life of the process: the job schema is
/// checked for every job of a run (10^5 parses of it cost seconds).
const valijson::Schema& parsed_schema(const std::string& schema_text) {
  static std::mutex mutex;
  static std::map<std::string, std::unique_ptr<valijson::Schema>> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  auto& slot = cache[schema_text];
  if (slot) return *slot;
  nlohmann::json schema_doc;
  try {
    schema_doc = nlohmann::json::parse(schema_text);
  } catch (const nlohmann::json::parse_error& e) {
    cache.erase(schema_text);
    throw std::invalid_argument(std::string("schema is not valid JSON: ") + e.what());
  }
  auto schema = std::make_unique<valijson::Schema>();
  valijson::SchemaParser parser;
  valijson::adapters::NlohmannJsonAdapter schema_adapter(schema_doc);
  try {
    parser.populateSchema(schema_adapter, *schema);
  } catch (const std::exception& e) {
    cache.erase(schema_text);
    throw std::invalid_argument(std::string("bad schema: ") + e.what());
  }
  slot = std::move(schema);
  return *slot;
}

}  // namespace

std::vector<SchemaIssue> validate_against_schema(const nlohmann::json& doc,
                                                 const std::string& schema_text) {
  const valijson::Schema& schema = parsed_schema(schema_text);
  valijson::Validator validator(valijson::Validator::kStrongTypes);
  valijson::ValidationResults results;
  valijson::adapters::NlohmannJsonAdapter doc_adapter(doc);
  std::vector<SchemaIssue> issues;
  if (validator.validate(schema, doc_adapter, &results)) return issues;
  valijson::ValidationResults::Error error;
  while (results.popError(error)) {
    issues.push_back({context_to_pointer(error.context), error.description});
  }
  // valijson lists the enclosing failures first ("Failed to validate against schema
  // associated with property name 'x'"); the deepest pointer is the most specific.
  std::stable_sort(issues.begin(), issues.end(), [](const SchemaIssue& a, const SchemaIssue& b) {
    return a.pointer.size() > b.pointer.size();
  });
  return issues;
}

}  // namespace rheo
