// RAPPIDS in closed loop (the simulator's vehicle and controller, not perfect tracking): a fair
// race needs its speed to stay near the commanded speed. In the open field (scene "empty",
// 70 m) the vehicle's largest speed over the flight stays within 10 % of --speed and its mean
// speed (path length / flight time, take-off and arrival included) within 10 % below it. Before
// the speed cap (docs/rappids.md) it flew 4.5–4.7 m/s at 4 and 5.7–6.7 m/s at 5.

#include <cstdio>

#include <gtest/gtest.h>

#include "arcnav/sim/flight.h"

namespace arcnav {
namespace {

TEST(RappidsTrial, OpenFieldSpeedStaysWithinTenPercentOfTheCommand) {
  for (double speed : {3.0, 4.0, 5.0}) {
    for (std::uint64_t seed : {1, 2}) {
      FlightRequest request;
      request.scene = "empty";
      request.planner = "rappids";
      request.speed_mps = speed;
      request.seed = seed;
      const FlightOutput out = Fly(request);
      const TrialMetrics& m = out.trial.metrics;
      std::printf("commanded %.1f m/s, seed %d: %s, max %.3f m/s, mean %.3f m/s, %.2f s\n", speed,
                  static_cast<int>(seed), ToString(m.outcome), m.max_speed_mps, m.mean_speed_mps,
                  m.flight_time_s);
      EXPECT_EQ(m.outcome, TrialOutcome::kSuccess) << speed << " m/s, seed " << seed;
      EXPECT_LE(m.max_speed_mps, 1.1 * speed) << speed << " m/s, seed " << seed;
      EXPECT_GE(m.mean_speed_mps, 0.9 * speed) << speed << " m/s, seed " << seed;
    }
  }
}

}  // namespace
}  // namespace arcnav
