// Tier 1: the UTF-8 sanitiser (core/utf8.hpp) over the edge cases of Unicode's table 3-7 and
// random bytes: its output is always well-formed, well-formed input comes back unchanged.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include <nlohmann/json.hpp>

#include "nightsky/core/json_text.hpp"
#include "nightsky/core/utf8.hpp"

using namespace nightsky;

namespace {

const std::string R(kUtf8Replacement);

std::string repeat(const std::string& s, int n) {
  std::string out;
  for (int i = 0; i < n; ++i) out += s;
  return out;
}

}  // namespace

TEST(Utf8, WellFormedTextIsUnchanged) {
  const std::string texts[] = {"",
                               "ST-16RT2 v2.1",
                               "caf\xC3\xA9",                // é
                               "\xE2\x82\xAC 5",             // €
                               "\xF0\x9F\x8C\x8C",           // U+1F30C, 4 bytes
                               "\xF4\x8F\xBF\xBF",           // U+10FFFF, the last code point
                               "\xEF\xBF\xBD",               // U+FFFD itself
                               std::string("a\0b\x01", 4)};  // NUL and controls are text
  for (const auto& t : texts) {
    EXPECT_TRUE(is_valid_utf8(t)) << t;
    EXPECT_EQ(sanitize_utf8(t), t);
  }
}

TEST(Utf8, TrackerIdentWithInvalidBytesGetsOneReplacementPerByte) {
  EXPECT_FALSE(is_valid_utf8("ST-16RT2 \xFF\xFE"));
  EXPECT_EQ(sanitize_utf8("ST-16RT2 \xFF\xFE"), "ST-16RT2 " + R + R);
}

TEST(Utf8, Latin1MarkText) {
  // "café au lait" typed in a Latin-1 terminal: é is the lone byte E9 (a 3-byte lead that the
  // blank after it does not continue).
  EXPECT_EQ(sanitize_utf8("caf\xE9 au lait"), "caf" + R + " au lait");
  EXPECT_EQ(sanitize_utf8("\xE9t\xE9"), R + "t" + R);
}

TEST(Utf8, MaximalSubpartsAreReplacedOnce) {
  // Truncated sequences: one U+FFFD for the whole well-formed prefix.
  EXPECT_EQ(sanitize_utf8("\xE2\x82"), R);
  EXPECT_EQ(sanitize_utf8("\xF0\x9F\x8C"), R);
  EXPECT_EQ(sanitize_utf8("\xF0\x9F\x8C"
                          "A"),
            R + "A");
  EXPECT_EQ(sanitize_utf8("\xC3"), R);
  // Overlong (C0/C1 never lead; E0 80..9F and F0 80..8F are overlong second bytes), surrogates
  // (ED A0..BF) and code points above U+10FFFF (F4 90.., F5..FF): each byte is its own subpart.
  EXPECT_EQ(sanitize_utf8("\xC0\xAF"), repeat(R, 2));
  EXPECT_EQ(sanitize_utf8("\xE0\x80\xAF"), repeat(R, 3));
  EXPECT_EQ(sanitize_utf8("\xED\xA0\x80"), repeat(R, 3));
  EXPECT_EQ(sanitize_utf8("\xF4\x90\x80\x80"), repeat(R, 4));
  EXPECT_EQ(sanitize_utf8("\xF8\x88\x80\x80\x80"), repeat(R, 5));
  // Stray continuation bytes.
  EXPECT_EQ(sanitize_utf8("a\x80\xBF"
                          "b"),
            "a" + R + R + "b");
  for (const char* bad : {"\xC0\xAF", "\xE0\x80\xAF", "\xED\xA0\x80", "\xF4\x90\x80\x80", "\x80"})
    EXPECT_FALSE(is_valid_utf8(bad)) << bad;
}

TEST(Utf8, RandomBytesAlwaysComeOutWellFormedAndDumpable) {
  std::mt19937_64 rng(316);
  std::uniform_int_distribution<int> byte(0, 255), len(0, 40);
  for (int i = 0; i < 20000; ++i) {
    std::string s(static_cast<std::size_t>(len(rng)), '\0');
    for (char& c : s) c = static_cast<char>(byte(rng));
    const std::string t = sanitize_utf8(s);
    ASSERT_TRUE(is_valid_utf8(t));
    ASSERT_EQ(sanitize_utf8(t), t);  // idempotent
    EXPECT_EQ(is_valid_utf8(s), t == s);
    // The strict dump (no error handler) accepts it: what nlohmann threw type_error.316 for.
    ASSERT_NO_THROW((void)nlohmann::json(t).dump());
  }
}

TEST(Utf8, JsonTextReplacesWhatWasNotSanitised) {
  const nlohmann::json j = {{"path", "/dev/tty\xFF"}};
  EXPECT_THROW((void)j.dump(), nlohmann::json::type_error);
  const std::string text = json_text(j);
  EXPECT_EQ(text, "{\"path\":\"/dev/tty" + R + "\"}");
  EXPECT_EQ(nlohmann::json::parse(text)["path"], "/dev/tty" + R);
}
