// MarkDesk, the `mark` command's admission (mark_limiter.hpp), with times the test chooses: the
// session's budget first (no token taken), then a connection's and all connections' rates, each
// refusal's exact reply text and counter; an admitted text bounded as the capture keeps it.
#include "nightsky/daemon/mark_limiter.hpp"

#include <string>

#include <gtest/gtest.h>

#include "nightsky/pipeline/mark_log.hpp"

namespace nightsky {
namespace {

using namespace std::chrono_literals;

const auto kDeskT0 = std::chrono::steady_clock::time_point{} + 1000s;

TEST(MarkDesk, ASessionHoldingItsBudgetRefusesBeforeAnyRateAndTakesNoToken) {
  MarkDesk desk(MarkLimits{1.0, 1.0, 1.0, 1.0, 50}, kDeskT0);
  for (int i = 0; i < 3; ++i) {
    auto r = desk.admit(7, "over budget", 50, kDeskT0);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().error,
              "mark refused: this session holds 50 marks, daemon.max_marks_per_session "
              "(nightskyctl(1))");
    EXPECT_EQ(r.error().counter, MarkRefused::Counter::budget);
  }
  EXPECT_EQ(desk.counts().refused_budget, 3u);
  EXPECT_EQ(desk.counts().refused_rate, 0u);
  // The connection's single token (and the overall one) are still there.
  auto ok = desk.admit(7, "within budget", 49, kDeskT0);
  ASSERT_TRUE(ok) << ok.error().error;
  EXPECT_EQ(ok->text, "within budget");
  EXPECT_FALSE(ok->truncated);
}

TEST(MarkDesk, AConnectionOverItsRateIsRefusedWithItsLimitsNamed) {
  MarkDesk desk(MarkLimits{}, kDeskT0);
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(desk.admit(1, "m", 0, kDeskT0)) << i;
  auto r = desk.admit(1, "m", 10, kDeskT0);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().error,
            "mark refused: more than 10 marks at once or 1 per second from this connection "
            "(daemon.mark_burst, daemon.mark_rate_hz; nightskyctl(1))");
  EXPECT_EQ(r.error().counter, MarkRefused::Counter::rate);
  EXPECT_TRUE(desk.admit(1, "m", 10, kDeskT0 + 1s));  // one a second
  EXPECT_TRUE(desk.admit(2, "m", 11, kDeskT0 + 1s));  // another connection has its own burst
  EXPECT_EQ(desk.counts().refused_rate, 1u);
  EXPECT_EQ(desk.counts().refused_budget, 0u);

  // Limits that are not whole numbers are written as configured.
  MarkDesk odd(MarkLimits{1.5, 0.25, 30.0, 5.0, 2000}, kDeskT0);
  EXPECT_TRUE(odd.admit(1, "m", 0, kDeskT0));
  auto o = odd.admit(1, "m", 1, kDeskT0);
  ASSERT_FALSE(o);
  EXPECT_EQ(o.error().error,
            "mark refused: more than 1.5 marks at once or 0.25 per second from this connection "
            "(daemon.mark_burst, daemon.mark_rate_hz; nightskyctl(1))");
}

TEST(MarkDesk, AllConnectionsOverTheOverallRateAreRefusedWithItsLimitsNamed) {
  MarkDesk desk(MarkLimits{}, kDeskT0);
  for (std::uint64_t c = 1; c <= 30; ++c) EXPECT_TRUE(desk.admit(c, "m", c - 1, kDeskT0)) << c;
  auto r = desk.admit(31, "m", 30, kDeskT0);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().error,
            "mark refused: more than 30 marks at once or 5 per second from all clients "
            "(daemon.mark_total_burst, daemon.mark_total_rate_hz; nightskyctl(1))");
  EXPECT_EQ(r.error().counter, MarkRefused::Counter::rate);
  EXPECT_TRUE(desk.admit(31, "m", 30, kDeskT0 + 200ms));  // 5 a second between them
  EXPECT_EQ(desk.counts().refused_rate, 1u);
}

TEST(MarkDesk, AnAdmittedTextIsBoundedAsTheCaptureKeepsIt) {
  MarkDesk desk(MarkLimits{}, kDeskT0);
  const std::string long_text(300, 'a');
  auto cut = desk.admit(1, long_text, 0, kDeskT0);
  ASSERT_TRUE(cut) << cut.error().error;
  EXPECT_TRUE(cut->truncated);
  EXPECT_EQ(cut->text, std::string(kMaxMarkTextBytes - 3, 'a') + "...");
  EXPECT_EQ(cut->text, bounded_mark_text(long_text));
  // Control characters become spaces; a text within the limit is not cut.
  auto tab = desk.admit(1, "dome\topen\n", 1, kDeskT0);
  ASSERT_TRUE(tab) << tab.error().error;
  EXPECT_EQ(tab->text, "dome open ");
  EXPECT_FALSE(tab->truncated);
  EXPECT_EQ(desk.counts().refused_rate + desk.counts().refused_budget, 0u);
}

}  // namespace
}  // namespace nightsky
