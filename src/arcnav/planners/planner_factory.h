#pragma once
// Every planner by name, built from its YAML section (DESIGN §6, §9), so the CLI, campaigns,
// the simulator and the ROS node make planners the same way. Links no simulator code: the node
// that flies a real vehicle builds its planner here.
//
// A planner is built from its own section plus what belongs to the flight and the vehicle,
// each of which lives in one place:
//   - the cruise speed: the flight's (`arcnav fly --speed`, a campaign's speeds_mps, the ROS
//     node's ~speed_mps). It is written into the planner's speed key (forward_arc.library.
//     speed_mps, rappids.speed_mps, florence.speed_mps); a section that sets that key to
//     another value is an error naming both, never silently replaced;
//   - the random seed (rappids.seed), the same way;
//   - the vehicle's radius (vehicle.radius_m): each planner derives from it what depends on
//     the vehicle's size (the depth history's own neighbourhood, the guidance map's
//     clearance, RAPPIDS' physical radius), and checks its own radii against it.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "arcnav/planning/planner.h"

namespace arcnav {

/// What a planner is built from besides its own section.
struct PlannerInputs {
  double speed_mps = 3.0;  ///< the flight's cruise speed [m/s], in [0.1, 20]
  /// Where the speed came from, for messages ("--speed", "speeds_mps", "~speed_mps").
  std::string speed_source = "--speed";
  std::uint64_t seed = 1;  ///< the flight's seed (planners with a random stream)
  std::string seed_source = "--seed";
  double vehicle_radius_m = 0.3;  ///< vehicle.radius_m
};

/// Names of the planners MakePlanner knows: "forward_arc", "rappids", "florence".
std::vector<std::string> PlannerNames();

/// Throws InputError unless `name` is one of PlannerNames().
void CheckPlannerName(const std::string& name);

/// The key of planner `name`'s section that holds the flight's speed ("library.speed_mps" for
/// forward_arc, "speed_mps" for the baselines), and the one that holds its seed ("seed" for
/// rappids; "" when the planner has no random stream).
std::string SpeedKey(const std::string& name);
std::string SeedKey(const std::string& name);

/// The planner's section as it will be flown: the flight's speed and seed written in, every
/// key with its value (defaults included), validated. `section` may be null (all defaults) and
/// must otherwise be a map. Throws InputError naming the key (`name`.key) on an unknown key,
/// a bad value, or a speed or seed that conflicts with `inputs`.
YAML::Node ResolvePlannerSection(const std::string& name, const YAML::Node& section,
                                 const PlannerInputs& inputs);

/// Builds planner `name` from its section (as ResolvePlannerSection checks it).
std::unique_ptr<Planner> MakePlanner(const std::string& name, const YAML::Node& section,
                                     const PlannerInputs& inputs);

}  // namespace arcnav
