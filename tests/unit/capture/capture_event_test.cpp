// The capture's event vocabulary (capture/capture_event.hpp): each kind written and read back,
// the texts nightskyd has always written, and what a reader must refuse or tolerate.
#include "nightsky/capture/capture_event.hpp"

#include <gtest/gtest.h>
#include <sys/timex.h>

#include <cmath>

namespace nightsky {
namespace {

template <class T>
T round_trip(const T& e) {
  const std::string text = format_event(CaptureEvent{e});
  EXPECT_EQ(text.find('\n'), std::string::npos) << text;
  auto back = parse_event(text);
  EXPECT_TRUE(back) << text;
  const T* t = back ? std::get_if<T>(&back.value()) : nullptr;
  EXPECT_NE(t, nullptr) << text;
  return t ? *t : T{};
}

TEST(CaptureEvent, ClockFormatsOneLineAndReadsBackBitForBit) {
  ClockState s;
  s.synchronised = true;
  s.state = TIME_OK;
  s.status_bits = STA_PLL | STA_NANO;
  s.esterror_s = 1.0 / 3.0 * 1e-6;  // needs all 17 digits
  s.maxerror_s = 0.0015;
  s.offset_s = -std::nextafter(1e-7, 1.0);
  s.frequency_ppm = -3.25;
  const std::string text = format_event(ClockEvent{s});
  EXPECT_EQ(text.rfind("{\"event\":\"clock\",\"sync\":true,", 0), 0u) << text;
  EXPECT_NE(text.find("\"state_name\":\"TIME_OK\""), std::string::npos);
  EXPECT_EQ(round_trip(ClockEvent{s}).clock, s);

  ClockState unsync;
  unsync.state = TIME_ERROR;
  unsync.status_bits = STA_UNSYNC;
  unsync.esterror_s = 16.0;
  unsync.maxerror_s = 16.0;
  EXPECT_EQ(round_trip(ClockEvent{unsync}).clock, unsync);
}

TEST(CaptureEvent, ClockParserRejectsWhatItCannotTrustAndIgnoresAdditions) {
  EXPECT_FALSE(parse_event("not json"));
  EXPECT_FALSE(parse_event("[1,2]"));
  EXPECT_FALSE(parse_event(R"({"text":"no kind"})"));
  EXPECT_FALSE(parse_event(R"({"event":7})"));
  auto missing = parse_event(R"({"event":"clock","sync":"yes","state":0})");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().find("sync"), std::string::npos);
  EXPECT_NE(missing.error().find("esterror_s"), std::string::npos);
  EXPECT_NE(missing.error().find("frequency_ppm"), std::string::npos);

  auto extra =
      parse_event(R"({"event":"clock","sync":false,"state":5,"esterror_s":1,"maxerror_s":16,)"
                  R"("offset_s":0,"frequency_ppm":0,"status":64,"source":"chrony","tai_s":37})");
  ASSERT_TRUE(extra) << extra.error();
  const auto* c = std::get_if<ClockEvent>(&extra.value());
  ASSERT_NE(c, nullptr);
  EXPECT_FALSE(c->clock.synchronised);
  EXPECT_EQ(c->clock.status_bits, 64);
  EXPECT_DOUBLE_EQ(c->clock.esterror_s, 1.0);
}

// Captures written before the vocabulary became types must replay the same: the texts are the
// ones nightskyd wrote then (nlohmann::json objects, keys sorted).
TEST(CaptureEvent, WritesTheTextsEarlierCapturesHold) {
  EXPECT_EQ(format_event(LinkEvent{LinkEvent::State::closed, {}, {}, "stop"}),
            R"({"event":"link","reason":"stop","state":"closed"})");
  EXPECT_EQ(format_event(LinkEvent{LinkEvent::State::open, "/dev/ttyUSB0", "/dev/ttyUSB0", {}}),
            R"({"device":"/dev/ttyUSB0","event":"link","node":"/dev/ttyUSB0","state":"open"})");
  EXPECT_EQ(format_event(SessionEvent{SessionEvent::State::start, "0.1.0", "/dev/x", 42, {}}),
            R"({"device":"/dev/x","event":"session","pid":42,"state":"start","version":"0.1.0"})");
  EXPECT_EQ(format_event(SessionEvent{SessionEvent::State::end, {}, {}, 0, {}}),
            R"({"event":"session","state":"end"})");
  // The session's id is written when known (every state).
  EXPECT_EQ(format_event(SessionEvent{SessionEvent::State::end, {}, {}, 0, "2026-12-18T19-00-00Z"}),
            R"({"event":"session","id":"2026-12-18T19-00-00Z","state":"end"})");
  EXPECT_EQ(format_event(MarkEvent{"focus \"adjusted\""}),
            R"({"event":"mark","text":"focus \"adjusted\""})");
}

