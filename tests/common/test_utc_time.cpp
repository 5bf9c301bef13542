// rheo/util/utc_time.hpp: the shape of the text and that it is now.
#include <gtest/gtest.h>

#include <ctime>
#include <regex>

#include "rheo/util/utc_time.hpp"

namespace rheo::util {
namespace {

TEST(UtcTime, SecondsAndMillisecondsFormsAreIso8601InUtc) {
  const std::string seconds = utc_now();
  const std::string ms = utc_now_ms();
  EXPECT_TRUE(std::regex_match(seconds, std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ)")))
      << seconds;
  EXPECT_TRUE(std::regex_match(ms, std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z)"))) << ms;
  std::tm tm{};
  ASSERT_NE(strptime(seconds.c_str(), "%Y-%m-%dT%H:%M:%SZ", &tm), nullptr);
  const std::time_t parsed = timegm(&tm);
  EXPECT_LE(std::abs(std::difftime(std::time(nullptr), parsed)), 5.0);
}

}  // namespace
}  // namespace rheo::util
