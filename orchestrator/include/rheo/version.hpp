#pragma once
#include <string_view>

namespace rheo {
/// rheosweep's version (from CMake's project version).
std::string_view rheosweep_version();
}  // namespace rheo