TEST(CaptureEvent, EveryKindReadsBack) {
  const LinkEvent open = round_trip(LinkEvent{LinkEvent::State::open, "/dev/a", "/dev/b", {}});
  EXPECT_EQ(open.state, LinkEvent::State::open);
  EXPECT_EQ(open.device, "/dev/a");
  EXPECT_EQ(open.node, "/dev/b");
  const LinkEvent closed = round_trip(LinkEvent{LinkEvent::State::closed, {}, {}, "lost"});
  EXPECT_EQ(closed.state, LinkEvent::State::closed);
  EXPECT_EQ(closed.reason, "lost");
  const SessionEvent resume =
      round_trip(SessionEvent{SessionEvent::State::resume, "9.9", "/dev/c", 7, "night-1"});
  EXPECT_EQ(resume.state, SessionEvent::State::resume);
  EXPECT_EQ(resume.version, "9.9");
  EXPECT_EQ(resume.pid, 7);
  EXPECT_EQ(resume.id, "night-1");
  EXPECT_EQ(round_trip(SessionEvent{SessionEvent::State::end, {}, {}, 0, {}}).state,
            SessionEvent::State::end);
  EXPECT_EQ(round_trip(MarkEvent{"line one\ttab"}).text, "line one\ttab");
}

TEST(CaptureEvent, KeepsKindsItDoesNotKnowAndDefaultsMissingKeys) {
  auto u = parse_event(R"({"event":"thermal","celsius":-12.5})");
  ASSERT_TRUE(u);
  const auto* unknown = std::get_if<UnknownEvent>(&u.value());
  ASSERT_NE(unknown, nullptr);
  EXPECT_EQ(unknown->kind, "thermal");

  auto m = parse_event(R"({"event":"mark"})");
  ASSERT_TRUE(m);
  EXPECT_EQ(std::get<MarkEvent>(m.value()).text, "");
  // A link event without a state is not a close: it must not reset the link in replay.
  auto l = parse_event(R"({"event":"link"})");
  ASSERT_TRUE(l);
  EXPECT_EQ(std::get<LinkEvent>(l.value()).state, LinkEvent::State::open);
}

TEST(CaptureEvent, TextThatIsNotUtf8IsWrittenAndReadAsReplacementCharacters) {
  const std::string R = "\xEF\xBF\xBD";
  // Written: a mark or a device path with bytes that are not UTF-8 never makes the dump throw.
  const std::string text = format_event(CaptureEvent{MarkEvent{"caf\xE9"}});
  EXPECT_EQ(text, "{\"event\":\"mark\",\"text\":\"caf" + R + "\"}");
  LinkEvent l;
  l.device = "/dev/tty\xFF";
  EXPECT_NE(format_event(CaptureEvent{l}).find("/dev/tty" + R), std::string::npos);
  // Read: an event line holding such bytes (another tool, a hand edit) still counts.
  auto back = parse_event("{\"event\":\"mark\",\"text\":\"\xE9t\xE9\"}");
  ASSERT_TRUE(back);
  const auto* m = std::get_if<MarkEvent>(&back.value());
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->text, R + "t" + R);
}

}  // namespace
}  // namespace nightsky
