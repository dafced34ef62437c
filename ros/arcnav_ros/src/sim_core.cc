#include "arcnav_ros/sim_core.h"

#include <cstdio>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/sim/flight.h"
#include "arcnav/sim/simulator.h"

namespace arcnav::ros_logic {

struct SimCore::Impl {
  std::unique_ptr<PreparedFlight> flight;
  std::unique_ptr<Simulator> sim;
};

SimCore::SimCore(FlightRequest fr, const std::string& config_path, bool density_given,
                 bool sensing_given)
    : impl_(std::make_unique<Impl>()) {
  if (!config_path.empty()) {
    YAML::Node doc = LoadYamlFile(config_path);
    if (doc.IsMap() && doc["ros"]) doc.remove("ros");  // the node's section
    fr.config = doc;
  }
  // The speed is the node's (~speed_mps there); here only the time limit uses it.
  fr = AdoptConfiguredValues(fr, /*speed_given=*/true, density_given, sensing_given);
  impl_->flight = PrepareFlight(fr);
  impl_->sim = std::make_unique<Simulator>(impl_->flight->setup);
}

SimCore::~SimCore() = default;

TimeNs SimCore::t_ns() const { return impl_->sim->t_ns(); }
TimeNs SimCore::control_period_ns() const { return impl_->sim->control_period_ns(); }
double SimCore::time_limit_s() const { return impl_->sim->time_limit_s(); }
Eigen::Vector3d SimCore::start_W() const { return impl_->flight->pair.start_W; }
double SimCore::start_yaw_rad() const { return impl_->flight->pair.start_yaw_rad; }
Eigen::Vector3d SimCore::goal_W() const { return impl_->flight->pair.goal_W; }
std::string SimCore::description() const { return impl_->flight->description; }
bool SimCore::FrameDue() const { return impl_->sim->FrameDue(); }
DepthFrame SimCore::RenderFrame() { return impl_->sim->RenderFrame(); }
bool SimCore::ControlDue() const { return impl_->sim->ControlDue(); }
Odometry SimCore::CurrentOdometry() const { return impl_->sim->CurrentOdometry(); }
Odometry SimCore::TrueOdometry() const { return impl_->sim->TrueOdometry(); }
void SimCore::Step(const FlatState& reference) { impl_->sim->Step(reference); }

std::string SimCore::outcome() const {
  const auto& o = impl_->sim->outcome();
  return o ? ToString(*o) : "";
}

std::string SimCore::Summary() const {
  const SimulatorResult r = impl_->sim->Result();
  const TrialMetrics& m = r.metrics;
  char line[256];
  std::snprintf(line, sizeof(line),
                "%s in %.2f s, path %.1f m, mean %.2f m/s, max %.2f m/s, clearance %.2f m%s%s",
                ToString(m.outcome), m.flight_time_s, m.path_length_m, m.mean_speed_mps,
                m.max_speed_mps, m.min_clearance_m, r.failure_mode.empty() ? "" : ", ",
                r.failure_mode.c_str());
  return line;
}

}  // namespace arcnav::ros_logic
