#pragma once
// The current time as UTC text (ISO 8601), the one form the program writes in files, logs and
// database rows.
#include <string>

namespace rheo::util {

/// Now, to the second: "2026-12-25T08:22:06Z".
std::string utc_now();
/// Now, to the millisecond: "2026-12-25T08:22:06.123Z" (orders events within one second).
std::string utc_now_ms();

}  // namespace rheo::util
