#include "rheo/json_limits.hpp"

namespace rheo {

std::optional<std::size_t> json_depth_exceeded_at(std::string_view text, int max_depth) {
  int depth = 0;
  return find_outside_json_strings(text, [&](std::size_t i) {
    switch (text[i]) {
      case '[':
      case '{':
        return ++depth > max_depth;
      case ']':
      case '}':
        if (depth > 0) --depth;
        return false;
      default:
        return false;
    }
  });
}

std::string json_depth_message(int max_depth) {
  return "nested deeper than " + std::to_string(max_depth) +
         " levels of arrays/objects (refused: no real document nests that deep)";
}

}  // namespace rheo
