// The ROS-independent logic of arcnav_node: image conversion with its checks, the watchdog,
// the monotonic clock, the odometry buffer and the reference guard. No roscore needed.

#include "arcnav_ros/node_logic.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "arcnav/planning/forward_arc_planner.h"
#include "arcnav_ros/node_config.h"

namespace arcnav::ros_logic {
namespace {

CameraInfoView Info(int w, int h) {
  CameraInfoView info;
  info.width = w;
  info.height = h;
  const double K[9] = {100.0, 0, (w - 1) / 2.0, 0, 100.0, (h - 1) / 2.0, 0, 0, 1};
  std::memcpy(info.K, K, sizeof(K));
  return info;
}

// A random 16UC1 image (little or big endian, padded rows) and the depths it encodes [m].
struct Image16 {
  std::vector<std::uint8_t> bytes;
  std::vector<std::uint16_t> mm;
  ImageView view;
};

Image16 MakeImage16(std::mt19937_64& rng, int w, int h, int pad, bool big_endian) {
  Image16 im;
  const std::uint32_t step = 2 * w + pad;
  im.bytes.assign(static_cast<std::size_t>(step) * h, 0xAB);
  std::uniform_int_distribution<int> d(0, 12000);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::uint16_t x = d(rng) < 1000 ? 0 : static_cast<std::uint16_t>(d(rng));
      im.mm.push_back(x);
      std::uint8_t* p = im.bytes.data() + static_cast<std::size_t>(v) * step + 2 * u;
      p[big_endian ? 1 : 0] = x & 0xff;
      p[big_endian ? 0 : 1] = x >> 8;
    }
  }
  im.view.encoding = "16UC1";
  im.view.width = w;
  im.view.height = h;
  im.view.step_bytes = step;
  im.view.is_bigendian = big_endian;
  im.view.data = im.bytes.data();
  im.view.data_bytes = im.bytes.size();
  return im;
}

// A Forward-Arc planner flying straight through free space for `rounds` rounds from t = 0, its
// odometry and depth following its own reference. Returns the time of the next round.
TimeNs FlyStraight(ForwardArcPlanner& planner, int rounds) {
  const FlatState start = FlatState::Hover({0, 0, 1.5}, 0.0);
  planner.Reset(start, 0);
  planner.SetGoal({40, 0, 1.5});
  CameraIntrinsics k;
  DepthFrame frame;
  frame.intrinsics = k;
  frame.depth_m.assign(static_cast<std::size_t>(k.width_px) * k.height_px, 0.0f);  // all free
  TimeNs t = 0;
  for (int round = 0; round < rounds; ++round) {
    const FlatState ref = planner.Reference(t);
    Odometry o;
    o.stamp_ns = t;
    o.p_WB = ref.p_W;
    o.v_WB = ref.v_W;
    frame.stamp_ns = t;
    frame.X_WC = Eigen::Translation3d(ref.p_W) *
                 Eigen::Quaterniond(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()));
    planner.AddOdometry(o);
    planner.AddDepthFrame(frame);
    planner.Plan(t);
    t += planner.period_ns();
  }
  return t;
}

TEST(ConvertDepthImage, MillimetresRoundTripOverRandomImages) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 40; ++trial) {
    const int w = 1 + static_cast<int>(rng() % 40), h = 1 + static_cast<int>(rng() % 30);
    const int pad = static_cast<int>(rng() % 4) * 2;
    const bool big = (rng() & 1) != 0;
    Image16 im = MakeImage16(rng, w, h, pad, big);
    const ConvertedFrame c =
        ConvertDepthImage(im.view, Info(w, h), 0.4, 10.0, Eigen::Isometry3d::Identity(), 123);
    ASSERT_TRUE(c.frame) << c.error;
    ASSERT_EQ(c.frame->depth_m.size(), im.mm.size());
    EXPECT_EQ(c.frame->stamp_ns, 123);
    for (std::size_t i = 0; i < im.mm.size(); ++i) {
      const double m = im.mm[i] * 1e-3;
      const double expect = (m >= 0.4 && m <= 10.0) ? m : 0.0;
      ASSERT_NEAR(c.frame->depth_m[i], expect, 1e-6) << "pixel " << i;
    }
  }
}

TEST(ConvertDepthImage, MetresAndNonFiniteAreNoReturn) {
  const int w = 5, h = 3;
  std::vector<float> m(w * h, 2.5f);
  m[0] = std::numeric_limits<float>::quiet_NaN();
  m[1] = std::numeric_limits<float>::infinity();
  m[2] = -1.0f;
  m[3] = 50.0f;
  ImageView view;
  view.encoding = "32FC1";
  view.width = w;
  view.height = h;
  view.step_bytes = 4 * w;
  view.data = reinterpret_cast<const std::uint8_t*>(m.data());
  view.data_bytes = 4 * m.size();
  const ConvertedFrame c =
      ConvertDepthImage(view, Info(w, h), 0.4, 10.0, Eigen::Isometry3d::Identity(), 0);
  ASSERT_TRUE(c.frame) << c.error;
  for (int i = 0; i < 4; ++i) EXPECT_EQ(c.frame->depth_m[i], 0.0f) << i;
  for (int i = 4; i < w * h; ++i) EXPECT_FLOAT_EQ(c.frame->depth_m[i], 2.5f);
  for (float d : c.frame->depth_m) EXPECT_TRUE(std::isfinite(d));
}

