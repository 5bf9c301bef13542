#include "rheo/util/substitute.hpp"

namespace rheo::util {

std::string substitute(std::string_view text, const std::vector<Substitution>& values) {
  std::string out;
  out.reserve(text.size());
  std::size_t at = 0;
  while (at < text.size()) {
    const Substitution* match = nullptr;
    for (const auto& value : values) {
      if (!value.first.empty() && text.substr(at, value.first.size()) == value.first) {
        match = &value;
        break;
      }
    }
    if (match != nullptr) {
      out += match->second;
      at += match->first.size();
    } else {
      out += text[at++];
    }
  }
  return out;
}

std::vector<std::string> substitute_all(const std::vector<std::string>& argv,
                                        const std::vector<Substitution>& values) {
  std::vector<std::string> out;
  out.reserve(argv.size());
  for (const auto& arg : argv) out.push_back(substitute(arg, values));
  return out;
}

}  // namespace rheo::util
