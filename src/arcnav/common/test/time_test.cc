#include "arcnav/common/time.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace arcnav {
namespace {

TEST(Time, FromSecondsRoundsToTheNearestNanosecondAndBack) {
  EXPECT_EQ(FromSeconds(0.0), 0);
  EXPECT_EQ(FromSeconds(1.5), 1'500'000'000);
  EXPECT_EQ(FromSeconds(-2.0), -2'000'000'000);
  EXPECT_EQ(FromSeconds(1.0 / 3.0), 333'333'333);
  EXPECT_EQ(FromSeconds(2.4e-9), 2);
  // A century of simulated time still converts exactly enough to come back within 1 µs.
  const double century_s = 100.0 * 365.25 * 86400.0;
  EXPECT_NEAR(ToSeconds(FromSeconds(century_s)), century_s, 1e-6);
  // At the bound the count stays below 2^63.
  EXPECT_GT(FromSeconds(kMaxClockSeconds), 0);
  EXPECT_LT(FromSeconds(-kMaxClockSeconds), 0);
}

TEST(Time, FromSecondsRejectsWhatTheClockCannotHold) {
  // These used to overflow llround (an unspecified result): a 1e13 s time limit came back as
  // a negative count and the trial timed out at once.
  for (double t :
       {1e13, -1e13, 1e10, kMaxClockSeconds * 1.001, std::numeric_limits<double>::infinity(),
        -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN(),
        std::numeric_limits<double>::max()}) {
    EXPECT_THROW(FromSeconds(t), InputError) << t;
  }
}

}  // namespace
}  // namespace arcnav