TEST(ConvertDepthImage, RejectsEveryMalformedInputWithAReason) {
  std::mt19937_64 rng(3);
  const Image16 good = MakeImage16(rng, 8, 6, 0, false);
  const auto reject = [&](ImageView view, CameraInfoView info, Eigen::Isometry3d X,
                          const std::string& needle) {
    const ConvertedFrame c = ConvertDepthImage(view, info, 0.4, 10.0, X, 0);
    EXPECT_FALSE(c.frame);
    EXPECT_NE(c.error.find(needle), std::string::npos) << c.error;
  };
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  ImageView v = good.view;
  v.encoding = "rgb8";
  reject(v, Info(8, 6), I, "encoding");
  reject(good.view, Info(8, 5), I, "does not match");
  v = good.view;
  v.step_bytes = 10;
  reject(v, Info(8, 6), I, "step");
  v = good.view;
  v.data_bytes -= 1;
  reject(v, Info(8, 6), I, "bytes");
  v = good.view;
  v.width = 0;
  reject(v, Info(0, 6), I, "empty");
  CameraInfoView bad_k = Info(8, 6);
  bad_k.K[0] = 0.0;
  reject(good.view, bad_k, I, "K");
  bad_k = Info(8, 6);
  bad_k.K[2] = std::nan("");
  reject(good.view, bad_k, I, "K");
  Eigen::Isometry3d X = I;
  X.translation().x() = std::nan("");
  reject(good.view, Info(8, 6), X, "X_WC");
  X = I;
  X.linear() *= 2.0;
  reject(good.view, Info(8, 6), X, "X_WC");
}

TEST(Watchdog, PriorityAndTimeouts) {
  WatchdogOptions o;
  Watchdog w(o);
  const TimeNs s = kNsPerSecond;
  EXPECT_EQ(w.Check(0), NodeStatus::kWaitingOdometry);
  w.OdometryReceived(0, 0);
  EXPECT_EQ(w.Check(0), NodeStatus::kWaitingGoal);
  w.GoalReceived();
  EXPECT_EQ(w.Check(0), NodeStatus::kWaitingDepth);
  w.DepthReceived(0, 0);
  EXPECT_EQ(w.Check(0), NodeStatus::kOk);
  // Odometry goes stale just past its limit; depth later.
  EXPECT_EQ(w.Check(FromSeconds(o.odometry_timeout_s)), NodeStatus::kOk);
  EXPECT_EQ(w.Check(FromSeconds(o.odometry_timeout_s) + 1), NodeStatus::kStaleOdometry);
  w.OdometryReceived(s, s);
  EXPECT_EQ(w.Check(s), NodeStatus::kStaleDepth);
  w.DepthReceived(s, s);
  EXPECT_EQ(w.Check(s), NodeStatus::kOk);
  w.BadInput(s);
  EXPECT_EQ(w.Check(s + 1), NodeStatus::kBadInput);
  const TimeNs later = s + FromSeconds(o.bad_input_hold_s);
  w.OdometryReceived(later, later);
  w.DepthReceived(later, later);
  EXPECT_EQ(w.Check(s + FromSeconds(o.bad_input_hold_s)), NodeStatus::kOk);
  w.TimeJump(2 * s);
  EXPECT_EQ(w.Check(2 * s), NodeStatus::kTimeJump);
  EXPECT_THROW(Watchdog(WatchdogOptions{.odometry_timeout_s = 0.0}), InputError);
  EXPECT_THROW(Watchdog(WatchdogOptions{.time_jump_tolerance_s = 0.0}), InputError);
}

// A stamp from the future counts as received on arrival: an hour-ahead stamp that got past the
// odometry check (or a depth frame's) must not keep the input "fresh" for an hour.
TEST(Watchdog, FutureStampsCountFromTheirArrival) {
  WatchdogOptions o;
  const TimeNs now = 50 * kNsPerSecond, hour = 3600 * kNsPerSecond;
  Watchdog w(o);
  w.GoalReceived();
  w.OdometryReceived(now + hour, now);
  w.DepthReceived(now + hour, now);
  EXPECT_EQ(w.Check(now), NodeStatus::kOk);
  EXPECT_EQ(w.Check(now + FromSeconds(o.odometry_timeout_s)), NodeStatus::kOk);
  EXPECT_EQ(w.Check(now + FromSeconds(o.odometry_timeout_s) + 1), NodeStatus::kStaleOdometry);
  w.OdometryReceived(now + FromSeconds(o.depth_timeout_s), now + FromSeconds(o.depth_timeout_s));
  EXPECT_EQ(w.Check(now + FromSeconds(o.depth_timeout_s) + 1), NodeStatus::kStaleDepth);
}

