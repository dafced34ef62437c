#pragma once
// Builds any planner by name from its YAML section, so the CLI, campaigns and the ROS node
// make planners the same way.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "arcnav/planning/planner.h"

namespace arcnav {

/// Names of the planners MakePlanner knows.
std::vector<std::string> PlannerNames();

/// Builds planner `name` from its options section (null = defaults), at cruise speed
/// `speed_mps` (overrides the section's speed) with random streams seeded by `seed`.
/// Writes the resolved options to `resolved` if given. Throws InputError naming the key on
/// bad options, or on an unknown planner name.
std::unique_ptr<Planner> MakePlanner(const std::string& name, const YAML::Node& section,
                                     double speed_mps, std::uint64_t seed,
                                     YAML::Node* resolved = nullptr);

}  // namespace arcnav
