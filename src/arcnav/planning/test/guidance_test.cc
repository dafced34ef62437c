#include "arcnav/planning/guidance.h"

#include <cmath>

#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/perception/depth_history.h"

namespace arcnav {
namespace {

// A camera at p looking along +x_W (optical z = x_W, optical x = −y_W, optical y = −z_W).
Eigen::Isometry3d LookAlongX(const Eigen::Vector3d& p) {
  Eigen::Matrix3d R;
  R.col(0) = -Eigen::Vector3d::UnitY();
  R.col(1) = -Eigen::Vector3d::UnitZ();
  R.col(2) = Eigen::Vector3d::UnitX();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}

// A frame from a camera at p (looking along +x) of a wall x = p.x + distance spanning
// |y − p.y| <= half_width; rows are kept when keep_row(v) (e.g. only the upper part).
DepthFrame WallFrame(const Eigen::Vector3d& p, double distance, double half_width,
                     bool (*keep_row)(int) = nullptr) {
  DepthFrame f;
  f.X_WC = LookAlongX(p);
  const CameraIntrinsics& k = f.intrinsics;
  f.depth_m.assign(static_cast<std::size_t>(k.width_px) * k.height_px, 0.0f);
  for (int v = 0; v < k.height_px; ++v) {
    if (keep_row && !keep_row(v)) continue;
    for (int u = 0; u < k.width_px; ++u) {
      if (std::abs((u - k.cx_px) * distance / k.fx_px) <= half_width) {
        f.depth_m[static_cast<std::size_t>(v) * k.width_px + u] = static_cast<float>(distance);
      }
    }
  }
  f.Validate();
  return f;
}

DepthFrame EmptyFrame(const Eigen::Vector3d& p) {
  DepthFrame f = WallFrame(p, 5.0, -1.0);  // no pixel passes |y| <= -1
  return f;
}

const Eigen::Vector3d kStart(0, 0, 1.5), kGoal(12, 0, 1.5);

TEST(Guidance, WithNothingSeenTheCostIsTheStraightLineDistance) {
  Guidance guidance;
  guidance.SetGoal(kGoal, kStart);
  guidance.Insert(EmptyFrame(kStart));
  guidance.Update(kStart, 0.0);
  ASSERT_TRUE(guidance.has_path());
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 0, 1.5), Eigen::Vector3d(3, 2, 1.5),
                                   Eigen::Vector3d(5, -4, 2.5), Eigen::Vector3d(14, 1, 1.0)}) {
    EXPECT_NEAR(guidance.CostToGo(p), (kGoal - p).norm(), 1e-9) << p.transpose();
  }
  EXPECT_DOUBLE_EQ(guidance.SightDistance(kStart, 6.0), 6.0);
}

TEST(Guidance, TheCostGoesAroundASeenWallAndRemembersIt) {
  GuidanceOptions options;
  Guidance guidance(options);
  guidance.SetGoal(kGoal, kStart);
  // A 6 m wide wall 6 m ahead, between start and goal.
  guidance.Insert(WallFrame(kStart, 6.0, 3.0));
  guidance.Update(kStart, 0.0);
  ASSERT_TRUE(guidance.has_path());
  const auto& path = guidance.path();
  // The path keeps blocked_radius from the wall (cell centres; the wall occupies x in the
  // cell at 6 m, |y| <= 3) and goes around one end.
  bool around = false;
  for (const Eigen::Vector3d& q : path) {
    EXPECT_FALSE(guidance.Blocked(q) && (q - kStart).head<2>().norm() > 1.0) << q.transpose();
    if (std::abs(q.x() - 6.0) < 0.5)
      around = around || std::abs(q.y()) > 3.0 + options.blocked_radius_m;
  }
  EXPECT_TRUE(around);
  // Around the wall's end: sqrt(6² + 3.5²) twice at least.
  const double geodesic = 2.0 * std::hypot(6.0, 3.0 + options.blocked_radius_m);
  EXPECT_GT(guidance.CostToGo(kStart), geodesic - 0.3);
  EXPECT_LT(guidance.CostToGo(kStart), geodesic + 1.0);
  EXPECT_FALSE(guidance.Visible(kStart, kGoal));
  // A point beside the wall's end is nearer to go than one straight in front of the wall,
  // although the latter is nearer the goal in a straight line.
  const Eigen::Vector3d beside(6.0, 4.5, 1.5), in_front(5.0, 0.0, 1.5);
  ASSERT_LT((kGoal - in_front).norm(), (kGoal - beside).norm());
  EXPECT_LT(guidance.CostToGo(beside), guidance.CostToGo(in_front));
  // The path sees about 6 m (to where it bends around the wall), less than 12.
  EXPECT_LT(guidance.SightDistance(kStart, 12.0), 9.0);

  // Memory: frames without the wall (it left the view) do not open it again.
  for (int i = 0; i < 40; ++i) guidance.Insert(EmptyFrame(kStart));
  guidance.Update(Eigen::Vector3d(0.2, 0, 1.5), 2.0);
  EXPECT_GT(guidance.CostToGo(kStart), geodesic - 0.3);

  // A new goal beyond the old map keeps what was seen.
  const Eigen::Vector3d far_goal(40, 0, 1.5);
  guidance.SetGoal(far_goal, kStart);
  guidance.Update(kStart, 3.0);
  ASSERT_TRUE(guidance.has_path());
  EXPECT_GT(guidance.CostToGo(kStart), (far_goal - kStart).norm() + 0.5);
  EXPECT_GT(guidance.stats().searches, 1);
}

