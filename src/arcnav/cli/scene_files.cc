#include "arcnav/cli/scene_files.h"

#include <cmath>
#include <fstream>
#include <iomanip>

#include "arcnav/common/check.h"
#include "arcnav/scene/disaster_reachability.h"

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
  if (!scene.scene.capsules().empty()) {
    // Thin obstacles (a forest's branches): each capsule's axis and radius, for plots and for
    // finding what a flight passed or hit.
    const std::string path = dir + "/branches.csv";
    std::ofstream out(path);
    out << "ax_m,ay_m,az_m,bx_m,by_m,bz_m,radius_m\n" << std::setprecision(6);
    for (const Capsule& c : scene.scene.capsules()) {
      out << c.a_W.x() << ',' << c.a_W.y() << ',' << c.a_W.z() << ',' << c.b_W.x() << ','
          << c.b_W.y() << ',' << c.b_W.z() << ',' << c.radius_m << '\n';
    }
    ARCNAV_THROW_UNLESS(out.good(), "cannot write " << path);
  }
  if (scene.obstacles.empty() && !scene.region.isEmpty() && !scene.pairs.empty()) {
    // Mesh scenes: which cells of the flight altitude the vehicle's sphere cannot occupy
    // (within 0.3 m of a surface), on a 0.2 m grid, so the pictures show the walls: one layer
    // of the reachability search's occupancy grid, centred on the altitude.
    constexpr double kCell = 0.2, kRadius = 0.3;
    const double z = scene.pairs.front().start_W.z();
    Eigen::Vector3d lo = scene.region.min(), hi = scene.region.max();
    lo.z() = z - 0.5 * kCell;
    hi.z() = z + 0.5 * kCell;
    ReachabilityOptions occupancy;
    occupancy.cell_m = kCell;
    occupancy.clearance_m = kRadius;
    const ClearanceGrid grid(scene.scene, Eigen::AlignedBox3d(lo, hi), occupancy);
    const Eigen::Vector3d size = hi - lo;
    const int nx = static_cast<int>(std::ceil(size.x() / kCell));
    const int ny = static_cast<int>(std::ceil(size.y() / kCell));
    const std::string path = dir + "/slice.csv";
    std::ofstream out(path);
    out << "# x0_m,y0_m,cell_m,z_m,radius_m: " << std::setprecision(6) << lo.x() << ',' << lo.y()
        << ',' << kCell << ',' << z << ',' << kRadius << "\n";
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        const Eigen::Vector3d p(lo.x() + (i + 0.5) * kCell, lo.y() + (j + 0.5) * kCell, z);
        out << (i > 0 ? "," : "") << (grid.IsFree(p) ? 0 : 1);
      }
      out << '\n';
    }
    ARCNAV_THROW_UNLESS(out.good(), "cannot write " << path);
    args.insert(args.end(), {"--slice", path});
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
