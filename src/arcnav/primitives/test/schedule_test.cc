#include "arcnav/primitives/schedule.h"

#include <cmath>
#include <memory>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/primitives/forward_arc.h"
#include "arcnav/primitives/library.h"
#include "arcnav/primitives/stop.h"
#include "arcnav/primitives/test/random_states.h"

namespace arcnav {
namespace {

using test::RelErr;
using test::Uniform;
using ::testing::HasSubstr;

constexpr double kPeriodS = 1.0 / 12.0;

// Runs `rounds` planning rounds from the schedule's current state, committing a random library
// command each round unless skipped (a round with no feasible primitive). Returns the time
// of the next round.
double RunRounds(std::mt19937_64* rng, Schedule* schedule, double t_k, int rounds,
                 double skip_probability) {
  LibraryOptions options;
  options.speed_mps = Uniform(rng, 1.0, 5.0);
  options.vz_values_mps = {-0.5, 0.0, 0.5};
  const std::vector<ArcCommand> commands = LibraryCommands(options);
  std::uniform_int_distribution<std::size_t> pick(0, commands.size() - 1);
  for (int k = 0; k < rounds; ++k, t_k += kPeriodS) {
    if (Uniform(rng, 0, 1) < skip_probability) continue;
    const FlatState S = schedule->Evaluate(t_k + kPeriodS);
    auto primitive =
        std::make_shared<ForwardArcPrimitive>(S, commands[pick(*rng)], options.duration_s);
    auto stop = std::make_shared<ForwardArcPrimitive>(
        MakeStopPrimitive(primitive->Evaluate(kPeriodS), options.stop));
    schedule->Commit(t_k, kPeriodS, primitive, stop);
    EXPECT_TRUE(schedule->EndsAtRest(1e-9)) << "after commit " << k;
  }
  return t_k;
}

void ExpectAtRest(const FlatState& s, double tol) {
  EXPECT_LE(s.v_W.norm() + s.a_W.norm() + s.j_W.norm() + s.s_W.norm(), tol);
  EXPECT_LE(std::abs(s.yaw_rate) + std::abs(s.yaw_acc), tol);
}

// p, v, a, j and snap (and yaw, yaw rate, yaw acc) are continuous across every seam: exactly
// (normalised mismatch <= 1e-9) between the two segments' states at the seam, and within
// 1e-6·(1 + |x|) between the schedule evaluated 1e-10 s either side of it.
TEST(Schedule, ContinuousUpToSnapAcrossEverySeam) {
  std::mt19937_64 rng(41);
  int seams = 0;
  for (int trial = 0; trial < 40; ++trial) {
    Schedule schedule;
    const double t0 = Uniform(&rng, -100, 1000);
    schedule.Reset(FlatState::Hover(test::UniformVector(&rng, 10), Uniform(&rng, -3, 3)), t0);
    RunRounds(&rng, &schedule, t0, 40, trial % 2 == 0 ? 0.0 : 0.3);
    const auto& segs = schedule.segments();
    for (std::size_t i = 1; i < segs.size(); ++i) {
      const double ts = segs[i].t_start_s;
      const FlatState left = segs[i - 1].trajectory->Evaluate(ts - segs[i - 1].t_start_s);
      const FlatState right = segs[i].trajectory->Evaluate(0.0);
      EXPECT_LE(FlatStateMismatch(left, right), 1e-9) << "trial " << trial << " seam " << i;
      const FlatState a = schedule.Evaluate(ts - 1e-10), b = schedule.Evaluate(ts + 1e-10);
      EXPECT_LT(RelErr(a.p_W, b.p_W), 1e-6);
      EXPECT_LT(RelErr(a.v_W, b.v_W), 1e-6);
      EXPECT_LT(RelErr(a.a_W, b.a_W), 1e-6);
      EXPECT_LT(RelErr(a.j_W, b.j_W), 1e-6);
      EXPECT_LT(RelErr(a.s_W, b.s_W), 1e-6);
      EXPECT_LT(RelErr(a.yaw_rate, b.yaw_rate), 1e-6);
      ++seams;
    }
  }
  EXPECT_GT(seams, 1000);
}

TEST(Schedule, DerivativesMatchFiniteDifferences) {
  std::mt19937_64 rng(42);
  constexpr double h = 1e-5;
  for (int trial = 0; trial < 20; ++trial) {
    Schedule schedule;
    schedule.Reset(FlatState::Hover(test::UniformVector(&rng, 10), Uniform(&rng, -3, 3)), 0.0);
    RunRounds(&rng, &schedule, 0.0, 30, 0.2);
    for (int i = 0; i < 200; ++i) {
      const double t = Uniform(&rng, 0.0, schedule.end_time_s() + 1.0);
      const FlatState m = schedule.Evaluate(t - h), c = schedule.Evaluate(t),
                      p = schedule.Evaluate(t + h);
      constexpr double tol = 2e-6;
      EXPECT_LT(RelErr((p.p_W - m.p_W) / (2 * h), c.v_W), tol) << t;
      EXPECT_LT(RelErr((p.v_W - m.v_W) / (2 * h), c.a_W), tol) << t;
      EXPECT_LT(RelErr((p.a_W - m.a_W) / (2 * h), c.j_W), tol) << t;
      // Snap is continuous at seams but its derivative is not: the central difference of
      // jerk is then only O(h) accurate, so skip snap within 2h of a seam.
      bool near_seam = false;
      for (const ScheduleSegment& seg : schedule.segments()) {
        near_seam = near_seam || std::abs(seg.t_start_s - t) < 2 * h;
      }
      if (!near_seam) {
        EXPECT_LT(RelErr((p.j_W - m.j_W) / (2 * h), c.s_W), 1e-5) << t;
      }
      EXPECT_LT(RelErr((p.yaw - m.yaw) / (2 * h), c.yaw_rate), tol) << t;
    }
  }
}

// The invariant: a schedule that is never re-committed runs out and ends at rest.
TEST(Schedule, NeverRecommittedEndsAtRest) {
  std::mt19937_64 rng(43);
  for (int trial = 0; trial < 40; ++trial) {
    Schedule schedule;
    schedule.Reset(FlatState::Hover(test::UniformVector(&rng, 10), 0.0), 5.0);
    const double t_next = RunRounds(&rng, &schedule, 5.0, 1 + trial, 0.0);
    const double end = schedule.end_time_s();
    EXPECT_GT(end, t_next);
    EXPECT_TRUE(schedule.EndsAtRest(1e-9));
    ExpectAtRest(schedule.Evaluate(end), 1e-9);
    ExpectAtRest(schedule.Evaluate(end + 30.0), 1e-9);
    EXPECT_LT((schedule.Evaluate(end + 30.0).p_W - schedule.Evaluate(end).p_W).norm(), 1e-12);
    EXPECT_EQ(schedule.segments().back().kind, SegmentKind::kStop);
  }
}

TEST(Schedule, HoverBeforeTheFirstSegmentAndBeforeAnyCommit) {
  Schedule schedule;
  ExpectAtRest(schedule.Evaluate(-5.0), 0.0);
  EXPECT_TRUE(schedule.EndsAtRest());
  FlatState hover = FlatState::Hover({1, 2, 3}, 0.5);
  hover.v_W = {1, 1, 1};  // ignored: Reset hovers
  schedule.Reset(hover, 10.0);
  for (double t : {0.0, 10.0, 50.0}) {
    const FlatState s = schedule.Evaluate(t);
    EXPECT_EQ(s.p_W, Eigen::Vector3d(1, 2, 3));
    EXPECT_EQ(s.yaw, 0.5);
    ExpectAtRest(s, 0.0);
  }
  EXPECT_EQ(schedule.segments().size(), 1u);
  EXPECT_EQ(schedule.segments().front().kind, SegmentKind::kHover);
}

TEST(Schedule, CommitLayoutAndPruning) {
  std::mt19937_64 rng(44);
  ScheduleOptions options;
  options.retention_s = 2.0;
  Schedule schedule(options);
  schedule.Reset(FlatState::Hover({0, 0, 1}, 0.0), 0.0);
  const double t_next = RunRounds(&rng, &schedule, 0.0, 2000, 0.1);
  // Bounded memory: only segments within the retention window (plus the current ones).
  EXPECT_LE(schedule.segments().size(), static_cast<std::size_t>(2 * (2.0 / kPeriodS) + 4));
  EXPECT_GE(schedule.start_time_s(), t_next - 2.0 - 2 * kPeriodS - 3.0);
  // A commit at t_k puts γ at t_k + t_p and the stop at t_k + 2 t_p.
  const FlatState S = schedule.Evaluate(t_next + kPeriodS);
  auto prim = std::make_shared<ForwardArcPrimitive>(S, ArcCommand{2, 0, 0.3}, 2.0);
  auto stop = std::make_shared<ForwardArcPrimitive>(
      MakeStopPrimitive(prim->Evaluate(kPeriodS), StopLimits{}));
  schedule.Commit(t_next, kPeriodS, prim, stop);
  const auto& segs = schedule.segments();
  ASSERT_GE(segs.size(), 3u);
  EXPECT_EQ(segs[segs.size() - 2].trajectory, prim);
  EXPECT_EQ(segs.back().trajectory, stop);
  EXPECT_DOUBLE_EQ(segs[segs.size() - 2].t_start_s, t_next + kPeriodS);
  EXPECT_DOUBLE_EQ(segs.back().t_start_s, t_next + 2 * kPeriodS);
  EXPECT_DOUBLE_EQ(schedule.end_time_s(), t_next + 2 * kPeriodS + stop->duration_s());
  const double t = t_next + 1.5 * kPeriodS;
  EXPECT_EQ(schedule.Evaluate(t).p_W, prim->Evaluate(t - (t_next + kPeriodS)).p_W);
  schedule.PruneBefore(t);
  EXPECT_EQ(schedule.segments().size(), 2u);
}

TEST(Schedule, MisuseThrows) {
  Schedule schedule;
  schedule.Reset(FlatState::Hover({0, 0, 1}, 0.0), 1.0);
  const FlatState S = schedule.Evaluate(1.0 + kPeriodS);
  auto prim = std::make_shared<ForwardArcPrimitive>(S, ArcCommand{2, 0, 0.3}, 2.0);
  auto stop = std::make_shared<ForwardArcPrimitive>(
      MakeStopPrimitive(prim->Evaluate(kPeriodS), StopLimits{}));
  EXPECT_THROW(schedule.Commit(0.5, kPeriodS, prim, stop), InputError);  // before Reset time
  EXPECT_THROW(schedule.Commit(1.0, 0.0, prim, stop), InputError);
  EXPECT_THROW(schedule.Commit(1.0, -kPeriodS, prim, stop), InputError);
  EXPECT_THROW(schedule.Commit(NAN, kPeriodS, prim, stop), InputError);
  EXPECT_THROW(schedule.Commit(1.0, kPeriodS, nullptr, stop), InputError);
  EXPECT_THROW(schedule.Commit(1.0, 3.0, prim, stop), InputError);  // primitive shorter than t_p
  FlatState elsewhere = S;
  elsewhere.p_W.x() += 0.1;
  auto wrong = std::make_shared<ForwardArcPrimitive>(elsewhere, ArcCommand{2, 0, 0.3}, 2.0);
  try {
    schedule.Commit(1.0, kPeriodS, wrong, stop);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("primitive does not start"));
    EXPECT_THAT(e.what(), HasSubstr("position"));
  }
  auto wrong_stop = std::make_shared<ForwardArcPrimitive>(MakeStopPrimitive(S, StopLimits{}));
  EXPECT_THROW(schedule.Commit(1.0, kPeriodS, prim, wrong_stop), InputError);
  schedule.Commit(1.0, kPeriodS, prim, stop);
  EXPECT_THROW(schedule.Commit(0.9, kPeriodS, prim, stop), InputError);  // time backwards
  ScheduleOptions bad;
  bad.retention_s = -1;
  try {
    Schedule s(bad);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("schedule.retention_s"));
  }
  EXPECT_THROW(schedule.Reset(FlatState::Hover({NAN, 0, 0}, 0), 0.0), InputError);
}