TEST(MonotonicClock, NeverGoesBackwardsAndAbsorbsJumps) {
  std::mt19937_64 rng(5);
  MonotonicClock clock(0.01, 1.0, 0.05);
  TimeNs ros = 5 * kNsPerSecond;
  TimeNs last = clock.Advance(ros).planner_ns;
  int jumps = 0;
  for (int k = 0; k < 5000; ++k) {
    const int r = static_cast<int>(rng() % 100);
    TimeNs step = FromSeconds(0.01);
    if (r == 0) step = -FromSeconds(3.0);  // bag loop / sim restart
    if (r == 1) step = FromSeconds(30.0);  // NTP step forward
    ros += step;
    const MonotonicClock::Tick t = clock.Advance(ros);
    ASSERT_GT(t.planner_ns, last);
    if (t.jumped) {
      ++jumps;
      EXPECT_EQ(t.planner_ns - last, FromSeconds(0.01));
    } else {
      EXPECT_EQ(t.planner_ns - last, step);
    }
    EXPECT_EQ(clock.ToPlanner(ros), t.planner_ns);
    EXPECT_EQ(clock.ToRos(t.planner_ns), ros);
    last = t.planner_ns;
  }
  EXPECT_GT(jumps, 50);
}

// Forward jumps under a second are jumps: in sim time (no independent clock) any step longer
// than a tick plus the tolerance, in real time any step the steady clock disagrees with. A late
// tick in real time (both clocks advanced) is not one: that time really passed.
TEST(MonotonicClock, DetectsForwardJumpsUnderOneSecond) {
  const double tick_s = 0.01, tolerance_s = 0.05;
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> jump_s(tolerance_s + 0.002, 0.99);
  std::uniform_real_distribution<double> jitter_s(-0.5 * tick_s, 0.4 * tolerance_s);  // step > 0
  std::uniform_real_distribution<double> late_s(0.0, 0.9);
  for (const bool real_time : {false, true}) {
    MonotonicClock clock(tick_s, 1.0, tolerance_s);
    TimeNs ros = 7 * kNsPerSecond, steady = 123 * kNsPerSecond;
    const auto steady_or_none = [&]() {
      return real_time ? std::optional<TimeNs>(steady) : std::nullopt;
    };
    TimeNs last = clock.Advance(ros, steady_or_none()).planner_ns;
    int jumps = 0, late = 0;
    for (int k = 0; k < 3000; ++k) {
      const int r = static_cast<int>(rng() % 20);
      TimeNs ros_step = FromSeconds(tick_s), steady_step = FromSeconds(tick_s);
      bool expect_jump = false;
      if (r == 0) {  // the ROS clock steps forward by 0.05..1 s
        const double j = jump_s(rng);
        ros_step += FromSeconds(j);
        expect_jump = true;
      } else if (r == 1 && real_time) {  // a late tick: both clocks advanced
        const TimeNs l = FromSeconds(late_s(rng));
        ros_step += l;
        steady_step += l;
        ++late;
      } else if (real_time) {  // ordinary disagreement within the tolerance
        ros_step += FromSeconds(jitter_s(rng));
      }
      ros += ros_step;
      steady += steady_step;
      const MonotonicClock::Tick t = clock.Advance(ros, steady_or_none());
      ASSERT_EQ(t.jumped, expect_jump)
          << (real_time ? "real" : "sim") << " step " << k << ": " << ToSeconds(ros_step) << " s";
      if (t.jumped) {
        ++jumps;
        EXPECT_EQ(t.planner_ns - last, FromSeconds(tick_s));  // holds its time
      } else {
        EXPECT_EQ(t.planner_ns - last, ros_step);
      }
      last = t.planner_ns;
    }
    EXPECT_GT(jumps, 100);
    if (real_time) {
      EXPECT_GT(late, 100);
    }
  }
  // Backwards by a little is a jump in both modes; forward beyond max_forward_step_s (a stall
  // of a second) even when the steady clock agrees.
  MonotonicClock real(tick_s, 1.0, tolerance_s);
  real.Advance(kNsPerSecond, 0);
  EXPECT_TRUE(real.Advance(kNsPerSecond - FromSeconds(0.001), FromSeconds(0.01)).jumped);
  EXPECT_TRUE(real.Advance(3 * kNsPerSecond, FromSeconds(2.02)).jumped);
  EXPECT_THROW(MonotonicClock(tick_s, 1.0, 0.0), InputError);
}

// The property the clock exists for: a 0.5 s forward step of the ROS clock does not move the
// reference along the committed path (a flying planner at ~3 m/s would leap 1.5 m). With the
// detection disabled (tolerance and max step 1 s, the node before this check) it does leap, so
// the test can fail.
TEST(MonotonicClock, ReferenceDoesNotLeapWhenTheClockJumpsForward) {
  const double tick_s = 0.01;
  const auto max_leap_m = [&](double tolerance_s, bool real_time) {
    ForwardArcPlanner planner;
    const TimeNs t0 = FlyStraight(planner, 24);
    EXPECT_GT(planner.Reference(t0).v_W.norm(), 2.0) << "the planner should be cruising";
    MonotonicClock clock(tick_s, 1.0, tolerance_s);
    // ROS time far from the planner's: the offset is the clock's business.
    TimeNs ros = 1000 * kNsPerSecond, steady = 5 * kNsPerSecond;
    const auto steady_or_none = [&]() {
      return real_time ? std::optional<TimeNs>(steady) : std::nullopt;
    };
    const TimeNs offset = t0 - clock.Advance(ros, steady_or_none()).planner_ns;
    Eigen::Vector3d last = planner.Reference(t0).p_W;
    double leap = 0.0;
    for (int k = 1; k <= 60; ++k) {
      ros += FromSeconds(k == 30 ? tick_s + 0.5 : tick_s);  // the jump at tick 30
      steady += FromSeconds(tick_s);
      const MonotonicClock::Tick t = clock.Advance(ros, steady_or_none());
      const Eigen::Vector3d p = planner.Reference(t.planner_ns + offset).p_W;
      leap = std::max(leap, (p - last).norm());
      last = p;
    }
    return leap;
  };
  for (const bool real_time : {false, true}) {
    EXPECT_LT(max_leap_m(0.05, real_time), 0.05) << (real_time ? "real" : "sim") << " time";
    EXPECT_GT(max_leap_m(1.0, real_time), 1.0) << "without the check the reference leaps";
  }
}

