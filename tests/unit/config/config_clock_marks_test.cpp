// Issue 21: the clock-step threshold and the mark limits are range-checked with the key named,
// read from the file, and written back by to_toml (the capture's config record).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "nightsky/config/config.hpp"

namespace nightsky {
namespace {

std::vector<std::string> problems_of(const std::string& text) {
  try {
    load_config_string(text, "test.toml");
  } catch (const ConfigError& e) {
    return e.problems();
  }
  ADD_FAILURE() << "loaded without error:\n" << text;
  return {};
}

bool any_contains(const std::vector<std::string>& v, const std::string& a, const std::string& b) {
  for (const auto& s : v)
    if (s.find(a) != std::string::npos && s.find(b) != std::string::npos) return true;
  return false;
}

TEST(ConfigClockAndMarks, DefaultsAreTheDocumentedNumbers) {
  const Config c;
  EXPECT_EQ(c.clock.step_threshold_s, 0.5);
  EXPECT_EQ(c.daemon.mark_burst, 10.0);
  EXPECT_EQ(c.daemon.mark_rate_hz, 1.0);
  EXPECT_EQ(c.daemon.mark_total_burst, 30.0);
  EXPECT_EQ(c.daemon.mark_total_rate_hz, 5.0);
  EXPECT_EQ(c.daemon.max_marks_per_session, 2000u);
}

TEST(ConfigClockAndMarks, OutOfRangeValuesNameTheirKey) {
  for (const char* bad : {"0", "-1", "1e300", "3601"}) {
    const auto p = problems_of(std::string("[clock]\nstep_threshold_s = ") + bad + "\n");
    EXPECT_TRUE(any_contains(p, "clock.step_threshold_s", "between 0.001 and 3600")) << bad;
  }
  const auto p = problems_of(
      "[daemon]\nmark_burst = 0\nmark_rate_hz = 1e300\nmark_total_burst = -3\n"
      "mark_total_rate_hz = 0\nmax_marks_per_session = 0\n");
  EXPECT_TRUE(any_contains(p, "daemon.mark_burst", "between 1 and"));
  EXPECT_TRUE(any_contains(p, "daemon.mark_rate_hz", "between 0.001 and"));
  EXPECT_TRUE(any_contains(p, "daemon.mark_total_burst", "between 1 and"));
  EXPECT_TRUE(any_contains(p, "daemon.mark_total_rate_hz", "between 0.001 and"));
  EXPECT_TRUE(any_contains(p, "daemon.max_marks_per_session", "between 1 and 10000000"));
  EXPECT_EQ(p.size(), 5u);
}

TEST(ConfigClockAndMarks, ReadAndWrittenBack) {
  const Config c = load_config_string(
      "[clock]\nstep_threshold_s = 0.05\n[daemon]\nmark_burst = 3\nmark_rate_hz = 0.5\n"
      "mark_total_burst = 7\nmark_total_rate_hz = 2.5\nmax_marks_per_session = 99\n",
      "test.toml");
  EXPECT_EQ(c.clock.step_threshold_s, 0.05);
  EXPECT_EQ(c.daemon.max_marks_per_session, 99u);
  const Config back = load_config_string(to_toml(c), "to_toml");
  EXPECT_EQ(back.clock.step_threshold_s, 0.05);
  EXPECT_EQ(back.daemon.mark_burst, 3.0);
  EXPECT_EQ(back.daemon.mark_rate_hz, 0.5);
  EXPECT_EQ(back.daemon.mark_total_burst, 7.0);
  EXPECT_EQ(back.daemon.mark_total_rate_hz, 2.5);
  EXPECT_EQ(back.daemon.max_marks_per_session, 99u);
}

}  // namespace
}  // namespace nightsky
