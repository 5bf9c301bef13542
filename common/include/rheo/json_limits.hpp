#pragma once
// Limits on untrusted JSON text (campaign files, worker output, files a worker left behind).
// nlohmann::json's parser is iterative, but serialising, comparing and validating a document
// recurse once per nesting level: 80,000 nested arrays overflow the stack. Every parse of text
// that did not come from this program checks the nesting first.
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace rheo {

/// Deepest nesting of arrays and objects accepted in any untrusted JSON text. Real documents
/// (campaigns, results) nest at most 6 levels.
inline constexpr int kMaxJsonDepth = 64;

/// Where TEXT's nesting of '[' / '{' (outside string literals) first exceeds MAX_DEPTH: the
/// zero-based byte offset of the bracket that opens level MAX_DEPTH + 1. nullopt if it never
/// does. Linear in TEXT, no recursion, no allocation; it does not check the syntax (the parser
/// does that afterwards).
std::optional<std::size_t> json_depth_exceeded_at(std::string_view text,
                                                  int max_depth = kMaxJsonDepth);

/// The first byte offset of TEXT, outside JSON string literals, for which AT(offset) is true;
/// nullopt if none. A string literal (its quotes and its escapes included) is skipped whole, so
/// AT never sees a byte inside one. Linear in TEXT, no allocation, no syntax check.
template <class Predicate>
std::optional<std::size_t> find_outside_json_strings(std::string_view text, Predicate at) {
  bool in_string = false;
  bool escaped = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (at(i)) {
      return i;
    }
  }
  return std::nullopt;
}

/// "nested deeper than 64 levels of arrays/objects" (the message of every depth refusal).
std::string json_depth_message(int max_depth = kMaxJsonDepth);

}  // namespace rheo