OdometryView GoodOdometry(TimeNs stamp_ns) {
  OdometryView m;
  m.frame_id = "world";
  m.child_frame_id = "base_link";
  m.stamp_ns = stamp_ns;
  m.p_WB = {1.0, 2.0, 1.5};
  m.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  m.v = {2.0, 0.0, 0.1};
  m.w_B = {0.0, 0.0, 0.3};
  return m;
}

TEST(CheckOdometry, AcceptsAGoodMessageWithItsTwistInTheWorldFrame) {
  OdometryCheckOptions o;
  const TimeNs now = 10 * kNsPerSecond;
  const CheckedOdometry c = CheckOdometry(GoodOdometry(now), o, now, nullptr);
  ASSERT_TRUE(c.odometry) << c.error;
  EXPECT_EQ(c.fault, OdometryFault::kNone);
  EXPECT_TRUE(c.error.empty());
  EXPECT_EQ(c.odometry->stamp_ns, now);
  EXPECT_EQ(c.odometry->p_WB, Eigen::Vector3d(1.0, 2.0, 1.5));
  // Body x is world y after a quarter turn: a body-frame twist (REP-105) is rotated into W.
  EXPECT_LT((c.odometry->v_WB - Eigen::Vector3d(0.0, 2.0, 0.1)).norm(), 1e-12);
  EXPECT_EQ(c.odometry->w_B, Eigen::Vector3d(0.0, 0.0, 0.3));
  // VINS-Fusion: child frame "world", twist in the world frame, taken as it is.
  o.child_frame = "world";
  o.velocity_in_body = false;
  EXPECT_NO_THROW(o.Validate());
  OdometryView vins = GoodOdometry(now);
  vins.child_frame_id = "world";
  const CheckedOdometry v = CheckOdometry(vins, o, now, nullptr);
  ASSERT_TRUE(v.odometry) << v.error;
  EXPECT_EQ(v.odometry->v_WB, Eigen::Vector3d(2.0, 0.0, 0.1));
  // ... and a child frame that is the world frame with a body twist is a configuration error.
  o.velocity_in_body = true;
  try {
    o.Validate();
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("~velocity_in_body"), std::string::npos) << e.what();
  }
  EXPECT_THROW(OdometryCheckOptions{.quaternion_norm_tolerance = 0.0}.Validate(), InputError);
  EXPECT_THROW(OdometryCheckOptions{.max_future_stamp_s = -0.1}.Validate(), InputError);
}

TEST(CheckOdometry, RejectsEveryNonFiniteFieldNamingIt) {
  const OdometryCheckOptions o;
  const double bad[] = {std::numeric_limits<double>::quiet_NaN(),
                        std::numeric_limits<double>::infinity(),
                        -std::numeric_limits<double>::infinity()};
  // The 13 numbers of a message: position 3, orientation 4, linear 3, angular 3.
  for (int field = 0; field < 13; ++field) {
    for (const double x : bad) {
      OdometryView m = GoodOdometry(0);
      std::string name;
      if (field < 3) {
        m.p_WB[field] = x, name = "position";
      } else if (field < 7) {
        m.q_WB.coeffs()[field - 3] = x, name = "orientation";
      } else if (field < 10) {
        m.v[field - 7] = x, name = "linear velocity";
      } else {
        m.w_B[field - 10] = x, name = "angular velocity";
      }
      const CheckedOdometry c = CheckOdometry(m, o, 0, nullptr);
      EXPECT_FALSE(c.odometry) << "field " << field << " = " << x;
      EXPECT_EQ(c.fault, OdometryFault::kNonFinite) << "field " << field;
      EXPECT_NE(c.error.find(name), std::string::npos) << c.error;
      EXPECT_NE(c.error.find("not finite"), std::string::npos) << c.error;
    }
  }
}

