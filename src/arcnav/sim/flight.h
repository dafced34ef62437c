#pragma once
// One flight from a request (scene, pair, planner, speed, seed, configuration document): what
// `arcnav fly`, every campaign trial and the ROS simulator bridge run. One request type for all
// three.
//
// The configuration document is a YAML map with optional sections, each validated by its own
// struct (unknown keys are errors naming the key):
//   trial:       TrialOptions          (sim/simulator.h)
//   vehicle:     VehicleParams         (vehicle/controller.h; radius_m is the vehicle's size)
//   camera:      DepthCameraOptions    (perception/depth_camera_options.h)
//   scene:       SceneOptions          (scene/scene_registry.h)
//   sensing:     SensingOptions        (sim/sensing.h; mode ideal | realistic and its models)
//   forward_arc: ForwardArcOptions     (planning/forward_arc_planner.h), and one per planner
//
// The request's own values (speed, forest density, branches, sensing, seed) are the flight's:
// they are written into the keys that hold them (forward_arc.library.speed_mps,
// scene.forest.density_per_m2, scene.forest.branches.per_trunk, sensing.mode, rappids.seed,
// ...). A document that sets one of those keys to another value is an error naming the key and
// the flag, never silently overridden.
//
// The resolved document holds a `sensing` section only for realistic sensing, and a forest's
// `branches` only when it has some: nothing in them is used otherwise, so an ideal flight
// without branches keeps the document and config_hash it had before either existed.

#include <cstdint>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include "arcnav/scene/scene_registry.h"
#include "arcnav/sim/flight_request.h"
#include "arcnav/sim/trial.h"

namespace arcnav {

/// The resolved configuration of a request, validated.
struct ResolvedFlight {
  TrialOptions trial;
  VehicleParams vehicle;
  DepthCameraOptions camera;
  SceneOptions scene;
  SensingOptions sensing;
  YAML::Node planner_options;  ///< resolved section of the requested planner
  YAML::Node document;         ///< everything above as one document
  std::string config_hash;     ///< hash of `document`
};

/// For a request whose speed, forest density or sensing was not given explicitly (`*_given`
/// false: the flag was left at its default): the value its configuration document sets, if it
/// sets one (forward_arc.library.speed_mps and the baselines' speed_mps,
/// scene.forest.density_per_m2, sensing.mode).
/// So `--set forward_arc.library.speed_mps=5` alone flies at 5 m/s; with `--speed 4` as well it
/// is an error (ResolveFlight). The seed is not adopted: it also lays out the scene, so a
/// planner section's seed (rappids.seed) must agree with --seed. A value that does not read as
/// a number is left for ResolveFlight to report.
FlightRequest AdoptConfiguredValues(FlightRequest request, bool speed_given, bool density_given,
                                    bool sensing_given = true);

/// Validates the document and the request. Throws InputError naming the key.
ResolvedFlight ResolveFlight(const FlightRequest& request);

/// A request made ready to fly: its configuration, its scene, its (perturbed) start and goal
/// and the simulator setup of all of them.
struct PreparedFlight {
  ResolvedFlight resolved;
  SceneInstance scene;
  StartGoalPair pair;
  /// Points into `scene`: keep the PreparedFlight alive (and unmoved) while it is used.
  SimulatorSetup setup;
  /// "forest (density 0.05, seed 1) pair 0: (x, y) -> (x, y), 25 m".
  std::string description;
};

/// Resolves, builds the scene and picks the pair. Throws InputError on a bad request.
std::unique_ptr<PreparedFlight> PrepareFlight(const FlightRequest& request);

/// The planner of a resolved flight.
std::unique_ptr<Planner> MakeFlightPlanner(const FlightRequest& request,
                                           const ResolvedFlight& resolved);

struct FlightOutput {
  ResolvedFlight resolved;
  SceneInstance scene;
  TrialResult trial;
  StartGoalPair pair;
};

/// Prepares the flight and flies its planner. `keep_round_details` keeps every round's
/// candidates in the planner's last_round() for the observers (pictures).
FlightOutput Fly(const FlightRequest& request, const TrialObservers& observers = {},
                 bool keep_round_details = false);

/// The result record (DESIGN §9 fields). Wall-clock fields are those named in
/// WallClockKeys(); all others are deterministic for the same request.
nlohmann::json ResultJson(const FlightRequest& request, const FlightOutput& output);
const std::vector<std::string>& WallClockKeys();

/// trajectory.csv: t_s, actual and reference position and velocity, attitude, then (last, so
/// readers of the first 17 columns are unaffected) the estimated position and yaw
/// (est_px, est_py, est_pz, est_yaw: the truth with ideal sensing).
void WriteTrajectoryCsv(const std::string& path, const TrialResult& result);

/// The configuration's top-level sections and their known keys, for error messages: the
/// document must be a map, each section a known name holding a map.
void CheckConfigDocument(const YAML::Node& document);

}  // namespace arcnav
