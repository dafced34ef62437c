#include "arcnav/primitives/schedule.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {
namespace {

double Mismatch(const Eigen::Vector3d& x, const Eigen::Vector3d& y) {
  return (x - y).cwiseAbs().cwiseQuotient((y.cwiseAbs().array() + 1.0).matrix()).maxCoeff();
}
double Mismatch(double x, double y) { return std::abs(x - y) / (1.0 + std::abs(y)); }

const char* WorstQuantity(const FlatState& x, const FlatState& y) {
  const std::pair<const char*, double> items[] = {
      {"position", Mismatch(x.p_W, y.p_W)},       {"velocity", Mismatch(x.v_W, y.v_W)},
      {"acceleration", Mismatch(x.a_W, y.a_W)},   {"jerk", Mismatch(x.j_W, y.j_W)},
      {"snap", Mismatch(x.s_W, y.s_W)},           {"yaw_rate", Mismatch(x.yaw_rate, y.yaw_rate)},
      {"yaw_acc", Mismatch(x.yaw_acc, y.yaw_acc)}};
  const auto* worst =
      std::max_element(std::begin(items), std::end(items),
                       [](const auto& a, const auto& b) { return a.second < b.second; });
  return worst->first;
}

}  // namespace

const char* ToString(SegmentKind kind) {
  switch (kind) {
    case SegmentKind::kHover:
      return "hover";
    case SegmentKind::kPrimitive:
      return "primitive";
    case SegmentKind::kStop:
      return "stop";
  }
  return "unknown";
}

double FlatStateMismatch(const FlatState& x, const FlatState& y) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  const double dyaw = std::remainder(x.yaw - y.yaw, kTwoPi);
  return std::max({Mismatch(x.p_W, y.p_W), Mismatch(x.v_W, y.v_W), Mismatch(x.a_W, y.a_W),
                   Mismatch(x.j_W, y.j_W), Mismatch(x.s_W, y.s_W), std::abs(dyaw),
                   Mismatch(x.yaw_rate, y.yaw_rate), Mismatch(x.yaw_acc, y.yaw_acc)});
}

void ScheduleOptions::Validate(const std::string& path) const {
  CheckNonNegative(path + ".retention_s", retention_s);
  CheckPositive(path + ".seam_tolerance", seam_tolerance);
}

Schedule::Schedule(const ScheduleOptions& options) : options_(options) {
  options_.Validate();
  Reset(FlatState{}, 0.0);
}

void Schedule::Reset(const FlatState& hover, double t0_s) {
  ARCNAV_THROW_UNLESS(hover.p_W.allFinite() && std::isfinite(hover.yaw),
                      "Schedule::Reset: hover position and yaw must be finite");
  ARCNAV_THROW_UNLESS(std::isfinite(t0_s), "Schedule::Reset: t0_s must be finite");
  segments_.clear();
  segments_.push_back({t0_s, SegmentKind::kHover, std::make_shared<HoverTrajectory>(hover)});
  reset_time_s_ = t0_s;
  last_commit_s_ = t0_s;
  commit_count_ = 0;
}

void Schedule::Commit(double t_k_s, double t_p_s, std::shared_ptr<const Trajectory> primitive,
                      std::shared_ptr<const Trajectory> stop) {
  ARCNAV_THROW_UNLESS(std::isfinite(t_k_s), "Schedule::Commit: t_k_s must be finite");
  ARCNAV_THROW_UNLESS(t_k_s >= last_commit_s_,
                      "Schedule::Commit: t_k_s = " << t_k_s << " is before the previous commit "
                                                   << "or reset at " << last_commit_s_);
  ARCNAV_THROW_UNLESS(std::isfinite(t_p_s) && t_p_s > 0.0,
                      "Schedule::Commit: t_p_s must be > 0, got " << t_p_s);
  ARCNAV_THROW_UNLESS(primitive != nullptr && stop != nullptr,
                      "Schedule::Commit: primitive and stop must not be null");
  ARCNAV_THROW_UNLESS(primitive->duration_s() >= t_p_s,
                      "Schedule::Commit: primitive duration "
                          << primitive->duration_s() << " s is shorter than t_p_s " << t_p_s);
  const double t_primitive = t_k_s + t_p_s;
  const double t_stop = t_primitive + t_p_s;
  if (options_.check_seams) {
    const FlatState expected = Evaluate(t_primitive);
    const FlatState got = primitive->Evaluate(0.0);
    ARCNAV_THROW_UNLESS(FlatStateMismatch(got, expected) <= options_.seam_tolerance,
                        "Schedule::Commit: the primitive does not start at the schedule's "
                        "state at t_k + t_p (worst: "
                            << WorstQuantity(got, expected) << ", mismatch "
                            << FlatStateMismatch(got, expected) << ")");
    const FlatState branch = primitive->Evaluate(t_p_s);
    const FlatState stop_start = stop->Evaluate(0.0);
    ARCNAV_THROW_UNLESS(FlatStateMismatch(stop_start, branch) <= options_.seam_tolerance,
                        "Schedule::Commit: the stop does not start at primitive(t_p) (worst: "
                            << WorstQuantity(stop_start, branch) << ", mismatch "
                            << FlatStateMismatch(stop_start, branch) << ")");
  }
  // Keep the old schedule on [.., t_k + t_p): drop segments starting at or after it. The
  // first segment (the hover, or the oldest kept) is never dropped entirely.
  while (segments_.size() > 1 && segments_.back().t_start_s >= t_primitive) segments_.pop_back();
  if (segments_.back().t_start_s >= t_primitive) segments_.back().t_start_s = t_primitive;
  segments_.push_back({t_primitive, SegmentKind::kPrimitive, std::move(primitive)});
  segments_.push_back({t_stop, SegmentKind::kStop, std::move(stop)});
  last_commit_s_ = t_k_s;
  ++commit_count_;
  PruneBefore(t_k_s - options_.retention_s);
}

FlatState Schedule::Evaluate(double t_s) const {
  // First segment starting after t_s; the one before it covers t_s.
  auto it = std::upper_bound(segments_.begin(), segments_.end(), t_s,
                             [](double t, const ScheduleSegment& s) { return t < s.t_start_s; });
  if (it != segments_.begin()) --it;
  return it->trajectory->Evaluate(t_s - it->t_start_s);
}

double Schedule::end_time_s() const {
  const ScheduleSegment& last = segments_.back();
  return last.t_start_s + last.trajectory->duration_s();
}

bool Schedule::EndsAtRest(double tolerance) const {
  const ScheduleSegment& last = segments_.back();
  const FlatState end = last.trajectory->Evaluate(last.trajectory->duration_s());
  return end.v_W.norm() <= tolerance && end.a_W.norm() <= tolerance &&
         end.j_W.norm() <= tolerance && end.s_W.norm() <= tolerance &&
         std::abs(end.yaw_rate) <= tolerance && std::abs(end.yaw_acc) <= tolerance;
}

void Schedule::Translate(const Eigen::Vector3d& delta_W) {
  ARCNAV_THROW_UNLESS(delta_W.allFinite(), "Schedule::Translate: the offset must be finite");
  for (ScheduleSegment& s : segments_) {
    s.trajectory = std::make_shared<TranslatedTrajectory>(std::move(s.trajectory), delta_W);
  }
}

void Schedule::PruneBefore(double t_s) {
  while (segments_.size() > 1 && segments_[1].t_start_s <= t_s) segments_.pop_front();
}

}  // namespace arcnav
