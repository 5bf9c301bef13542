#include "rheo/util/json_splice.hpp"

#include <stdexcept>

namespace rheo::util {

JsonSplice::JsonSplice(nlohmann::json doc, const std::vector<std::string>& keys) {
  // A marker no value can be: a string holding control characters and the key.
  const auto marker = [](const std::string& key) { return "\x01" + key + "\x01"; };
  for (const auto& key : keys) doc[key] = marker(key);
  const std::string text = doc.dump();
  std::size_t from = 0;
  for (const auto& key : keys) {
    const std::string quoted = nlohmann::json(marker(key)).dump();
    const std::size_t at = text.find(quoted, from);
    if (at == std::string::npos) {
      throw std::logic_error("JsonSplice: key " + key + " is not where the dump writes it");
    }
    pieces_.push_back(text.substr(from, at - from));
    from = at + quoted.size();
  }
  pieces_.push_back(text.substr(from));
}

std::string JsonSplice::fill(const std::vector<nlohmann::json>& values) const {
  if (values.size() + 1 != pieces_.size()) {
    throw std::logic_error("JsonSplice::fill: wrong number of values");
  }
  std::string out = pieces_[0];
  for (std::size_t i = 0; i < values.size(); ++i) {
    out += values[i].dump();
    out += pieces_[i + 1];
  }
  return out;
}

}  // namespace rheo::util