// Rejected beyond |‖q‖ - 1| > 1e-3, never silently normalised; normalised within.
TEST(CheckOdometry, RejectsQuaternionsFarFromUnitNorm) {
  const OdometryCheckOptions o;
  ASSERT_DOUBLE_EQ(o.quaternion_norm_tolerance, 1e-3);
  std::mt19937_64 rng(17);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> scale(0.99, 1.01);
  int accepted = 0, rejected = 0;
  for (int i = 0; i < 2000; ++i) {
    Eigen::Vector4d c(n(rng), n(rng), n(rng), n(rng));
    c.normalize();
    const double norm = scale(rng);
    OdometryView m = GoodOdometry(0);
    m.q_WB.coeffs() = norm * c;
    const CheckedOdometry r = CheckOdometry(m, o, 0, nullptr);
    if (std::abs(norm - 1.0) > o.quaternion_norm_tolerance) {
      ++rejected;
      ASSERT_FALSE(r.odometry) << "norm " << norm;
      EXPECT_EQ(r.fault, OdometryFault::kQuaternionNorm);
      EXPECT_NE(r.error.find("norm"), std::string::npos) << r.error;
    } else {
      ++accepted;
      ASSERT_TRUE(r.odometry) << "norm " << norm << ": " << r.error;
      EXPECT_NEAR(r.odometry->q_WB.norm(), 1.0, 1e-12);
      EXPECT_LT((r.odometry->q_WB.coeffs() - c).norm(), 1e-12);
    }
  }
  EXPECT_GT(accepted, 100);
  EXPECT_GT(rejected, 1000);
  // An unset orientation (all zero) and a hand-typed 45° yaw.
  OdometryView zero = GoodOdometry(0);
  zero.q_WB.coeffs().setZero();
  EXPECT_EQ(CheckOdometry(zero, o, 0, nullptr).fault, OdometryFault::kQuaternionNorm);
  OdometryView typed = GoodOdometry(0);
  typed.q_WB = Eigen::Quaterniond(0.924, 0.0, 0.0, 0.383);
  EXPECT_TRUE(CheckOdometry(typed, o, 0, nullptr).odometry);
}

TEST(CheckOdometry, RejectsFramesOtherThanTheConfiguredOnes) {
  OdometryCheckOptions o;
  o.world_frame = "map";
  o.child_frame = "body";
  OdometryView m = GoodOdometry(0);
  m.frame_id = "map";
  m.child_frame_id = "body";
  EXPECT_TRUE(CheckOdometry(m, o, 0, nullptr).odometry);
  for (const char* frame : {"world", "", "odom", "Map"}) {
    OdometryView w = m;
    w.frame_id = frame;
    const CheckedOdometry c = CheckOdometry(w, o, 0, nullptr);
    EXPECT_FALSE(c.odometry) << frame;
    EXPECT_EQ(c.fault, OdometryFault::kWrongFrame) << frame;
    EXPECT_NE(c.error.find("'" + std::string(frame) + "' is not the world frame 'map'"),
              std::string::npos)
        << c.error;
  }
  for (const char* child : {"base_link", "", "map", "camera"}) {
    OdometryView w = m;
    w.child_frame_id = child;
    const CheckedOdometry c = CheckOdometry(w, o, 0, nullptr);
    EXPECT_FALSE(c.odometry) << child;
    EXPECT_EQ(c.fault, OdometryFault::kWrongChildFrame) << child;
    EXPECT_NE(c.error.find("~odometry_child_frame"), std::string::npos) << c.error;
  }
}

TEST(CheckOdometry, RejectsStampsBeforeTheNewest) {
  const OdometryCheckOptions o;
  const TimeNs now = 20 * kNsPerSecond;
  OdometryBuffer buffer;
  ASSERT_TRUE(buffer.Add(*CheckOdometry(GoodOdometry(now - 5), o, now, nullptr).odometry));
  const CheckedOdometry back = CheckOdometry(GoodOdometry(now - 6), o, now, buffer.newest());
  EXPECT_FALSE(back.odometry);
  EXPECT_EQ(back.fault, OdometryFault::kStampBackwards);
  EXPECT_NE(back.error.find("before the newest"), std::string::npos) << back.error;
  EXPECT_TRUE(CheckOdometry(GoodOdometry(now - 5), o, now, buffer.newest()).odometry);  // equal
  EXPECT_TRUE(CheckOdometry(GoodOdometry(now), o, now, buffer.newest()).odometry);
}

// The node's odometry path (arcnav_node.cc OnOdometry) at 100 Hz: a message stamped an hour
// ahead is rejected (it would have stood in the buffer ahead of every honest message and kept
// the watchdog quiet for an hour); the honest stream goes on; one stamped within the tolerance
// ahead counts from its arrival; when the stream stops, staleness is detected on time.
TEST(CheckOdometry, FutureStampsDoNotDisableTheStalenessWatchdog) {
  const OdometryCheckOptions o;
  WatchdogOptions wo;
  Watchdog watchdog(wo);
  watchdog.GoalReceived();
  OdometryBuffer buffer;
  const auto receive = [&](TimeNs stamp, TimeNs now) {
    const CheckedOdometry c = CheckOdometry(GoodOdometry(stamp), o, now, buffer.newest());
    if (!c.odometry) {
      watchdog.BadInput(now);
      return c;
    }
    EXPECT_TRUE(buffer.Add(*c.odometry));
    watchdog.OdometryReceived(c.odometry->stamp_ns, now);
    return c;
  };
  const TimeNs tick = FromSeconds(0.01);
  TimeNs now = 100 * kNsPerSecond;
  for (int k = 0; k < 100; ++k, now += tick) {
    ASSERT_TRUE(receive(now - FromSeconds(0.02), now).odometry);  // 20 ms latency
    watchdog.DepthReceived(now, now);
  }
  const CheckedOdometry hour = receive(now + 3600 * kNsPerSecond, now);
  EXPECT_FALSE(hour.odometry);
  EXPECT_EQ(hour.fault, OdometryFault::kFutureStamp);
  EXPECT_NE(hour.error.find("3600"), std::string::npos) << hour.error;
  EXPECT_NE(hour.error.find("ahead of the node's clock"), std::string::npos) << hour.error;
  EXPECT_EQ(watchdog.Check(now), NodeStatus::kBadInput);
  // Just past the limit: rejected; within it: accepted, counted from its arrival.
  EXPECT_EQ(receive(now + FromSeconds(o.max_future_stamp_s) + 1, now).fault,
            OdometryFault::kFutureStamp);
  now += tick;
  ASSERT_TRUE(receive(now + FromSeconds(0.04), now).odometry);
  watchdog.DepthReceived(now, now);
  // The stream stops here. Odometry goes stale one timeout after the last arrival, not after
  // its stamp (40 ms later) and not an hour later.
  const TimeNs last_arrival = now;
  const TimeNs stale_at = last_arrival + FromSeconds(wo.odometry_timeout_s) + 1;
  EXPECT_EQ(watchdog.Check(stale_at), NodeStatus::kStaleOdometry);
  EXPECT_EQ(watchdog.Check(last_arrival + 1800 * kNsPerSecond), NodeStatus::kStaleOdometry);
}

