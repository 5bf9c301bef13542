#include <algorithm>
#include <cctype>
#include <cstdint>
#include <optional>
#include <set>
#include <string_view>

#include "campaign_detail.hpp"
#include "rheo/json_schema.hpp"
#include "rheo/util/encode.hpp"

namespace rheo::embedded {
extern const char* const campaign_schema;
}

namespace rheo::campaign_detail {
namespace {

using nlohmann::json;

bool has_type(const json& value, const std::string& type) {
  if (type == "integer") return value.is_number_integer();
  if (type == "number") return value.is_number();
  if (type == "string") return value.is_string();
  if (type == "array") return value.is_array();
  if (type == "object") return value.is_object();
  if (type == "boolean") return value.is_boolean();
  if (type == "null") return value.is_null();
  return false;
}

// The subschemas that apply to VALUE given SCHEMA: SCHEMA itself, what its $ref, allOf members
// and the chosen branch of a type-based if/then/else lead to. Enough for our own schema,
// which uses nothing else to combine subschemas.
void collect_applicable(const json& root, const json& schema, const json* value,
                        std::vector<const json*>& out, int depth = 0) {
  if (!schema.is_object() || depth > 32) return;
  out.push_back(&schema);
  if (auto ref = schema.find("$ref"); ref != schema.end() && ref->is_string()) {
    const std::string target = ref->get<std::string>();
    if (target.rfind('#', 0) == 0) {
      const json::json_pointer pointer(target.substr(1));
      if (root.contains(pointer)) collect_applicable(root, root.at(pointer), value, out, depth + 1);
    }
  }
  if (auto all = schema.find("allOf"); all != schema.end() && all->is_array()) {
    for (const auto& member : *all) collect_applicable(root, member, value, out, depth + 1);
  }
  if (auto cond = schema.find("if"); cond != schema.end() && value != nullptr) {
    std::optional<bool> matches;
    if (auto type = cond->find("type"); type != cond->end() && type->is_string()) {
      matches = has_type(*value, type->get<std::string>());
    }
    if (matches) {
      const char* branch = *matches ? "then" : "else";
      if (auto chosen = schema.find(branch); chosen != schema.end()) {
        collect_applicable(root, *chosen, value, out, depth + 1);
      }
    }
  }
}

const json kEmpty = json::object();

// Subschemas applying to the value at POINTER (an RFC 6901 pointer into DOC).
std::vector<const json*> applicable_at(const json& root, const json& doc,
                                       const std::string& pointer) {
  std::vector<const json*> current;
  collect_applicable(root, root, &doc, current);
  const json* value = &doc;
  std::vector<std::string> tokens;
  {
    json::json_pointer p(pointer);
    while (!p.empty()) {
      tokens.insert(tokens.begin(), p.back());
      p.pop_back();
    }
  }
  for (const auto& token : tokens) {
    const json* child = nullptr;
    if (value != nullptr && value->is_object()) {
      if (auto it = value->find(token); it != value->end()) child = &*it;
    } else if (value != nullptr && value->is_array()) {
      const bool numeric =
          !token.empty() && std::all_of(token.begin(), token.end(),
                                        [](unsigned char c) { return std::isdigit(c) != 0; });
      if (numeric) {
        const auto index = std::stoul(token);
        if (index < value->size()) child = &(*value)[index];
      }
    }
    std::vector<const json*> next;
    for (const json* schema : current) {
      if (value != nullptr && value->is_array()) {
        if (auto items = schema->find("items"); items != schema->end() && items->is_object()) {
          collect_applicable(root, *items, child, next);
        }
        continue;
      }
      const json& properties = schema->contains("properties") ? schema->at("properties") : kEmpty;
      if (properties.is_object() && properties.contains(token)) {
        collect_applicable(root, properties.at(token), child, next);
        continue;
      }
      if (auto extra = schema->find("additionalProperties");
          extra != schema->end() && extra->is_object()) {
        collect_applicable(root, *extra, child, next);
      }
    }
    current = std::move(next);
    value = child;
  }
  return current;
}

const json* find_keyword(const std::vector<const json*>& schemas, const char* keyword) {
  for (const json* schema : schemas) {
    if (auto it = schema->find(keyword); it != schema->end()) return &*it;
  }
  return nullptr;
}

std::string expected_types(const std::vector<const json*>& schemas) {
  const json* type = find_keyword(schemas, "type");
  if (type == nullptr) return "a value of another type";
  if (type->is_string()) return type->get<std::string>();
  std::string out;
  for (std::size_t i = 0; i < type->size(); ++i) {
    if (i > 0) out += i + 1 == type->size() ? " or " : ", ";
    out += (*type)[i].get<std::string>();
  }
  return out;
}

std::set<std::string> property_names(const std::vector<const json*>& schemas) {
  std::set<std::string> names;
  for (const json* schema : schemas) {
    if (auto props = schema->find("properties"); props != schema->end()) {
      for (const auto& [name, unused] : props->items()) names.insert(name);
    }
  }
  return names;
}

std::string allowed_properties(const std::vector<const json*>& schemas) {
  std::string out;
  for (const auto& name : property_names(schemas)) out += (out.empty() ? "" : ", ") + name;
  return out;
}

// Levenshtein distance, case-insensitive: how far a misspelt key is from a known one.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (same ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// "did you mean \"max_steps\"? " when one known key is close to NAME, else "".
std::string suggestion(const std::string& name, const std::vector<const json*>& schemas) {
  std::string best;
  std::size_t best_distance = std::max<std::size_t>(2, name.size() / 4) + 1;
  for (const auto& candidate : property_names(schemas)) {
    const std::size_t distance = edit_distance(name, candidate);
    if (distance < best_distance) {
      best = candidate;
      best_distance = distance;
    }
  }
  return best.empty() ? "" : "did you mean \"" + best + "\"? ";
}

std::string quoted_between(const std::string& text, char open, char close) {
  const auto start = text.find(open);
  if (start == std::string::npos) return "";
  const auto end = text.find(close, start + 1);
  if (end == std::string::npos) return "";
  return text.substr(start + 1, end - start - 1);
}

bool starts_with(const std::string& text, std::string_view prefix) {
  return text.rfind(prefix, 0) == 0;
}

// Reports that only say "something below failed"; the specific report is also present.
bool is_container_report(const std::string& message) {
  static const std::string_view prefixes[] = {
      "Failed to validate against schema associated with property name",
      "Failed to validate item #",
      "Failed to validate against a conditional schema",
      "Failed to validate against additional properties schema",
      "Failed to validate against child schema",
      "Failed to validate against schema associated with pattern",
  };
  return std::any_of(std::begin(prefixes), std::end(prefixes),
                     [&](std::string_view prefix) { return starts_with(message, prefix); });
}

std::string number_text(const json* bound) {
  return bound == nullptr ? "?" : bound->dump();
}

std::optional<CampaignIssue> rewrite(const SchemaIssue& issue, const json& doc) {
  const std::string& text = issue.message;
  if (is_container_report(text)) return std::nullopt;
  const json& root = campaign_schema();
  const auto schemas = applicable_at(root, doc, issue.pointer);
  const json::json_pointer pointer(issue.pointer);
  const json* value = doc.contains(pointer) ? &doc.at(pointer) : nullptr;
  const std::string found = value == nullptr ? "nothing" : describe_value(*value);

  if (starts_with(text, "Missing required property")) {
    const std::string name = quoted_between(text, '\'', '\'');
    const std::string where = issue.pointer + "/" + escape_json_pointer_token(name);
    const auto target = applicable_at(root, doc, where);
    return CampaignIssue{where,
                         "missing required property (expected " + expected_types(target) + ")"};
  }
  if (starts_with(text, "Object contains a property that could not be validated")) {
    const std::string tail = text.substr(text.find(':') + 1);
    const std::string name = quoted_between(tail, '\'', '\'');
    return CampaignIssue{issue.pointer + "/" + escape_json_pointer_token(name),
                         "unknown property; " + suggestion(name, schemas) +
                             "expected one of: " + allowed_properties(schemas)};
  }
  if (starts_with(text, "Value type not permitted")) {
    const bool self_describing = value == nullptr || value->is_null();
    return CampaignIssue{issue.pointer, "expected " + expected_types(schemas) + ", found " +
                                            (self_describing ? "" : json_type_name(*value) + " ") +
                                            found};
  }
  if (starts_with(text, "Expected number greater than or equal to")) {
    return CampaignIssue{
        issue.pointer,
        "must be >= " + number_text(find_keyword(schemas, "minimum")) + ", found " + found};
  }
  if (starts_with(text, "Expected number greater than")) {
    const json* bound = find_keyword(schemas, "exclusiveMinimum");
    if (bound == nullptr) bound = find_keyword(schemas, "minimum");
    return CampaignIssue{issue.pointer, "must be > " + number_text(bound) + ", found " + found};
  }
  if (starts_with(text, "Expected number less than or equal to")) {
    return CampaignIssue{
        issue.pointer,
        "must be <= " + number_text(find_keyword(schemas, "maximum")) + ", found " + found};
  }
  if (starts_with(text, "Expected number less than")) {
    const json* bound = find_keyword(schemas, "exclusiveMaximum");
    if (bound == nullptr) bound = find_keyword(schemas, "maximum");
    return CampaignIssue{issue.pointer, "must be < " + number_text(bound) + ", found " + found};
  }
  if (starts_with(text, "Value should be a multiple of")) {
    return CampaignIssue{issue.pointer, "must be a whole number, found " + found};
  }
  if (starts_with(text, "Array should contain no fewer than")) {
    return CampaignIssue{issue.pointer, "must have at least " +
                                            number_text(find_keyword(schemas, "minItems")) +
                                            " element(s), found " + found};
  }
  if (starts_with(text, "Elements at indexes #")) {
    // "Elements at indexes #0 and #2 violate uniqueness constraint."
    const auto first = text.find('#');
    const auto second = text.find('#', first + 1);
    const std::string a = text.substr(first + 1, text.find(' ', first) - first - 1);
    const std::string b = text.substr(second + 1, text.find(' ', second) - second - 1);
    const std::string where = issue.pointer + "/" + b;
    const json::json_pointer item(where);
    const std::string duplicate = doc.contains(item) ? describe_value(doc.at(item)) : "?";
    return CampaignIssue{where, "duplicate value " + duplicate + " (same as element " + a +
                                    "); expected unique values"};
  }
  if (starts_with(text, "String should be no fewer than")) {
    return CampaignIssue{issue.pointer, "must not be empty, found " + found};
  }
  if (starts_with(text, "String should be no more than")) {
    return CampaignIssue{issue.pointer, "must be at most " +
                                            number_text(find_keyword(schemas, "maxLength")) +
                                            " characters, found " + found};
  }
  if (starts_with(text, "Failed to match regex specified by 'pattern'")) {
    const json* pattern = find_keyword(schemas, "pattern");
    return CampaignIssue{issue.pointer, "expected a string matching " +
                                            (pattern ? pattern->get<std::string>() : "?") +
                                            ", found " + found};
  }
  if (starts_with(text, "Failed to match against any enum values")) {
    const json* values = find_keyword(schemas, "enum");
    return CampaignIssue{issue.pointer,
                         "expected one of " + (values ? values->dump() : "?") + ", found " + found};
  }
  if (starts_with(text, "Object should have no fewer than")) {
    return CampaignIssue{issue.pointer, "must not be empty; expected at least one of: " +
                                            allowed_properties(schemas)};
  }
  return CampaignIssue{issue.pointer, text + " (found " + found + ")"};
}

// Replaces each string (value or key) longer than kMaxCampaignString in VALUE by its first
// kMaxCampaignString characters, recording an issue at its pointer WHERE, and each unsigned
// integer above 2^63-1 by 2^63-1; records an issue for each string or key with a control
// character (a newline in a Slurm setting would become a shell line of the batch script;
// only /description may have newlines and tabs). Recurses once per nesting level (the text was
// checked against kMaxJsonDepth before it was parsed).
void shorten_long_strings(json& value, const std::string& where, std::set<std::string>& pointers,
                          std::vector<CampaignIssue>& issues) {
  auto report = [&](const std::string& pointer, std::size_t size, const char* what) {
    pointers.insert(pointer);
    issues.push_back({pointer, std::string(what) + " of " + std::to_string(size) +
                                   " characters; expected at most " +
                                   std::to_string(kMaxCampaignString)});
  };
  if (value.is_number_unsigned() &&
      value.get<std::uint64_t>() > static_cast<std::uint64_t>(INT64_MAX)) {
    // valijson reads integers as int64_t: 2^64-1 would be checked as -1 ("must be >= 0").
    // Any bound of the schema lies below 2^63, so 2^63-1 stands in for the check.
    value = INT64_MAX;
  } else if (value.is_string()) {
    auto& text = value.get_ref<std::string&>();
    if (text.size() > kMaxCampaignString) {
      report(where, text.size(), "string");
      text.resize(kMaxCampaignString);
    }
    std::string checked = text;
    if (where == "/description")  // free text: line breaks and tabs are its own
      std::replace_if(
          checked.begin(), checked.end(),
          [](char c) { return c == '\n' || c == '\r' || c == '\t'; }, ' ');
    if (auto problem = util::control_character_problem(checked)) {
      pointers.insert(where);
      issues.push_back({where, *problem});
    }
  } else if (value.is_array()) {
    for (std::size_t i = 0; i < value.size(); ++i) {
      shorten_long_strings(value[i], where + "/" + std::to_string(i), pointers, issues);
    }
  } else if (value.is_object()) {
    std::vector<std::string> long_keys;
    for (auto it = value.begin(); it != value.end(); ++it) {
      if (it.key().size() > kMaxCampaignString) {
        long_keys.push_back(it.key());
      } else if (auto problem = util::control_character_problem(it.key())) {
        const std::string pointer = where + "/" + escape_json_pointer_token(it.key());
        pointers.insert(pointer);
        issues.push_back({where, "key " + *problem});
      } else {
        shorten_long_strings(it.value(), where + "/" + escape_json_pointer_token(it.key()),
                             pointers, issues);
      }
    }
    for (const auto& key : long_keys) {
      report(where + "/" + escape_json_pointer_token(key.substr(0, 40)) + "...", key.size(), "key");
      value.erase(key);
    }
  }
}

}  // namespace

const nlohmann::json& campaign_schema() {
  static const json schema = json::parse(embedded::campaign_schema);
  return schema;
}

std::string describe_value(const nlohmann::json& value) {
  std::string text = value.dump();
  constexpr std::size_t kMax = 60;
  if (text.size() > kMax) text = text.substr(0, kMax - 3) + "...";
  return text;
}

std::vector<CampaignIssue> schema_issues(const nlohmann::json& doc) {
  std::vector<CampaignIssue> out;
  // Schema patterns are matched with std::regex, which recurses once per character: a name of
  // 100k characters overflows the stack. Strings longer than any real value are reported here
  // and validated as a shortened copy, so the schema's own checks still run on the rest.
  std::set<std::string> too_long;
  json shortened = doc;
  shorten_long_strings(shortened, "", too_long, out);
  for (const auto& issue : validate_against_schema(shortened, embedded::campaign_schema)) {
    if (too_long.count(issue.pointer)) continue;
    auto rewritten = rewrite(issue, doc);
    if (!rewritten) continue;
    const bool seen = std::any_of(out.begin(), out.end(), [&](const CampaignIssue& other) {
      return other.where == rewritten->where && other.message == rewritten->message;
    });
    if (!seen) out.push_back(std::move(*rewritten));
  }
  return out;
}

}  // namespace rheo::campaign_detail
