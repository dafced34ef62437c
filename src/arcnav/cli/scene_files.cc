#include "arcnav/cli/scene_files.h"

#include <fstream>
#include <iomanip>

#include "arcnav/common/check.h"

namespace arcnav::cli {

std::vector<std::string> WriteSceneFiles(const SceneInstance& scene, const std::string& dir) {
  std::vector<std::string> args;
  {
    const std::string path = dir + "/pairs.csv";
    std::ofstream out(path);
    out << "pair,start_x,start_y,start_z,goal_x,goal_y,goal_z\n" << std::setprecision(6);
    for (std::size_t i = 0; i < scene.pairs.size(); ++i) {
      const auto& p = scene.pairs[i];
      out << i << ',' << p.start_W.x() << ',' << p.start_W.y() << ',' << p.start_W.z() << ','
          << p.goal_W.x() << ',' << p.goal_W.y() << ',' << p.goal_W.z() << '\n';
    }
    ARCNAV_THROW_UNLESS(out.good(), "cannot write " << path);
    args.insert(args.end(), {"--pairs", path});
  }
  if (!scene.obstacles.empty()) {
    const std::string path = dir + "/obstacles.csv";
    std::ofstream out(path);
    out << "x_m,y_m,radius_m\n" << std::setprecision(6);
    for (const auto& o : scene.obstacles) out << o.x_m << ',' << o.y_m << ',' << o.radius_m << '\n';
    ARCNAV_THROW_UNLESS(out.good(), "cannot write " << path);
    args.insert(args.end(), {"--obstacles", path});
  }
  if (!scene.region.isEmpty()) {
    args.insert(
        args.end(),
        {"--region", std::to_string(scene.region.min().x()), std::to_string(scene.region.max().x()),
         std::to_string(scene.region.min().y()), std::to_string(scene.region.max().y())});
  }
  return args;
}

}  // namespace arcnav::cli
