#include <gtest/gtest.h>

#include "rheo/protocol.hpp"

using namespace rheo;

TEST(Protocol, EncodeDecodeRoundTrip) {
  auto line = encode_event(
      EventType::progress,
      {{"step", 100}, {"strain", 0.1}, {"phi", 0.6}, {"I", 1e-3}, {"mu", 0.2}, {"Z", 5.9}});
  EXPECT_EQ(line.find('\n'), std::string::npos);
  auto decoded = decode_event_line(line);
  ASSERT_TRUE(decoded.event) << decoded.error;
  EXPECT_EQ(decoded.event->type, EventType::progress);
  EXPECT_EQ(decoded.event->body["step"], 100);
  EXPECT_EQ(decoded.event->body["v"], kProtocolVersion);
}

TEST(Protocol, RejectsGarbageAndWrongVersion) {
  EXPECT_EQ(decode_event_line("hello world").error, "not JSON");
  EXPECT_EQ(decode_event_line("[1,2]").error, "not a JSON object");
  EXPECT_NE(
      decode_event_line(R"({"v":7,"event":"hello"})").error.find("unsupported protocol version 7"),
      std::string::npos);
  EXPECT_NE(decode_event_line(R"({"v":1,"event":"bogus"})").error.find("unknown event"),
            std::string::npos);
  EXPECT_NE(decode_event_line(R"({"v":1,"event":"checkpoint","step":3})").error.find("\"file\""),
            std::string::npos);
}

TEST(Protocol, EncodeRejectsNonObject) {
  EXPECT_THROW(encode_event(EventType::hello, nlohmann::json::array()), std::invalid_argument);
}