bool UpperRowsOnly(int v) { return v < 40; }

TEST(Guidance, OnlyReturnsNearTheFlightAltitudeBlock) {
  // Rows above v = 40 see the wall at least (120 − 40) · 6 / 212.5 = 2.26 m above the camera:
  // outside the 0.6 m band at the camera's altitude, inside it 2.3 m higher up.
  Guidance guidance;
  guidance.SetGoal(kGoal, kStart);
  guidance.Insert(WallFrame(kStart, 6.0, 3.0, &UpperRowsOnly));
  guidance.Update(kStart, 0.0);
  EXPECT_NEAR(guidance.CostToGo(kStart), (kGoal - kStart).norm(), 1e-9);
  const Eigen::Vector3d high = kStart + Eigen::Vector3d(0, 0, 2.6);
  guidance.Update(high, 1.0);
  EXPECT_GT(guidance.CostToGo(high), (kGoal - high).norm() + 1.0);
}

TEST(Guidance, DisabledGivesTheStraightLineDistance) {
  GuidanceOptions options;
  options.enabled = false;
  Guidance guidance(options);
  guidance.SetGoal(kGoal, kStart);
  guidance.Insert(WallFrame(kStart, 6.0, 3.0));
  guidance.Update(kStart, 0.0);
  EXPECT_FALSE(guidance.has_path());
  EXPECT_DOUBLE_EQ(guidance.CostToGo(kStart), (kGoal - kStart).norm());
}

TEST(Guidance, AnEnclosedGoalFallsBackToTheStraightLine) {
  // Walls all around the start (four frames, one per direction) leave no path.
  Guidance guidance;
  guidance.SetGoal(kGoal, kStart);
  for (int k = 0; k < 4; ++k) {
    DepthFrame f = WallFrame(kStart, 3.0, 4.0);
    f.X_WC.linear() = Eigen::AngleAxisd(k * M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                      f.X_WC.linear();
    guidance.Insert(f);
  }
  guidance.Update(kStart, 0.0);
  EXPECT_FALSE(guidance.has_path());
  EXPECT_DOUBLE_EQ(guidance.CostToGo(kStart), (kGoal - kStart).norm());
}

TEST(Guidance, SameInputsGiveTheSamePath) {
  auto run = [] {
    Guidance g;
    g.SetGoal(kGoal, kStart);
    g.Insert(WallFrame(kStart, 6.0, 3.0));
    g.Update(kStart, 0.0);
    return g.path();
  };
  const auto a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]);
}

TEST(Guidance, AGoalTooFarForAMapFallsBackToTheStraightLine) {
  // A goal 1e13 m away once reached an int cast of the cell count (undefined behaviour; the
  // sanitizer build checks float-cast-overflow). Beyond kMaxCells there is no map: nothing
  // seen is kept and the cost is Euclidean, while a goal 100 m away gets its map.
  for (const double x_m : {1e13, -1e13, 1e300}) {
    Guidance guidance;
    const Eigen::Vector3d far(x_m, 0.0, 1.5);
    guidance.SetGoal(far, kStart);
    guidance.Insert(WallFrame(kStart, 4.0, 3.0));
    guidance.Update(kStart, 0.0);
    EXPECT_FALSE(guidance.has_path()) << x_m;
    EXPECT_TRUE(guidance.BlockedCells(kStart.head<2>(), 10.0).empty()) << x_m;
    EXPECT_DOUBLE_EQ(guidance.CostToGo(kStart), (far - kStart).norm()) << x_m;
  }
  Guidance near;
  near.SetGoal(Eigen::Vector3d(100.0, 0.0, 1.5), kStart);
  near.Insert(WallFrame(kStart, 4.0, 3.0));
  near.Update(kStart, 0.0);
  EXPECT_FALSE(near.BlockedCells(kStart.head<2>(), 10.0).empty());
}

