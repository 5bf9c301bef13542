#pragma once
// One dump of a JSON document, cut around some of its top-level values, so that documents that
// differ only in those values are written without building each one (job ids and stored specs
// of 10^5 jobs: campaign/identity.cpp, store/store.cpp).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace rheo::util {

class JsonSplice {
 public:
  /// DOC's dump with the values of KEYS (top-level; set or replaced) left open. KEYS must be
  /// given in the order the dump writes them (sorted). Throws std::logic_error otherwise.
  JsonSplice(nlohmann::json doc, const std::vector<std::string>& keys);
  /// DOC's dump with VALUES (one per key, in order) in place: byte-identical to setting them
  /// in DOC and calling dump().
  std::string fill(const std::vector<nlohmann::json>& values) const;

 private:
  std::vector<std::string> pieces_;  ///< keys.size() + 1 pieces around the values
};

}  // namespace rheo::util