TEST(LogThrottle, OncePerPeriodPerKindCountingTheRest) {
  LogThrottle throttle(1.0);
  const TimeNs s = kNsPerSecond;
  int held = -1;
  EXPECT_TRUE(throttle.Allow("odometry non_finite", 0, &held));
  EXPECT_EQ(held, 0);
  // Another kind is not hidden by the first.
  EXPECT_TRUE(throttle.Allow("odometry wrong_frame", 1, &held));
  for (int k = 1; k <= 99; ++k) EXPECT_FALSE(throttle.Allow("odometry non_finite", k * s / 100));
  EXPECT_FALSE(throttle.Allow("odometry wrong_frame", s / 2));
  EXPECT_TRUE(throttle.Allow("odometry non_finite", s, &held));
  EXPECT_EQ(held, 99);
  EXPECT_TRUE(throttle.Allow("odometry wrong_frame", s + 1, &held));
  EXPECT_EQ(held, 1);
  EXPECT_FALSE(throttle.Allow("odometry non_finite", s + s / 2, &held));
  EXPECT_TRUE(throttle.Allow("odometry non_finite", 3 * s, &held));
  EXPECT_EQ(held, 1);
}

TEST(OdometryBuffer, InterpolatesAgainstTheTruePath) {
  OdometryBuffer buf(1.0, 0.05);
  EXPECT_FALSE(buf.PoseAt(0));
  // A body moving on a line at 2 m/s while yawing at 0.5 rad/s, sampled every 10 ms.
  const auto truth = [](double t) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(0.5 * t, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    X.translation() = Eigen::Vector3d(2.0 * t, 1.0, 1.5);
    return X;
  };
  for (int k = 0; k <= 200; ++k) {
    Odometry o;
    o.stamp_ns = FromSeconds(0.01 * k);
    const Eigen::Isometry3d X = truth(0.01 * k);
    o.p_WB = X.translation();
    o.q_WB = Eigen::Quaterniond(X.linear());
    ASSERT_TRUE(buf.Add(o));
  }
  Odometry old;
  old.stamp_ns = 0;
  EXPECT_FALSE(buf.Add(old));
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> d(1.0, 2.0);
  for (int i = 0; i < 200; ++i) {
    const double t = d(rng);
    const auto X = buf.PoseAt(FromSeconds(t));
    ASSERT_TRUE(X);
    EXPECT_LT((X->translation() - truth(t).translation()).norm(), 1e-9);
    EXPECT_LT((X->linear() - truth(t).linear()).norm(), 1e-9);
  }
  EXPECT_TRUE(buf.PoseAt(FromSeconds(2.04)));
  EXPECT_FALSE(buf.PoseAt(FromSeconds(2.06)));
  EXPECT_FALSE(buf.PoseAt(FromSeconds(0.5)));  // older than the 1 s span
}

TEST(ReferenceGuard, NeverPassesNonFinite) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> d(-10, 10);
  ReferenceGuard guard;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  FlatState first;
  first.p_W.x() = nan;
  EXPECT_TRUE(guard.Filter(first).AllFinite());
  for (int i = 0; i < 1000; ++i) {
    FlatState s;
    s.p_W = {d(rng), d(rng), d(rng)};
    s.v_W = {d(rng), d(rng), d(rng)};
    s.yaw = d(rng);
    const bool poison = rng() % 3 == 0;
    if (poison) (rng() & 1 ? s.v_W.y() : s.yaw_rate) = nan;
    const FlatState out = guard.Filter(s);
    ASSERT_TRUE(out.AllFinite());
    if (!poison) {
      EXPECT_EQ(out.p_W, s.p_W);
    } else {
      EXPECT_EQ(out.v_W, Eigen::Vector3d::Zero());  // a hover at the last finite reference
    }
  }
  EXPECT_GT(guard.rejected(), 200);
}

