#include "arcnav/primitives/library.h"

#include <algorithm>
#include <cmath>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {
namespace {
// Refuse sample counts that could only come from absurd inputs (memory bound).
constexpr double kMaxSamplesPerCall = 1e7;
}  // namespace

void LibraryOptions::Validate(const std::string& path) const {
  CheckPositive(path + ".speed_mps", speed_mps);
  CheckOddPositive(path + ".omega_count", omega_count);
  CheckPositive(path + ".max_lateral_accel_mps2", max_lateral_accel_mps2);
  CheckPositive(path + ".max_yaw_rate_radps", max_yaw_rate_radps);
  if (vz_values_mps.empty()) throw InputError(path + ".vz_values_mps: must not be empty");
  for (std::size_t i = 0; i < vz_values_mps.size(); ++i) {
    CheckFinite(path + ".vz_values_mps[" + std::to_string(i) + "]", vz_values_mps[i]);
  }
  CheckPositive(path + ".duration_s", duration_s);
  CheckPositive(path + ".yaw_ramp_s", yaw_ramp_s);
  CheckPositive(path + ".sample_spacing_m", sample_spacing_m);
  stop.Validate(path + ".stop");
}

double LibraryOptions::MaxYawRate_radps() const {
  return std::min(max_yaw_rate_radps, max_lateral_accel_mps2 / speed_mps);
}

std::vector<ArcCommand> LibraryCommands(const LibraryOptions& options) {
  options.Validate();
  const double omega_max = options.MaxYawRate_radps();
  const int half = options.omega_count / 2;
  std::vector<ArcCommand> commands;
  commands.reserve(options.vz_values_mps.size() * options.omega_count);
  for (double vz : options.vz_values_mps) {
    for (int i = 0; i < options.omega_count; ++i) {
      // Exactly 0 at the centre, exactly ±ω_max at the ends.
      const double omega = half == 0 ? 0.0 : omega_max * static_cast<double>(i - half) / half;
      commands.push_back({options.speed_mps, vz, omega});
    }
  }
  return commands;
}

void BuildLibrary(const FlatState& start, const LibraryOptions& options,
                  std::vector<LibraryPrimitive>* out) {
  ARCNAV_THROW_UNLESS(out != nullptr, "BuildLibrary: out must not be null");
  ARCNAV_THROW_UNLESS(start.AllFinite(), "BuildLibrary: start state must be finite");
  const std::vector<ArcCommand> commands = LibraryCommands(options);
  out->clear();
  out->reserve(commands.size());
  for (std::size_t i = 0; i < commands.size(); ++i) {
    const int vz_index = static_cast<int>(i) / options.omega_count;
    const int omega_index = static_cast<int>(i) % options.omega_count;
    out->push_back(LibraryPrimitive{
        commands[i], vz_index, omega_index,
        ForwardArcPrimitive(start, commands[i], options.duration_s, options.yaw_ramp_s)});
  }
}

std::vector<LibraryPrimitive> BuildLibrary(const FlatState& start, const LibraryOptions& options) {
  std::vector<LibraryPrimitive> out;
  BuildLibrary(start, options, &out);
  return out;
}

SampleTimes::SampleTimes(double t0_s, double t1_s, double speed_bound_mps, double spacing_m)
    : t0_s(t0_s), t1_s(t1_s) {
  ARCNAV_THROW_UNLESS(
      std::isfinite(t0_s) && std::isfinite(t1_s) && t0_s <= t1_s,
      "sample times: need finite t0_s <= t1_s, got [" << t0_s << ", " << t1_s << "]");
  ARCNAV_THROW_UNLESS(std::isfinite(spacing_m) && spacing_m > 0.0,
                      "sample times: spacing_m must be > 0, got " << spacing_m);
  ARCNAV_THROW_UNLESS(std::isfinite(speed_bound_mps) && speed_bound_mps >= 0.0,
                      "sample times: speed_bound_mps must be >= 0, got " << speed_bound_mps);
  const double intervals_real = std::ceil((t1_s - t0_s) * speed_bound_mps / spacing_m);
  ARCNAV_THROW_UNLESS(intervals_real <= kMaxSamplesPerCall,
                      "sample times: " << intervals_real << " samples requested");
  intervals = std::max(1, static_cast<int>(intervals_real));
  dt_s = (t1_s - t0_s) / intervals;
}

void AppendSamplePositions(const Trajectory& trajectory, double t0_s, double t1_s,
                           double speed_bound_mps, double spacing_m,
                           std::vector<Eigen::Vector3d>* p_W) {
  ARCNAV_THROW_UNLESS(p_W != nullptr, "AppendSamplePositions: p_W must not be null");
  const SampleTimes times(t0_s, t1_s, speed_bound_mps, spacing_m);
  const auto* arc = dynamic_cast<const ForwardArcPrimitive*>(&trajectory);
  p_W->reserve(p_W->size() + times.count());
  for (int i = 0; i < times.count(); ++i) {
    const double t = times[i];
    p_W->push_back(arc != nullptr ? arc->Position(t) : trajectory.Evaluate(t).p_W);
  }
}

void SamplePositions(const ForwardArcPrimitive& primitive, double spacing_m,
                     std::vector<Eigen::Vector3d>* p_W) {
  ARCNAV_THROW_UNLESS(p_W != nullptr, "SamplePositions: p_W must not be null");
  p_W->clear();
  AppendSamplePositions(primitive, 0.0, primitive.duration_s(), primitive.SpeedBound_mps(),
                        spacing_m, p_W);
}

std::vector<Eigen::Vector3d> SamplePositions(const ForwardArcPrimitive& primitive,
                                             double spacing_m) {
  std::vector<Eigen::Vector3d> p_W;
  SamplePositions(primitive, spacing_m, &p_W);
  return p_W;
}

}  // namespace arcnav
