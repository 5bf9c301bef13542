#include "rheo/version.hpp"

namespace rheo {
std::string_view rheosweep_version() {
  return RHEO_VERSION;
}
}  // namespace rheo
