#pragma once
// One flight from a request (scene, pair, planner, speed, seed, configuration document):
// what `arcnav fly` and every campaign trial run.
//
// The configuration document is a YAML map with optional sections, each validated by its own
// struct (unknown keys are errors naming the key):
//   trial:       TrialOptions          (sim/trial.h)
//   vehicle:     VehicleParams         (vehicle/controller.h)
//   camera:      DepthCameraOptions    (scene/depth_camera.h)
//   scene:       SceneOptions          (scene/scene_registry.h)
//   forward_arc: ForwardArcOptions     (planning/forward_arc_planner.h), and one per planner

#include <cstdint>
#include <string>

#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include "arcnav/scene/scene_registry.h"
#include "arcnav/sim/trial.h"

namespace arcnav {

struct FlightRequest {
  std::string scene = "forest";
  double density_per_m2 = 0.075;  ///< forests only; overrides scene.forest.density_per_m2
  int pair = 0;
  int run = 0;  ///< repetition; run > 0 perturbs the start by the seed
  double speed_mps = 3.0;
  std::string planner = "forward_arc";
  std::uint64_t seed = 1;  ///< scene layout and planner random streams
  YAML::Node config;       ///< the configuration document (may be null)
};

/// The resolved configuration of a request, validated.
struct ResolvedFlight {
  TrialOptions trial;
  VehicleParams vehicle;
  DepthCameraOptions camera;
  SceneOptions scene;
  YAML::Node planner_options;  ///< resolved section of the requested planner
  YAML::Node document;         ///< everything above as one document
  std::string config_hash;     ///< hash of `document`
};

/// Validates the document and the request. Throws InputError naming the key.
ResolvedFlight ResolveFlight(const FlightRequest& request);

struct FlightOutput {
  ResolvedFlight resolved;
  SceneInstance scene;
  TrialResult trial;
  StartGoalPair pair;
};

/// Builds the scene and planner and flies.
FlightOutput Fly(const FlightRequest& request, const TrialObservers& observers = {});

/// The result record (DESIGN §9 fields). Wall-clock fields are those named in
/// WallClockKeys(); all others are deterministic for the same request.
nlohmann::json ResultJson(const FlightRequest& request, const FlightOutput& output);
const std::vector<std::string>& WallClockKeys();

/// trajectory.csv: t_s, actual and reference position and velocity, attitude.
void WriteTrajectoryCsv(const std::string& path, const TrialResult& result);

/// The configuration's top-level sections and their known keys, for error messages.
void CheckConfigDocument(const YAML::Node& document);

}  // namespace arcnav
