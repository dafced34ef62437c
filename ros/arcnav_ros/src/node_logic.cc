#include "arcnav_ros/node_logic.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <sstream>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav::ros_logic {

const char* ToString(NodeStatus status) {
  switch (status) {
    case NodeStatus::kOk:
      return "ok";
    case NodeStatus::kWaitingOdometry:
      return "waiting_for_odometry";
    case NodeStatus::kWaitingGoal:
      return "waiting_for_goal";
    case NodeStatus::kWaitingDepth:
      return "waiting_for_depth";
    case NodeStatus::kStaleOdometry:
      return "stale_odometry";
    case NodeStatus::kStaleDepth:
      return "stale_depth";
    case NodeStatus::kTimeJump:
      return "time_jump";
    case NodeStatus::kBadInput:
      return "bad_input";
    case NodeStatus::kPlannerError:
      return "planner_error";
  }
  return "unknown";
}

namespace {

template <typename T>
T ReadPixel(const std::uint8_t* p, bool swap) {
  std::uint8_t bytes[sizeof(T)];
  std::memcpy(bytes, p, sizeof(T));
  if (swap) std::reverse(bytes, bytes + sizeof(T));
  T value;
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

bool Finite(double x) { return std::isfinite(x); }

}  // namespace

ConvertedFrame ConvertDepthImage(const ImageView& image, const CameraInfoView& info,
                                 double min_range_m, double max_range_m,
                                 const Eigen::Isometry3d& X_WC, TimeNs stamp_ns) {
  ConvertedFrame out;
  const auto fail = [&](const std::string& why) {
    out.error = why;
    return out;
  };
  std::size_t pixel_bytes = 0;
  bool millimetres = false;
  if (image.encoding == "16UC1" || image.encoding == "mono16") {
    pixel_bytes = 2;
    millimetres = true;
  } else if (image.encoding == "32FC1") {
    pixel_bytes = 4;
  } else {
    return fail("unsupported depth encoding '" + image.encoding +
                "' (expected 16UC1 [mm], mono16 [mm] or 32FC1 [m])");
  }
  if (image.width <= 0 || image.height <= 0) {
    return fail("empty depth image " + std::to_string(image.width) + "x" +
                std::to_string(image.height));
  }
  if (image.width != info.width || image.height != info.height) {
    std::ostringstream s;
    s << "depth image " << image.width << "x" << image.height << " does not match camera_info "
      << info.width << "x" << info.height;
    return fail(s.str());
  }
  const std::size_t row_bytes = static_cast<std::size_t>(image.width) * pixel_bytes;
  if (image.step_bytes < row_bytes) {
    return fail("depth image step " + std::to_string(image.step_bytes) + " < width * " +
                std::to_string(pixel_bytes) + " = " + std::to_string(row_bytes));
  }
  const std::size_t need = static_cast<std::size_t>(image.step_bytes) * image.height;
  if (image.data == nullptr || image.data_bytes < need) {
    return fail("depth image holds " + std::to_string(image.data_bytes) + " bytes, needs " +
                std::to_string(need));
  }
  const double fx = info.K[0], fy = info.K[4], cx = info.K[2], cy = info.K[5];
  if (!(Finite(fx) && Finite(fy) && fx > 0 && fy > 0 && Finite(cx) && Finite(cy))) {
    return fail("camera_info K has no valid focal lengths / principal point");
  }
  if (!(Finite(min_range_m) && Finite(max_range_m) && min_range_m >= 0 &&
        max_range_m > min_range_m)) {
    return fail("bad depth range");
  }
  CameraIntrinsics intrinsics;
  intrinsics.width_px = image.width;
  intrinsics.height_px = image.height;
  intrinsics.fx_px = fx;
  intrinsics.fy_px = fy;
  intrinsics.cx_px = cx;
  intrinsics.cy_px = cy;
  intrinsics.min_range_m = min_range_m;
  intrinsics.max_range_m = max_range_m;
  const bool host_big = std::endian::native == std::endian::big;
  const bool swap = image.is_bigendian != host_big;
  try {
    ValidatePose(X_WC, "camera pose X_WC");
    const std::size_t n = static_cast<std::size_t>(image.width) * image.height;
    DepthFrame frame;
    if (millimetres) {
      std::vector<std::uint16_t> mm(n);
      for (int v = 0; v < image.height; ++v) {
        const std::uint8_t* row = image.data + static_cast<std::size_t>(v) * image.step_bytes;
        for (int u = 0; u < image.width; ++u) {
          mm[static_cast<std::size_t>(v) * image.width + u] =
              ReadPixel<std::uint16_t>(row + 2 * u, swap);
        }
      }
      frame = DepthFrame::FromMillimetres(mm, intrinsics, X_WC, stamp_ns);
    } else {
      std::vector<float> m(n);
      for (int v = 0; v < image.height; ++v) {
        const std::uint8_t* row = image.data + static_cast<std::size_t>(v) * image.step_bytes;
        for (int u = 0; u < image.width; ++u) {
          m[static_cast<std::size_t>(v) * image.width + u] = ReadPixel<float>(row + 4 * u, swap);
        }
      }
      frame = DepthFrame::FromMetres(m, intrinsics, X_WC, stamp_ns);
    }
    frame.Validate();
    out.frame = std::move(frame);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  return out;
}

void WatchdogOptions::Validate(const std::string& path) const {
  CheckPositive(path + ".odometry_timeout_s", odometry_timeout_s);
  CheckPositive(path + ".depth_timeout_s", depth_timeout_s);
  CheckNonNegative(path + ".bad_input_hold_s", bad_input_hold_s);
  CheckNonNegative(path + ".time_jump_hold_s", time_jump_hold_s);
  CheckPositive(path + ".time_jump_tolerance_s", time_jump_tolerance_s);
}

Watchdog::Watchdog(const WatchdogOptions& options) : options_(options) { options_.Validate(); }

NodeStatus Watchdog::Check(TimeNs now_ns) const {
  if (!last_odometry_ns_) return NodeStatus::kWaitingOdometry;
  if (now_ns < time_jump_until_ns_) return NodeStatus::kTimeJump;
  if (now_ns - *last_odometry_ns_ > FromSeconds(options_.odometry_timeout_s)) {
    return NodeStatus::kStaleOdometry;
  }
  if (now_ns < planner_error_until_ns_) return NodeStatus::kPlannerError;
  if (now_ns < bad_input_until_ns_) return NodeStatus::kBadInput;
  if (!have_goal_) return NodeStatus::kWaitingGoal;
  if (!last_depth_ns_) return NodeStatus::kWaitingDepth;
  if (now_ns - *last_depth_ns_ > FromSeconds(options_.depth_timeout_s)) {
    return NodeStatus::kStaleDepth;
  }
  return NodeStatus::kOk;
}

MonotonicClock::MonotonicClock(double nominal_step_s, double max_forward_step_s,
                               double jump_tolerance_s)
    : nominal_ns_(FromSeconds(nominal_step_s)),
      max_forward_ns_(FromSeconds(max_forward_step_s)),
      tolerance_ns_(FromSeconds(jump_tolerance_s)) {
  ARCNAV_THROW_UNLESS(nominal_ns_ > 0 && max_forward_ns_ >= nominal_ns_ && tolerance_ns_ > 0,
                      "clock: need 0 < nominal step <= max forward step and a positive tolerance");
}

MonotonicClock::Tick MonotonicClock::Advance(TimeNs ros_ns, std::optional<TimeNs> steady_ns) {
  Tick tick;
  const std::optional<TimeNs> last_steady = last_steady_ns_;
  last_steady_ns_ = steady_ns;
  if (!last_ros_ns_) {
    last_ros_ns_ = ros_ns;
    offset_ns_ = 0;
    last_planner_ns_ = ros_ns;
    tick.planner_ns = ros_ns;
    return tick;
  }
  const TimeNs step = ros_ns - *last_ros_ns_;
  bool jumped = step < 0 || step > max_forward_ns_;
  if (steady_ns && last_steady) {
    const TimeNs steady_step = *steady_ns - *last_steady;
    tick.steady_step_s = ToSeconds(steady_step);
    jumped = jumped || std::abs(step - steady_step) > tolerance_ns_;
  } else {
    jumped = jumped || step > nominal_ns_ + tolerance_ns_;
  }
  if (jumped) {
    tick.jumped = true;
    tick.jump_s = ToSeconds(step);
    // Continue the planner clock by one nominal step from where it was.
    offset_ns_ = (last_planner_ns_ + nominal_ns_) - ros_ns;
  }
  last_ros_ns_ = ros_ns;
  last_planner_ns_ = ros_ns + offset_ns_;
  tick.planner_ns = last_planner_ns_;
  return tick;
}

void OdometryCheckOptions::Validate(const std::string& path) const {
  CheckInRange(path + ".quaternion_norm_tolerance", quaternion_norm_tolerance, 1e-12, 0.1);
  CheckInRange(path + ".max_future_stamp_s", max_future_stamp_s, 0.0, 1.0);
  ARCNAV_THROW_UNLESS(!world_frame.empty(), "~world_frame: must not be empty");
  ARCNAV_THROW_UNLESS(!child_frame.empty(), "~odometry_child_frame: must not be empty");
  ARCNAV_THROW_UNLESS(!(velocity_in_body && child_frame == world_frame),
                      "~odometry_child_frame '"
                          << child_frame << "' is the world frame, so the twist is in the world "
                          << "frame (REP-105): set ~velocity_in_body:=false");
}

const char* ToString(OdometryFault fault) {
  switch (fault) {
    case OdometryFault::kNone:
      return "none";
    case OdometryFault::kWrongFrame:
      return "wrong_frame";
    case OdometryFault::kWrongChildFrame:
      return "wrong_child_frame";
    case OdometryFault::kNonFinite:
      return "non_finite";
    case OdometryFault::kQuaternionNorm:
      return "quaternion_norm";
    case OdometryFault::kFutureStamp:
      return "future_stamp";
    case OdometryFault::kStampBackwards:
      return "stamp_backwards";
  }
  return "unknown";
}

namespace {

std::string Format(const Eigen::Vector3d& x) {
  std::ostringstream s;
  s << "(" << x.x() << ", " << x.y() << ", " << x.z() << ")";
  return s.str();
}

}  // namespace

CheckedOdometry CheckOdometry(const OdometryView& m, const OdometryCheckOptions& o, TimeNs now_ns,
                              const Odometry* newest) {
  CheckedOdometry out;
  const auto fail = [&](OdometryFault fault, const std::string& why) {
    out.fault = fault;
    out.error = why;
    return out;
  };
  if (m.frame_id != o.world_frame) {
    return fail(OdometryFault::kWrongFrame, "header.frame_id '" + m.frame_id +
                                                "' is not the world frame '" + o.world_frame +
                                                "' (~world_frame)");
  }
  if (m.child_frame_id != o.child_frame) {
    return fail(OdometryFault::kWrongChildFrame, "child_frame_id '" + m.child_frame_id +
                                                     "' is not the body frame '" + o.child_frame +
                                                     "' (~odometry_child_frame)");
  }
  const Eigen::Vector4d q = m.q_WB.coeffs();
  if (!m.p_WB.allFinite()) {
    return fail(OdometryFault::kNonFinite, "position " + Format(m.p_WB) + " is not finite");
  }
  if (!q.allFinite()) {
    std::ostringstream s;
    s << "orientation (w " << m.q_WB.w() << ", x " << m.q_WB.x() << ", y " << m.q_WB.y() << ", z "
      << m.q_WB.z() << ") is not finite";
    return fail(OdometryFault::kNonFinite, s.str());
  }
  if (!m.v.allFinite()) {
    return fail(OdometryFault::kNonFinite, "linear velocity " + Format(m.v) + " is not finite");
  }
  if (!m.w_B.allFinite()) {
    return fail(OdometryFault::kNonFinite, "angular velocity " + Format(m.w_B) + " is not finite");
  }
  const double norm = q.norm();
  if (std::abs(norm - 1.0) > o.quaternion_norm_tolerance) {
    std::ostringstream s;
    s << "orientation quaternion has norm " << norm << ", |norm - 1| > "
      << o.quaternion_norm_tolerance << " (ros.odometry.quaternion_norm_tolerance)";
    return fail(OdometryFault::kQuaternionNorm, s.str());
  }
  if (m.stamp_ns - now_ns > FromSeconds(o.max_future_stamp_s)) {
    std::ostringstream s;
    s << "stamp " << ToSeconds(m.stamp_ns - now_ns) << " s ahead of the node's clock (limit "
      << o.max_future_stamp_s << " s, ros.odometry.max_future_stamp_s)";
    return fail(OdometryFault::kFutureStamp, s.str());
  }
  if (newest && m.stamp_ns < newest->stamp_ns) {
    std::ostringstream s;
    s << "stamp " << ToSeconds(newest->stamp_ns - m.stamp_ns)
      << " s before the newest accepted odometry";
    return fail(OdometryFault::kStampBackwards, s.str());
  }
  Odometry a;
  a.stamp_ns = m.stamp_ns;
  a.p_WB = m.p_WB;
  a.q_WB = m.q_WB.normalized();
  a.v_WB = o.velocity_in_body ? Eigen::Vector3d(a.q_WB * m.v) : m.v;
  a.w_B = m.w_B;
  out.odometry = a;
  return out;
}

bool LogThrottle::Allow(const std::string& kind, TimeNs now_ns, int* suppressed) {
  auto it =
      std::find_if(kinds_.begin(), kinds_.end(), [&](const auto& k) { return k.first == kind; });
  if (it == kinds_.end()) {
    kinds_.push_back({kind, Entry{now_ns, 0}});
    if (suppressed) *suppressed = 0;
    return true;
  }
  Entry& e = it->second;
  if (now_ns - e.last_ns < period_ns_) {
    ++e.suppressed;
    return false;
  }
  if (suppressed) *suppressed = e.suppressed;
  e.last_ns = now_ns;
  e.suppressed = 0;
  return true;
}

bool OdometryBuffer::Add(const Odometry& odometry) {
  if (!samples_.empty() && odometry.stamp_ns < samples_.back().stamp_ns) return false;
  samples_.push_back(odometry);
  while (samples_.size() > 2 && samples_.back().stamp_ns - samples_.front().stamp_ns > span_ns_) {
    samples_.pop_front();
  }
  return true;
}

std::optional<Eigen::Isometry3d> OdometryBuffer::PoseAt(TimeNs t_ns) const {
  if (samples_.empty()) return std::nullopt;
  const auto pose = [](const Odometry& o) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = o.q_WB.normalized().toRotationMatrix();
    X.translation() = o.p_WB;
    return X;
  };
  if (t_ns <= samples_.front().stamp_ns) {
    if (samples_.front().stamp_ns - t_ns > max_extrapolation_ns_) return std::nullopt;
    return pose(samples_.front());
  }
  if (t_ns >= samples_.back().stamp_ns) {
    if (t_ns - samples_.back().stamp_ns > max_extrapolation_ns_) return std::nullopt;
    return pose(samples_.back());
  }
  const auto it = std::lower_bound(samples_.begin(), samples_.end(), t_ns,
                                   [](const Odometry& o, TimeNs t) { return o.stamp_ns < t; });
  const Odometry& b = *it;
  const Odometry& a = *(it - 1);
  const double span = static_cast<double>(b.stamp_ns - a.stamp_ns);
  const double s = span > 0 ? static_cast<double>(t_ns - a.stamp_ns) / span : 1.0;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = a.q_WB.normalized().slerp(s, b.q_WB.normalized()).toRotationMatrix();
  X.translation() = (1.0 - s) * a.p_WB + s * b.p_WB;
  return X;
}

FlatState ReferenceGuard::Filter(const FlatState& reference) {
  if (reference.AllFinite()) {
    last_ = reference;
    return reference;
  }
  ++rejected_;
  if (last_) return FlatState::Hover(last_->p_W, last_->yaw);
  // Nothing finite ever seen: a hover at the finite parts (zero where not finite).
  Eigen::Vector3d p = reference.p_W;
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(p[i])) p[i] = 0.0;
  }
  return FlatState::Hover(p, std::isfinite(reference.yaw) ? reference.yaw : 0.0);
}

double YawOf(const Eigen::Quaterniond& q_WB) {
  const Eigen::Matrix3d R = q_WB.normalized().toRotationMatrix();
  return std::atan2(R(1, 0), R(0, 0));
}

std::vector<FlatState> SampleSchedule(const Planner& planner, TimeNs t0_ns, double horizon_s,
                                      double step_s) {
  std::vector<FlatState> out;
  if (!(step_s > 0) || !(horizon_s > 0)) return out;
  const int n = static_cast<int>(std::ceil(horizon_s / step_s));
  for (int k = 0; k <= n; ++k) {
    const FlatState s = planner.Reference(t0_ns + FromSeconds(k * step_s));
    if (!s.AllFinite()) continue;
    out.push_back(s);
    if (k > 0 && s.v_W.norm() < 1e-3 && s.a_W.norm() < 1e-3 && std::abs(s.yaw_rate) < 1e-3) break;
  }
  return out;
}

}  // namespace arcnav::ros_logic