// Stereo mixes a foreground edge with its background (flying pixels): with edge_window_px the
// map leaves out every return that has a nearer one beside it, so those points do not block
// their cells, while the foreground, the background away from the edge and a thin foreground
// (in front of everything beside it) still do.
TEST(Guidance, ReturnsBehindADepthEdgeAreLeftOutOfTheMap) {
  DepthFrame f;
  f.X_WC = LookAlongX(kStart);
  const CameraIntrinsics& k = f.intrinsics;
  const int edge_u = 150, thin_u = 300;
  f.depth_m.assign(static_cast<std::size_t>(k.width_px) * k.height_px, 0.0f);
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      float d = u <= edge_u ? 3.0f : 8.0f;           // a pillar, and a wall behind it
      if (u == edge_u + 1 || u == edge_u) d = 5.5f;  // flying pixels on both sides
      if (u == thin_u) d = 2.0f;                     // a one-pixel pole
      f.depth_m[static_cast<std::size_t>(v) * k.width_px + u] = d;
    }
  }
  f.Validate();
  const int v = static_cast<int>(k.cy_px);
  const auto at = [&](int u, double d) { return f.X_WC * k.BackProject(u, v, d); };
  for (const int window : {0, 2}) {
    SCOPED_TRACE(window);
    GuidanceOptions options;
    options.edge_window_px = window;
    options.pixel_stride = 1;
    Guidance guidance(options);
    guidance.SetGoal(kGoal, kStart);
    guidance.Insert(f);
    guidance.Update(kStart, 0.0);
    EXPECT_EQ(guidance.Blocked(at(edge_u + 1, 5.5)), window == 0);
    EXPECT_EQ(guidance.Blocked(at(edge_u, 5.5)), window == 0);
    EXPECT_EQ(guidance.stats().behind_edges > 0, window > 0);
    EXPECT_TRUE(guidance.Blocked(at(edge_u - 1, 3.0)));  // the pillar's last pixel
    EXPECT_TRUE(guidance.Blocked(at(200, 8.0)));         // the wall, away from the edge
    EXPECT_TRUE(guidance.Blocked(at(thin_u, 2.0)));      // the pole
  }
}

// max_depth_m: returns farther than it stay out of the map (stereo error grows as z²).
TEST(Guidance, ReturnsBeyondMaxDepthAreLeftOutOfTheMap) {
  for (const double max_depth : {0.0, 6.0}) {
    SCOPED_TRACE(max_depth);
    GuidanceOptions options;
    options.max_depth_m = max_depth;
    Guidance near_wall(options), far_wall(options);
    near_wall.SetGoal(kGoal, kStart);
    far_wall.SetGoal(kGoal, kStart);
    near_wall.Insert(WallFrame(kStart, 5.0, 3.0));
    far_wall.Insert(WallFrame(kStart, 7.0, 3.0));
    near_wall.Update(kStart, 0.0);
    far_wall.Update(kStart, 0.0);
    EXPECT_TRUE(near_wall.Blocked(kStart + Eigen::Vector3d(5.0, 0.0, 0.0)));
    EXPECT_EQ(far_wall.Blocked(kStart + Eigen::Vector3d(7.0, 0.0, 0.0)), max_depth == 0.0);
    EXPECT_EQ(far_wall.stats().beyond_depth > 0, max_depth > 0.0);
    EXPECT_EQ(near_wall.stats().beyond_depth, 0);
  }
}

