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
}

TEST(ControlRequest, BytesThatAreNotUtf8BecomeReplacementCharacters) {
  // A Latin-1 terminal's "café" and "été", in both syntaxes: stored and echoed as U+FFFD (a
  // JSON request with raw bytes in a string used to be refused as malformed).
  const std::string R = "\xEF\xBF\xBD";
  auto bare = parse_control_request("mark caf\xE9 au lait");
  ASSERT_TRUE(bare) << bare.error().message;
  EXPECT_EQ(bare->command, ControlCommand::mark);
  EXPECT_EQ(bare->text, "caf" + R + " au lait");
  auto in_json = parse_control_request("{\"cmd\":\"mark\",\"text\":\"\xE9t\xE9\",\"id\":4}");
  ASSERT_TRUE(in_json) << in_json.error().message;
  EXPECT_EQ(in_json->text, R + "t" + R);
  EXPECT_EQ(in_json->id, nlohmann::json(4));
  // An unknown word is echoed in the error: as text too.
  auto unknown = parse_control_request("st\xFFts");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("\"st" + R + "ts\""), std::string::npos)
      << unknown.error().message;
  EXPECT_NO_THROW((void)control_error(unknown.error().message).dump());
  // What the client sends for such a text is valid JSON that reads back to the sanitised text.
  ControlRequest r;
  r.command = ControlCommand::mark;
  r.text = "na\xEFve";
  const std::string line = format_control_request(r);
  EXPECT_FALSE(nlohmann::json::parse(line, nullptr, false).is_discarded()) << line;
  auto back = parse_control_request(line);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->text, "na" + R + "ve");
}

TEST(ControlRequest, MalformedJsonErrorIsTextEvenWhenItQuotesHalfACharacter) {
  // Found by fuzz_control: nlohmann's parse error quotes the bytes read so far, which can stop
  // inside the 3-byte U+FFFD that replaced an invalid byte; the message must still dump.
  auto r = parse_control_request("{\x9b\x9e\x8d\xd4\",\"idxt\":\"L\"}");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("malformed JSON"), std::string::npos) << r.error().message;
  EXPECT_NO_THROW((void)control_error(r.error().message).dump());
}

TEST(ControlRequest, NumberTooLargeIsMalformedJsonNotAnException) {
  // Found by fuzz_control: nlohmann throws out_of_range.406 (not parse_error) for it.
  auto r = parse_control_request(R"({"cmd":77777e77777777})");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("malformed JSON request"), std::string::npos)
      << r.error().message;
}

TEST(ControlRequest, ErrorReplyShape) {
  const auto e = control_error("nope");
  EXPECT_EQ(e.dump(), R"({"class":"error","error":"nope"})");
}

}  // namespace
}  // namespace nightsky
