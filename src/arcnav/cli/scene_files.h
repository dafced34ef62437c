#pragma once
// Files that describe a scene instance for figures: pairs.csv, (forests) obstacles.csv and
// (mesh scenes) slice.csv.

#include <string>
#include <vector>

#include "arcnav/scene/scene_registry.h"

namespace arcnav::cli {

/// Writes dir/pairs.csv (pair,start_x,...,goal_z); when the scene has vertical obstacles,
/// dir/obstacles.csv (x_m,y_m,radius_m); otherwise (mesh scenes) dir/slice.csv: a header
/// "# x0_m,y0_m,cell_m,z_m,radius_m: ..." and one row of 0/1 per 0.2 m cell row of the region
/// (1: the cell centre at the first start's altitude is within 0.3 m of a surface). Returns the
/// plot_scene.py arguments that draw them (--pairs, --obstacles or --slice, --region).
std::vector<std::string> WriteSceneFiles(const SceneInstance& scene, const std::string& dir);

}  // namespace arcnav::cli