// Without new rounds the committed schedule comes to rest: the "committed stop" the node
// relies on, for a planner that has been flying straight.
TEST(SampleSchedule, CommittedScheduleEndsAtRestWhenPlanningStops) {
  ForwardArcPlanner planner;
  const TimeNs t = FlyStraight(planner, 24);
  ASSERT_GT(planner.Reference(t).v_W.norm(), 0.5) << "the planner should be flying";
  const std::vector<FlatState> path = SampleSchedule(planner, t, 20.0, 0.05);
  ASSERT_GE(path.size(), 2u);
  EXPECT_LT(path.back().v_W.norm(), 1e-3);
  EXPECT_LT(path.size(), 20.0 / 0.05) << "stops before the horizon";
  for (const FlatState& s : path) EXPECT_TRUE(s.AllFinite());
}

// The package's configuration files load, and build every planner the node can run.
TEST(NodeConfig, PackageConfigsLoadAndBuildPlanners) {
  for (const char* file : {"sim_test.yaml", "vehicle.yaml", "sim_d455.yaml"}) {
    const std::string path = std::string(ARCNAV_SOURCE_DIR) + "/ros/arcnav_ros/config/" + file;
    for (const char* planner : {"forward_arc", "rappids", "florence"}) {
      const NodeConfig c = LoadNodeConfig(path, planner);
      EXPECT_GT(c.controller_rate_hz, 0.0);
      EXPECT_GT(c.max_range_m, c.min_range_m);
      EXPECT_NO_THROW(c.watchdog.Validate());
      const auto p = BuildPlanner(c, NodeSpeed(c, 2.0), 1, true);
      ASSERT_TRUE(p) << file << " " << planner;
      EXPECT_EQ(p->name(), planner);
      EXPECT_GT(p->period_ns(), 0);
    }
  }
  const NodeConfig v = LoadNodeConfig(
      std::string(ARCNAV_SOURCE_DIR) + "/ros/arcnav_ros/config/vehicle.yaml", "forward_arc");
  EXPECT_NEAR(v.p_BC_m.x(), 0.10, 1e-12);
  EXPECT_NEAR(v.max_range_m, 8.0, 1e-12);
  EXPECT_NEAR(v.watchdog.depth_timeout_s, 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(v.watchdog.time_jump_tolerance_s, 0.05);
  EXPECT_DOUBLE_EQ(v.odometry.quaternion_norm_tolerance, 1e-3);
  EXPECT_DOUBLE_EQ(v.odometry.max_future_stamp_s, 0.05);
  // Unknown keys are errors naming the key, as everywhere in arcnav.
  const std::string bad = std::string(ARCNAV_TEST_TMPDIR) + "/bad.yaml";
  std::filesystem::create_directories(ARCNAV_TEST_TMPDIR);
  std::ofstream(bad) << "ros:\n  watchdog:\n    odometry_timeout: 0.1\n";
  try {
    LoadNodeConfig(bad, "forward_arc");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("odometry_timeout"), std::string::npos) << e.what();
  }
  std::ofstream(bad) << "ros:\n  odometry:\n    max_future_stamp_s: 5.0\n";
  try {
    LoadNodeConfig(bad, "forward_arc");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ros.odometry.max_future_stamp_s"), std::string::npos)
        << e.what();
  }
  // The speed is the node's ~speed_mps, or the config's when the parameter is not given; both
  // and different is an error naming both.
  const std::string fast = std::string(ARCNAV_TEST_TMPDIR) + "/fast.yaml";
  std::ofstream(fast) << "forward_arc:\n  library:\n    speed_mps: 4.0\n";
  const NodeConfig f = LoadNodeConfig(fast, "forward_arc");
  EXPECT_DOUBLE_EQ(NodeSpeed(f, std::nullopt), 4.0);
  EXPECT_DOUBLE_EQ(NodeSpeed(LoadNodeConfig("", "forward_arc"), std::nullopt), 3.0);
  EXPECT_NO_THROW(BuildPlanner(f, NodeSpeed(f, std::nullopt), 1, false));
  try {
    BuildPlanner(f, NodeSpeed(f, 2.0), 1, false);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("forward_arc.library.speed_mps (4.0) conflicts with "
                                         "~speed_mps (2)"),
              std::string::npos)
        << e.what();
  }
  // An unknown section is an error naming it.
  std::ofstream(bad) << "forwardarc: {}\n";
  try {
    LoadNodeConfig(bad, "forward_arc");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("forwardarc: unknown configuration section"),
              std::string::npos)
        << e.what();
  }
  // Extrinsics: the default mount looks along body x with the optical z axis.
  const Eigen::Isometry3d X_BC = CameraExtrinsics(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  EXPECT_LT((X_BC.linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(), 1e-12);
}

// The vehicle's configuration is the one safe on a D455: a pixel without a return is unknown,
// not free to range (dropouts, occlusion bands and near obstacles all read 0), and depth nearer
// than the D455's 0.4 m is dropped.
TEST(NodeConfig, VehicleConfigReadsNoReturnAsUnknown) {
  const std::string dir = std::string(ARCNAV_SOURCE_DIR) + "/ros/arcnav_ros/config/";
  const NodeConfig v = LoadNodeConfig(dir + "vehicle.yaml", "forward_arc");
  EXPECT_DOUBLE_EQ(v.min_range_m, 0.4);
  const YAML::Node resolved = ResolvedPlannerSection(v, NodeSpeed(v, 2.0), 1);
  EXPECT_EQ(resolved["history"]["no_return_policy"].as<std::string>(), "unknown");
  // The guidance map leaves out what stereo makes up: returns behind depth edges, far returns.
  EXPECT_EQ(resolved["guidance"]["edge_window_px"].as<int>(), 2);
  EXPECT_DOUBLE_EQ(resolved["guidance"]["max_depth_m"].as<double>(), 6.0);
  // And opens within 6 m what the depth history verifies free, with a ball grown with range.
  EXPECT_DOUBLE_EQ(resolved["guidance"]["clear_seen_free_m"].as<double>(), 6.0);
  EXPECT_DOUBLE_EQ(resolved["guidance"]["clear_margin_per_m"].as<double>(), 0.008);
  // An estimator's jump moves the history and the reference; no sideways slide out of view.
  EXPECT_DOUBLE_EQ(resolved["odometry_jump_m"].as<double>(), 0.05);
  EXPECT_DOUBLE_EQ(resolved["max_sideways_speed_mps"].as<double>(), 0.5);
  // Branches the D455 loses at a distance: the newer frames' returns count, and the speed
  // stops for a 3 cm one once seen.
  EXPECT_TRUE(resolved["history"]["newer_returns_count"].as<bool>());
  EXPECT_EQ(resolved["history"]["beyond_range_fill_px"].as<int>(), 24);
  EXPECT_DOUBLE_EQ(resolved["thin_obstacle"]["diameter_m"].as<double>(), 0.03);
  // The simulator's flight keeps the paper's default: the difference is the vehicle file's.
  const NodeConfig sim = LoadNodeConfig(dir + "sim_test.yaml", "forward_arc");
  EXPECT_EQ(ResolvedPlannerSection(sim, 3.0, 1)["history"]["no_return_policy"].as<std::string>(),
            "free_to_range");
  // The integration test's D455 flight: the vehicle's policy over sim_test.yaml's forest, with
  // realistic sensing (the node ignores the simulator's `sensing` section).
  const NodeConfig d455 = LoadNodeConfig(dir + "sim_d455.yaml", "forward_arc");
  const YAML::Node d455_resolved = ResolvedPlannerSection(d455, 3.0, 1);
  EXPECT_EQ(d455_resolved["history"]["no_return_policy"].as<std::string>(), "unknown");
  EXPECT_EQ(YAML::Dump(d455_resolved["guidance"]), YAML::Dump(resolved["guidance"]));
  for (const char* key : {"odometry_jump_m", "max_sideways_speed_mps"}) {
    EXPECT_EQ(d455_resolved[key].as<double>(), resolved[key].as<double>()) << key;
  }
  EXPECT_EQ(YAML::Dump(d455_resolved["thin_obstacle"]), YAML::Dump(resolved["thin_obstacle"]));
  EXPECT_TRUE(d455_resolved["history"]["newer_returns_count"].as<bool>());
  EXPECT_EQ(d455_resolved["history"]["beyond_range_fill_px"].as<int>(), 24);
  const YAML::Node d455_doc = YAML::LoadFile(dir + "sim_d455.yaml");
  EXPECT_EQ(YAML::Dump(d455_doc["scene"]),
            YAML::Dump(YAML::LoadFile(dir + "sim_test.yaml")["scene"]));
  EXPECT_EQ(d455_doc["sensing"]["mode"].as<std::string>(), "realistic");
}

// Markers come from the generic round view: any planner that keeps its candidates draws.
TEST(LibraryStrips, DrawTheLastRoundOfEveryPlanner) {
  for (const char* name : {"forward_arc", "florence"}) {
    NodeConfig c = LoadNodeConfig("", name);
    const auto planner = BuildPlanner(c, 3.0, 1, /*keep_details=*/true);
    planner->Reset(FlatState::Hover({0, 0, 1.5}, 0.0), 0);
    planner->SetGoal({30, 0, 1.5});
    DepthFrame f;
    f.depth_m.assign(static_cast<std::size_t>(f.intrinsics.width_px) * f.intrinsics.height_px,
                     0.0f);
    f.X_WC = CameraExtrinsics(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    f.X_WC.translation() = Eigen::Vector3d(0, 0, 1.5);
    planner->AddDepthFrame(f);
    ASSERT_EQ(planner->Plan(0).status, PlanStatus::kCommitted) << name;
    const std::vector<LibraryStrip> strips = LibraryStrips(*planner, 10);
    int chosen = 0;
    for (const LibraryStrip& s : strips) {
      chosen += s.kind == LibraryStrip::kChosen;
      EXPECT_EQ(s.points_W.size(), 11u);
    }
    EXPECT_EQ(chosen, 1) << name;
    EXPECT_GE(strips.size(), planner->last_round().candidates.size()) << name;
    // Without details, nothing to draw.
    const auto plain = BuildPlanner(c, 3.0, 1, /*keep_details=*/false);
    EXPECT_TRUE(LibraryStrips(*plain, 10).empty());
  }
}

}  // namespace
}  // namespace arcnav::ros_logic
