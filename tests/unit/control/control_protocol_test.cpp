#include "nightsky/control/control_protocol.hpp"

#include <gtest/gtest.h>

namespace nightsky {
namespace {

TEST(ControlRequest, BareWords) {
  for (auto [text, cmd] :
       {std::pair{"stats", ControlCommand::stats}, std::pair{"status", ControlCommand::status},
        std::pair{"watch", ControlCommand::watch},
        std::pair{"new-session", ControlCommand::new_session},
        std::pair{"sessions", ControlCommand::sessions}}) {
    auto r = parse_control_request(text);
    ASSERT_TRUE(r) << text << ": " << r.error().message;
    EXPECT_EQ(r->command, cmd);
    EXPECT_TRUE(r->text.empty());
    EXPECT_FALSE(r->id);
    EXPECT_EQ(to_string(cmd), text);
  }
  auto crlf = parse_control_request("  stats \r");
  ASSERT_TRUE(crlf);
  EXPECT_EQ(crlf->command, ControlCommand::stats);
}

TEST(ControlRequest, MarkTakesTheRestOfTheLine) {
  auto r = parse_control_request("mark   focus adjusted,  dew heater on \r");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->command, ControlCommand::mark);
  EXPECT_EQ(r->text, "focus adjusted,  dew heater on");
  auto bare = parse_control_request("mark");
  ASSERT_FALSE(bare);
  EXPECT_NE(bare.error().message.find("mark needs a text"), std::string::npos);
}

TEST(ControlRequest, JsonObjects) {
  auto m = parse_control_request(R"({"cmd":"mark","text":"clouds \"coming\""})");
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(m->command, ControlCommand::mark);
  EXPECT_EQ(m->text, "clouds \"coming\"");

  auto s = parse_control_request(R"(  {"cmd": "stats", "id": 7} )");
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->command, ControlCommand::stats);
  ASSERT_TRUE(s->id);
  EXPECT_EQ(*s->id, 7);
}

TEST(ControlRequest, ErrorsSayWhatIsWrong) {
  auto expect_error = [](std::string_view line, std::string_view needle) {
    auto r = parse_control_request(line);
    ASSERT_FALSE(r) << line;
    EXPECT_EQ(r.error().errno_value, 0);
    EXPECT_NE(r.error().message.find(needle), std::string::npos)
        << line << " -> " << r.error().message;
  };
  expect_error("", "empty");
  expect_error("reboot", "unknown command \"reboot\"");
  expect_error("reboot", "new-session");  // lists what is known
  expect_error("stats now", "stats takes no argument");
  expect_error(R"({"cmd":"stats")", "malformed JSON");
  expect_error(R"({"cmd":)", "malformed JSON");
  expect_error(R"(["stats"])", "must be an object");
  expect_error(R"({"command":"stats"})", "needs \"cmd\"");
  expect_error(R"({"cmd":5})", "needs \"cmd\"");
  expect_error(R"({"cmd":"frobnicate"})", "unknown command");
  expect_error(R"({"cmd":"mark","text":3})", "\"text\" must be a string");
  expect_error(R"({"cmd":"mark"})", "mark needs a text");
  expect_error(R"({"cmd":"stats","txt":"x"})", "unknown key \"txt\"");
  expect_error(R"({"cmd":"stats","id":{"a":1}})", "\"id\"");
  expect_error("{\"cmd\":\"mark\",\"text\":\"\xff\xfe\"}", "malformed JSON");  // invalid UTF-8
}

TEST(ControlRequest, ErrorReplyShape) {
  const auto e = control_error("nope");
  EXPECT_EQ(e.dump(), R"({"class":"error","error":"nope"})");
}

}  // namespace
}  // namespace nightsky
