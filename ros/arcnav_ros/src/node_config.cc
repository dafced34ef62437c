#include "arcnav_ros/node_config.h"

#include <set>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/perception/depth_camera_options.h"
#include "arcnav/planners/planner_factory.h"
#include "arcnav/vehicle/controller.h"

namespace arcnav::ros_logic {
namespace {

YAML::Node Section(const YAML::Node& doc, const std::string& key) {
  return YAML::Clone(SectionOf(doc, key));
}

PlannerInputs InputsOf(const NodeConfig& config, double speed_mps, std::uint64_t seed) {
  PlannerInputs in;
  in.speed_mps = speed_mps;
  in.speed_source = "~speed_mps";
  in.seed = seed;
  in.seed_source = "~seed";
  in.vehicle_radius_m = config.vehicle_radius_m;
  return in;
}

}  // namespace

NodeConfig LoadNodeConfig(const std::string& path, const std::string& planner) {
  CheckPlannerName(planner);
  const YAML::Node doc = path.empty() ? YAML::Node() : LoadYamlFile(path);
  const std::string what = path.empty() ? "configuration" : path;
  std::set<std::string> known{"camera", "vehicle", "ros", "trial", "scene", "sensing"};
  for (const auto& p : PlannerNames()) known.insert(p);
  CheckSections(doc, known, what);
  CheckSections(Section(doc, "ros"), {"watchdog", "odometry"}, what + ": ros");
  const auto camera = LoadOptions<DepthCameraOptions>(Section(doc, "camera"), "camera");
  const auto vehicle = LoadOptions<VehicleParams>(Section(doc, "vehicle"), "vehicle");
  NodeConfig c;
  c.p_BC_m = camera.p_BC_m;
  c.rpy_BM_rad = camera.rpy_BM_rad;
  c.min_range_m = camera.intrinsics.min_range_m;
  c.max_range_m = camera.intrinsics.max_range_m;
  c.controller_rate_hz = vehicle.controller.outer_rate_hz;
  c.vehicle_radius_m = vehicle.radius_m;
  c.watchdog =
      LoadOptions<WatchdogOptions>(Section(Section(doc, "ros"), "watchdog"), "ros.watchdog");
  c.odometry =
      LoadOptions<OdometryCheckOptions>(Section(Section(doc, "ros"), "odometry"), "ros.odometry");
  c.planner_section = Section(doc, planner);
  c.planner = planner;
  return c;
}

Eigen::Isometry3d CameraExtrinsics(const Eigen::Vector3d& p_BC_m,
                                   const Eigen::Vector3d& rpy_BM_rad) {
  DepthCameraOptions o;
  o.p_BC_m = p_BC_m;
  o.rpy_BM_rad = rpy_BM_rad;
  return o.X_BC();
}

double NodeSpeed(const NodeConfig& config, std::optional<double> speed_param) {
  if (speed_param) return *speed_param;
  if (auto v = ReadDottedKey<double>(config.planner_section, SpeedKey(config.planner))) return *v;
  return PlannerInputs().speed_mps;
}

std::unique_ptr<Planner> BuildPlanner(const NodeConfig& config, double speed_mps,
                                      std::uint64_t seed, bool keep_details) {
  std::unique_ptr<Planner> planner =
      MakePlanner(config.planner, config.planner_section, InputsOf(config, speed_mps, seed));
  planner->KeepRoundDetails(keep_details);
  return planner;
}

YAML::Node ResolvedPlannerSection(const NodeConfig& config, double speed_mps, std::uint64_t seed) {
  return ResolvePlannerSection(config.planner, config.planner_section,
                               InputsOf(config, speed_mps, seed));
}

std::vector<LibraryStrip> LibraryStrips(const Planner& planner, int samples) {
  std::vector<LibraryStrip> out;
  if (samples < 1) return out;
  const RoundView& round = planner.last_round();
  const auto strip = [&](const Trajectory& traj, LibraryStrip::Kind kind) {
    LibraryStrip s;
    s.kind = kind;
    const double T = traj.duration_s();
    for (int k = 0; k <= samples; ++k) {
      const Eigen::Vector3d p = traj.Evaluate(T * k / samples).p_W;
      if (p.allFinite()) s.points_W.push_back(p);
    }
    if (s.points_W.size() >= 2) out.push_back(std::move(s));
  };
  for (std::size_t i = 0; i < round.candidates.size(); ++i) {
    const CandidateView& c = round.candidates[i];
    if (!c.trajectory) continue;
    if (static_cast<int>(i) == round.chosen) {
      strip(*c.trajectory, LibraryStrip::kChosen);
      if (c.stop) strip(*c.stop, LibraryStrip::kChosenStop);
    } else {
      strip(*c.trajectory, c.verdict == CandidateVerdict::kFeasible ? LibraryStrip::kFeasible
                                                                    : LibraryStrip::kInfeasible);
    }
  }
  return out;
}

}  // namespace arcnav::ros_logic
