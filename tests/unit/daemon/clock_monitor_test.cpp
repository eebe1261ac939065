#include "nightsky/daemon/clock_monitor.hpp"

#include <sys/timex.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "support/fake_sources.hpp"

namespace nightsky {
namespace {

using test::FakeClockSource;

struct timex disciplined_timex() {
  struct timex tx {};
  tx.status = STA_PLL | STA_NANO;
  tx.esterror = 2;     // us
  tx.maxerror = 1500;  // us
  tx.offset = -120;    // ns (STA_NANO)
  tx.freq = -213'000;  // ppm * 2^16
  return tx;
}

TEST(ClockState, FromTimexConvertsUnits) {
  const ClockState s = clock_state_from_timex(disciplined_timex(), TIME_OK);
  EXPECT_TRUE(s.synchronised);
  EXPECT_DOUBLE_EQ(s.esterror_s, 2e-6);
  EXPECT_DOUBLE_EQ(s.maxerror_s, 1.5e-3);
  EXPECT_DOUBLE_EQ(s.offset_s, -120e-9);
  EXPECT_DOUBLE_EQ(s.frequency_ppm, -213'000.0 / 65536.0);
  EXPECT_EQ(s.status_bits, STA_PLL | STA_NANO);
  EXPECT_EQ(s.state, TIME_OK);

  struct timex us = disciplined_timex();
  us.status = STA_PLL;  // microsecond mode: offset in us
  EXPECT_DOUBLE_EQ(clock_state_from_timex(us, TIME_OK).offset_s, -120e-6);
}

TEST(ClockState, UnsynchronisedByAnyOfTheThreeRules) {
  struct timex unsync = disciplined_timex();
  unsync.status |= STA_UNSYNC;
  EXPECT_FALSE(clock_state_from_timex(unsync, TIME_OK).synchronised);

  EXPECT_FALSE(clock_state_from_timex(disciplined_timex(), TIME_ERROR).synchronised);

  struct timex drifted = disciplined_timex();
  drifted.maxerror = 16'000'000;  // NTP_PHASE_LIMIT reached
  EXPECT_FALSE(clock_state_from_timex(drifted, TIME_OK).synchronised);
  drifted.maxerror = 15'999'999;
  EXPECT_TRUE(clock_state_from_timex(drifted, TIME_OK).synchronised);

  // A pending leap second is still synchronised.
  EXPECT_TRUE(clock_state_from_timex(disciplined_timex(), TIME_INS).synchronised);
  EXPECT_EQ(clock_state_name(TIME_INS), "TIME_INS");
  EXPECT_EQ(clock_state_name(TIME_ERROR), "TIME_ERROR");
  EXPECT_EQ(clock_state_name(42), "unknown");
}

TEST(ClockOk, SyncRequiredAndErrorBoundAreIndependentRules) {
  ClockConfig cfg;  // require_sync, max_error_s 1 ms
  ClockState s;
  s.synchronised = true;
  s.esterror_s = 1e-3;
  EXPECT_TRUE(clock_ok(s, cfg));  // bound inclusive
  s.esterror_s = 1.0001e-3;
  EXPECT_FALSE(clock_ok(s, cfg));
  s.esterror_s = 1e-6;
  s.synchronised = false;
  EXPECT_FALSE(clock_ok(s, cfg));
  cfg.require_sync = false;
  EXPECT_TRUE(clock_ok(s, cfg));
  s.esterror_s = 16.0;
  EXPECT_FALSE(clock_ok(s, cfg));  // still bounded
  s.esterror_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(clock_ok(s, cfg));  // NaN never passes
}

TEST(FakeClockSource, ReturnsWhatTheTestSets) {
  ClockState s;
  s.synchronised = true;
  FakeClockSource fake(s);
  ClockSource& src = fake;
  auto a = src.read();
  ASSERT_TRUE(a);
  EXPECT_TRUE(a->synchronised);
  fake.fail(IoError{EPERM, "adjtimex: Operation not permitted"});
  auto b = src.read();
  ASSERT_FALSE(b);
  EXPECT_EQ(b.error().errno_value, EPERM);
  EXPECT_EQ(fake.reads(), 2);
}

// Reading the state needs no privilege: the daemon runs as an unprivileged user. When the test
// itself runs as root, the read is repeated in a child that has given up root.
TEST(KernelClockSource, ReadOnlyAdjtimexWorksUnprivileged) {
  KernelClockSource src;
  auto s = src.read();
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_GE(s->state, TIME_OK);
  EXPECT_LE(s->state, TIME_ERROR);
  EXPECT_GE(s->maxerror_s, 0.0);
  EXPECT_GE(s->esterror_s, 0.0);
  if ((s->status_bits & STA_UNSYNC) != 0) {
    EXPECT_FALSE(s->synchronised);
  }

  if (::geteuid() == 0) {
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(2);
      if (::geteuid() == 0) ::_exit(3);
      KernelClockSource unprivileged;
      ::_exit(unprivileged.read() ? 0 : 1);
    }
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0) << "adjtimex(modes=0) failed as uid 65534";
  }
}

}  // namespace
}  // namespace nightsky
