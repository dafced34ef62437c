#pragma once
// The one request type for a simulated flight: what `arcnav fly` parses from its flags, what a
// campaign expands its spec into (experiments/campaign.h: a TrialSpec holds one), and what the
// ROS simulator bridge builds from its parameters. Resolved and flown by sim/flight.h. A plain
// header: it needs no simulator code.

#include <cstdint>
#include <optional>
#include <string>

#include <yaml-cpp/yaml.h>

namespace arcnav {

/// Where a request's values came from, so that errors name what the user wrote.
struct RequestSources {
  std::string speed = "--speed";
  std::string density = "--density";
  std::string seed = "--seed";
  std::string sensing = "--sensing";
  std::string branches = "--branches";
};

struct FlightRequest {
  std::string scene = "forest";
  double density_per_m2 = 0.075;  ///< forests only (scene.forest.density_per_m2)
  int pair = 0;
  int run = 0;  ///< repetition; run > 0 perturbs the start by the seed
  double speed_mps = 3.0;
  std::string planner = "forward_arc";
  std::uint64_t seed = 1;  ///< scene layout and planner random streams
  /// The sensor stage, "ideal" or "realistic" (sim/sensing.h): written into sensing.mode, a
  /// configuration that sets it otherwise is an error naming both.
  std::string sensing = "ideal";
  /// Forests only: branches per trunk (scene.forest.branches.per_trunk) when given; unset
  /// leaves the configuration's value (default 0, no branches).
  std::optional<double> branches_per_trunk;
  YAML::Node config;  ///< the configuration document (may be null)
  RequestSources sources;
};

}  // namespace arcnav