// clear_seen_free_m: a wall that the map holds but that the depth history now sees through
// (a flying pixel's, a drifted estimate's) is cleared when it is near and in view; a wall the
// history still shows is kept, and so is everything with the option off.
TEST(Guidance, ClearingWhatTheHistorySeesFreeOpensTheMapAndKeepsWhatItShows) {
  const double straight = (kGoal - kStart).norm();
  const double geodesic = 2.0 * std::hypot(6.0, 3.0 + GuidanceOptions().blocked_radius_m);
  // The map holds a 6 m wide wall 6 m ahead; the history, a wall 9 m ahead across the view
  // (so the space in front of it is seen free) or the same 6 m wall.
  DepthFrame see_through = WallFrame(kStart, 9.0, 100.0);
  see_through.stamp_ns = kNsPerSecond;
  DepthFrame same_wall = WallFrame(kStart, 6.0, 3.0);
  same_wall.stamp_ns = kNsPerSecond;
  const auto fly = [&](double clear_m, const DepthFrame& seen, GuidanceStats* stats) {
    GuidanceOptions options;
    options.clear_seen_free_m = clear_m;
    Guidance guidance(options);
    guidance.SetGoal(kGoal, kStart);
    guidance.Insert(WallFrame(kStart, 6.0, 3.0));
    guidance.Update(kStart, 0.0);
    EXPECT_GT(guidance.CostToGo(kStart), geodesic - 0.3);
    DepthHistory history;
    history.Insert(seen);
    guidance.Update(kStart, 1.0, &history);
    *stats = guidance.stats();
    return guidance.CostToGo(kStart);
  };
  GuidanceStats stats;
  EXPECT_LT(fly(8.0, see_through, &stats), straight + 0.3);
  EXPECT_GT(stats.cleared_cells, 20);  // the wall's 6 m, 24 cells at 0.25 m
  EXPECT_GE(stats.cleared_slices, stats.cleared_cells);
  EXPECT_GT(fly(8.0, same_wall, &stats), geodesic - 0.3);
  EXPECT_EQ(stats.cleared_cells, 0);
  EXPECT_GT(fly(0.0, see_through, &stats), geodesic - 0.3);  // off: the map keeps it
  EXPECT_EQ(stats.cleared_slices, 0);
  EXPECT_GT(fly(5.0, see_through, &stats), geodesic - 0.3);  // the wall is 6 m away
  EXPECT_EQ(stats.cleared_cells, 0);
}

// clear_margin_per_m: stereo measures a far wall with a scatter growing as d^2, so a frame may
// put it 0.4 m behind where an earlier frame did. The cell-slice's own ball (0.22 m) fits
// between the two and clears the wall at 6 m; the ball grown with range does not, and still
// clears a near wall with the same 0.4 m between the frames.
TEST(Guidance, TheClearingBallGrowsWithRangeSoAFarWallsScatterIsNotSeenThrough) {
  const auto cleared = [](double wall_m, double margin_per_m) {
    GuidanceOptions options;
    options.clear_seen_free_m = 8.0;
    options.clear_margin_per_m = margin_per_m;
    Guidance guidance(options);
    guidance.SetGoal(kGoal, kStart);
    guidance.Insert(WallFrame(kStart, wall_m, 1.0));
    guidance.Update(kStart, 0.0);
    DepthHistory history;
    DepthFrame farther = WallFrame(kStart, wall_m + 0.4, 1.0);
    farther.stamp_ns = kNsPerSecond;
    history.Insert(farther);
    guidance.Update(kStart, 1.0, &history);
    return guidance.stats().cleared_cells;
  };
  EXPECT_GT(cleared(6.0, 0.0), 4);    // the 2 m wall's 8 cells at 0.25 m, less its ends
  EXPECT_EQ(cleared(6.0, 0.008), 0);  // a 0.51 m ball at 6 m reaches the farther returns
  EXPECT_GT(cleared(2.0, 0.008), 4);  // 0.25 m at 2 m does not
}

TEST(Guidance, BadInputIsNamed) {
  Guidance guidance;
  const double nan = std::nan("");
  EXPECT_THROW(guidance.SetGoal(Eigen::Vector3d(nan, 0, 0), kStart), InputError);
  EXPECT_THROW(guidance.SetGoal(kGoal, Eigen::Vector3d(0, nan, 0)), InputError);
  guidance.SetGoal(kGoal, kStart);
  EXPECT_THROW(guidance.Update(Eigen::Vector3d(0, 0, nan), 0.0), InputError);
  GuidanceOptions bad;
  bad.cell_m = 0.0;
  try {
    Guidance g(bad);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("guidance.cell_m"), std::string::npos) << e.what();
  }
  bad = GuidanceOptions();
  bad.pixel_stride = 0;
  EXPECT_THROW(Guidance{bad}, InputError);
  bad = GuidanceOptions();
  bad.edge_window_px = -1;
  EXPECT_THROW(Guidance{bad}, InputError);
  bad = GuidanceOptions();
  bad.edge_jump_fraction = std::nan("");
  EXPECT_THROW(Guidance{bad}, InputError);
  bad = GuidanceOptions();
  bad.max_depth_m = -1.0;
  EXPECT_THROW(Guidance{bad}, InputError);
  bad = GuidanceOptions();
  bad.clear_seen_free_m = -1.0;
  EXPECT_THROW(Guidance{bad}, InputError);
  bad = GuidanceOptions();
  bad.clear_margin_per_m = std::nan("");
  EXPECT_THROW(Guidance{bad}, InputError);
}

}  // namespace
}  // namespace arcnav