// Translate moves the position of every state by the offset and leaves the times, the
// derivatives and yaw alone; further commits continue from the moved reference with their seams
// checked; a non-finite offset is refused.
TEST(Schedule, TranslateMovesThePositionsAndNothingElse) {
  std::mt19937_64 rng(47);
  Schedule schedule;
  schedule.Reset(FlatState::Hover(test::UniformVector(&rng, 10), 0.3), 2.0);
  double t_k = RunRounds(&rng, &schedule, 2.0, 12, 0.2);
  const Schedule before = schedule;
  const Eigen::Vector3d delta(0.04, -0.11, 0.31);
  schedule.Translate(delta);
  ASSERT_EQ(schedule.segments().size(), before.segments().size());
  EXPECT_DOUBLE_EQ(schedule.end_time_s(), before.end_time_s());
  for (double t = 1.5; t < before.end_time_s() + 1.0; t += 0.037) {
    const FlatState a = before.Evaluate(t), b = schedule.Evaluate(t);
    EXPECT_LT((b.p_W - a.p_W - delta).norm(), 1e-12) << t;
    EXPECT_EQ(b.v_W, a.v_W) << t;
    EXPECT_EQ(b.a_W, a.a_W) << t;
    EXPECT_EQ(b.j_W, a.j_W) << t;
    EXPECT_EQ(b.s_W, a.s_W) << t;
    EXPECT_EQ(b.yaw, a.yaw) << t;
    EXPECT_EQ(b.yaw_rate, a.yaw_rate) << t;
  }
  EXPECT_TRUE(schedule.EndsAtRest(1e-9));
  t_k = RunRounds(&rng, &schedule, t_k, 6, 0.0);  // seams checked against the moved reference
  EXPECT_TRUE(schedule.EndsAtRest(1e-9));
  EXPECT_THROW(schedule.Translate({0.0, NAN, 0.0}), InputError);
}

}  // namespace
}  // namespace arcnav
