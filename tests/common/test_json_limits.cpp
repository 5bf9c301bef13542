// rheo/json_limits.hpp: the nesting check and the scan that skips string literals.
#include <gtest/gtest.h>

#include <string>

#include "rheo/json_limits.hpp"

namespace rheo {
namespace {

TEST(JsonLimits, TheScanSkipsStringLiteralsWithTheirEscapes) {
  const std::string text = R"({"a\"[": "x\\", "b": [1]})";
  const auto first_bracket =
      find_outside_json_strings(text, [&](std::size_t i) { return text[i] == '['; });
  ASSERT_TRUE(first_bracket.has_value());
  EXPECT_EQ(*first_bracket, text.rfind('['));  // not the one inside the key "a\"["
  EXPECT_FALSE(find_outside_json_strings(R"("[{")", [](std::size_t) { return true; }));
  EXPECT_FALSE(find_outside_json_strings("", [](std::size_t) { return true; }));
  // An unterminated string hides the rest of the text.
  EXPECT_FALSE(find_outside_json_strings(R"("abc [)", [](std::size_t) { return true; }));
}

TEST(JsonLimits, DepthIsCountedOutsideStringsAndTheOffendingBracketIsNamed) {
  EXPECT_FALSE(json_depth_exceeded_at("[[[]]]", 3));
  EXPECT_EQ(json_depth_exceeded_at("[[[[]]]]", 3), 3U);
  EXPECT_FALSE(json_depth_exceeded_at(R"(["[[[[[[", {"k": "{{{{{"}])", 2));
  EXPECT_EQ(json_depth_exceeded_at(R"({"a": [1], "b": {"c": [[]]}})", 3), 23U);
  const std::string deep(100000, '[');
  EXPECT_EQ(json_depth_exceeded_at(deep), static_cast<std::size_t>(kMaxJsonDepth));
}

}  // namespace
}  // namespace rheo
