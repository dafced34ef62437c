#pragma once
// Files that describe a scene instance for figures: pairs.csv and (forests) obstacles.csv.

#include <string>
#include <vector>

#include "arcnav/scene/scene_registry.h"

namespace arcnav::cli {

/// Writes dir/pairs.csv (pair,start_x,...,goal_z) and, when the scene has vertical
/// obstacles, dir/obstacles.csv (x_m,y_m,radius_m). Returns the plot_scene.py arguments that
/// draw them (--pairs, --obstacles, --region).
std::vector<std::string> WriteSceneFiles(const SceneInstance& scene, const std::string& dir);

}  // namespace arcnav::cli
