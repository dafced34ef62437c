#include "arcnav_ros/cores.h"

#include <cmath>
#include <sstream>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/planning/forward_arc_planner.h"
#include "arcnav/scene/depth_camera.h"
#include "arcnav/sim/flight.h"
#include "arcnav/sim/planner_factory.h"
#include "arcnav/vehicle/controller.h"
#include "arcnav/vehicle/quadrotor.h"

namespace arcnav::ros_logic {
namespace {

YAML::Node Section(const YAML::Node& doc, const std::string& key) {
  if (!doc.IsDefined() || doc.IsNull() || !doc.IsMap()) return YAML::Node();
  const YAML::Node& d = doc;
  const YAML::Node child = d[key];
  if (!child.IsDefined()) return YAML::Node();
  return YAML::Clone(child);
}

}  // namespace

NodeConfig LoadNodeConfig(const std::string& path, const std::string& planner) {
  const YAML::Node doc = path.empty() ? YAML::Node() : LoadYamlFile(path);
  ARCNAV_THROW_UNLESS(doc.IsNull() || doc.IsMap(), path << ": expected a map of sections");
  const auto camera = LoadOptions<DepthCameraOptions>(Section(doc, "camera"), "camera");
  const auto vehicle = LoadOptions<VehicleParams>(Section(doc, "vehicle"), "vehicle");
  NodeConfig c;
  c.p_BC_m = camera.p_BC_m;
  c.rpy_BM_rad = camera.rpy_BM_rad;
  c.min_range_m = camera.intrinsics.min_range_m;
  c.max_range_m = camera.intrinsics.max_range_m;
  c.controller_rate_hz = vehicle.controller.outer_rate_hz;
  c.watchdog =
      LoadOptions<WatchdogOptions>(Section(Section(doc, "ros"), "watchdog"), "ros.watchdog");
  c.planner_section = Section(doc, planner);
  return c;
}

Eigen::Isometry3d CameraExtrinsics(const Eigen::Vector3d& p_BC_m,
                                   const Eigen::Vector3d& rpy_BM_rad) {
  DepthCameraOptions o;
  o.p_BC_m = p_BC_m;
  o.rpy_BM_rad = rpy_BM_rad;
  return o.X_BC();
}

std::unique_ptr<Planner> BuildPlanner(const std::string& name, const YAML::Node& section,
                                      double speed_mps, std::uint64_t seed, bool keep_details) {
  YAML::Node s = section.IsDefined() && !section.IsNull() ? YAML::Clone(section)
                                                          : YAML::Node(YAML::NodeType::Map);
  if (name == "forward_arc" && keep_details) s["keep_round_details"] = true;
  return MakePlanner(name, s, speed_mps, seed);
}

std::vector<LibraryStrip> LibraryStrips(const Planner& planner, int samples) {
  std::vector<LibraryStrip> out;
  const auto* fa = dynamic_cast<const ForwardArcPlanner*>(&planner);
  if (fa == nullptr || samples < 1) return out;
  const ForwardArcRound& round = fa->last_round();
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
  for (std::size_t i = 0; i < round.primitives.size(); ++i) {
    const PrimitiveRecord& rec = round.primitives[i];
    if (!rec.primitive) continue;
    if (static_cast<int>(i) == round.chosen) {
      strip(*rec.primitive, LibraryStrip::kChosen);
      if (rec.stop) strip(*rec.stop, LibraryStrip::kChosenStop);
    } else {
      strip(*rec.primitive, rec.verdict == PrimitiveVerdict::kFeasible ? LibraryStrip::kFeasible
                                                                       : LibraryStrip::kInfeasible);
    }
  }
  return out;
}

struct SimCore::Impl {
  ResolvedFlight resolved;
  SceneInstance scene;
  StartGoalPair pair;
  double time_limit_s = 0.0;
  std::string description;
  std::unique_ptr<DepthCamera> camera;
  std::unique_ptr<Quadrotor> quad;
  std::unique_ptr<CascadedController> controller;
  TimeNs t = 0, tick_ns = 0, control_ns = 0;
};

SimCore::SimCore(const SimRequest& request) : impl_(std::make_unique<Impl>()) {
  FlightRequest fr;
  fr.scene = request.scene;
  fr.density_per_m2 = request.density_per_m2;
  fr.pair = request.pair;
  fr.seed = request.seed;
  fr.speed_mps = request.speed_mps;
  if (!request.config_path.empty()) {
    YAML::Node doc = LoadYamlFile(request.config_path);
    if (doc.IsMap() && doc["ros"]) doc.remove("ros");  // the node's section
    fr.config = doc;
  }
  Impl& m = *impl_;
  m.resolved = ResolveFlight(fr);
  m.scene = MakeScene(fr.scene, m.resolved.scene, fr.seed);
  ARCNAV_THROW_UNLESS(fr.pair >= 0 && fr.pair < static_cast<int>(m.scene.pairs.size()),
                      "pair: scene has " << m.scene.pairs.size() << " pairs, got " << fr.pair);
  m.pair = m.scene.pairs[fr.pair];
  const double distance = (m.pair.goal_W - m.pair.start_W).norm();
  m.time_limit_s = m.resolved.trial.TimeLimit_s(distance, fr.speed_mps);
  const QuadrotorParams& qp = m.resolved.vehicle.quadrotor;
  m.tick_ns = qp.physics_period_ns();
  m.control_ns = m.resolved.vehicle.outer_period_ns();
  ARCNAV_THROW_UNLESS(m.control_ns % m.tick_ns == 0,
                      "vehicle: controller period is not a multiple of the physics period");
  m.camera = std::make_unique<DepthCamera>(m.resolved.camera);
  m.quad = std::make_unique<Quadrotor>(
      qp, QuadrotorState::Hover(qp, m.pair.start_W, m.pair.start_yaw_rad));
  m.controller = std::make_unique<CascadedController>(qp, m.resolved.vehicle.controller);
  std::ostringstream s;
  s << fr.scene << " (density " << fr.density_per_m2 << ", seed " << fr.seed << ") pair " << fr.pair
    << ": (" << m.pair.start_W.x() << ", " << m.pair.start_W.y() << ") -> (" << m.pair.goal_W.x()
    << ", " << m.pair.goal_W.y() << "), " << distance << " m";
  m.description = s.str();
}

SimCore::~SimCore() = default;

TimeNs SimCore::t_ns() const { return impl_->t; }
TimeNs SimCore::control_period_ns() const { return impl_->control_ns; }
double SimCore::camera_rate_hz() const { return impl_->resolved.camera.rate_hz; }
double SimCore::time_limit_s() const { return impl_->time_limit_s; }
Eigen::Vector3d SimCore::start_W() const { return impl_->pair.start_W; }
double SimCore::start_yaw_rad() const { return impl_->pair.start_yaw_rad; }
Eigen::Vector3d SimCore::goal_W() const { return impl_->pair.goal_W; }
std::string SimCore::description() const { return impl_->description; }

Odometry SimCore::CurrentOdometry() const { return ToOdometry(impl_->quad->state(), impl_->t); }

DepthFrame SimCore::Render() const {
  const QuadrotorState& s = impl_->quad->state();
  return impl_->camera->Render(impl_->scene.scene, Eigen::Translation3d(s.p_WB) * s.q_WB, impl_->t);
}

std::string SimCore::Step(const FlatState& reference) {
  Impl& m = *impl_;
  m.controller->UpdateOuter(m.quad->state(), reference);
  const double dt_s = ToSeconds(m.tick_ns);
  for (TimeNs k = 0; k < m.control_ns / m.tick_ns; ++k) {
    m.quad->Step(dt_s, m.controller->RotorCommands(m.quad->state()));
    m.t += m.tick_ns;
    const QuadrotorState& after = m.quad->state();
    if (!after.AllFinite()) return "diverged";
    if (m.scene.scene.DistanceToSurface(after.p_WB) < m.resolved.trial.vehicle_radius_m) {
      return "collision";
    }
    if ((after.p_WB - m.pair.goal_W).norm() < m.resolved.trial.goal_tolerance_m) return "success";
  }
  return "";
}

}  // namespace arcnav::ros_logic
