// disaster_pictures OUT_DIR: writes, for each disaster scene (seed 1), NAME_top.png (the
// vehicle-navigable space seen from above: a flood fill from the first start over a 0.5 m
// grid with 0.3 m clearance, brighter = higher free cell; starts green, goals red, joined by
// grey lines) and NAME_depth.png (the D455-like depth frame at the first start along its
// yaw, blue far to red near, black = no return), and prints a Markdown table row per scene.
#include <array>
#include <chrono>
#include <cstdio>
#include <deque>
#include <string>
#include <vector>

#include "arcnav/common/png.h"
#include "arcnav/scene/depth_camera.h"
#include "arcnav/scene/depth_png.h"
#include "arcnav/scene/disaster_scenes.h"

namespace arcnav {
namespace {

void TopDown(const SceneInstance& s, const std::string& path) {
  const double cell = 0.5;
  const Eigen::AlignedBox3d r = s.region;
  const int nx = static_cast<int>(std::ceil(r.sizes().x() / cell));
  const int ny = static_cast<int>(std::ceil(r.sizes().y() / cell));
  const int nz = static_cast<int>(std::ceil(r.sizes().z() / cell));
  auto idx = [&](int i, int j, int k) { return i + nx * (j + ny * static_cast<std::int64_t>(k)); };
  auto centre = [&](int i, int j, int k) -> Eigen::Vector3d {
    return r.min() + cell * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
  };
  std::vector<std::uint8_t> seen(static_cast<std::size_t>(nx) * ny * nz, 0);
  std::vector<int> top(static_cast<std::size_t>(nx) * ny, -1);
  std::deque<std::array<int, 3>> q;
  for (const StartGoalPair& p : s.pairs) {
    const Eigen::Vector3d c = (p.start_W - r.min()) / cell;
    const std::array<int, 3> a{static_cast<int>(c.x()), static_cast<int>(c.y()),
                               static_cast<int>(c.z())};
    if (!seen[idx(a[0], a[1], a[2])]) {
      seen[idx(a[0], a[1], a[2])] = 1;
      q.push_back(a);
    }
  }
  while (!q.empty()) {
    const auto [i, j, k] = q.front();
    q.pop_front();
    top[i + nx * j] = std::max(top[i + nx * j], k);
    for (int d = 0; d < 6; ++d) {
      const int a = i + (d == 0) - (d == 1), b = j + (d == 2) - (d == 3),
                e = k + (d == 4) - (d == 5);
      if (a < 0 || b < 0 || e < 0 || a >= nx || b >= ny || e >= nz || seen[idx(a, b, e)]) continue;
      seen[idx(a, b, e)] = 1;
      if (s.scene.DistanceToSurface(centre(a, b, e)) >= 0.3) q.push_back({a, b, e});
    }
  }
  const int px = std::max(1, std::min(4, 640 / std::max(nx, ny)));
  const int w = nx * px, h = ny * px;
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * h * 3, 0);
  auto put = [&](int x, int y, std::array<std::uint8_t, 3> c) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    const std::size_t o = 3 * (static_cast<std::size_t>(h - 1 - y) * w + x);  // north up
    for (int k = 0; k < 3; ++k) rgb[o + k] = c[k];
  };
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      if (top[i + nx * j] < 0) continue;
      const auto v = static_cast<std::uint8_t>(70 + 170 * top[i + nx * j] / std::max(1, nz - 1));
      for (int a = 0; a < px; ++a)
        for (int b = 0; b < px; ++b) put(i * px + a, j * px + b, {v, v, v});
    }
  }
  auto to_px = [&](const Eigen::Vector3d& p) {
    return std::array<int, 2>{static_cast<int>((p.x() - r.min().x()) / cell * px),
                              static_cast<int>((p.y() - r.min().y()) / cell * px)};
  };
  for (const StartGoalPair& p : s.pairs) {
    const auto a = to_px(p.start_W), b = to_px(p.goal_W);
    for (int t = 0; t <= 200; ++t) {
      put(a[0] + (b[0] - a[0]) * t / 200, a[1] + (b[1] - a[1]) * t / 200, {60, 60, 200});
    }
  }
  for (const StartGoalPair& p : s.pairs) {
    for (const auto& [pt, c] :
         {std::pair{to_px(p.start_W), std::array<std::uint8_t, 3>{0, 200, 0}},
          std::pair{to_px(p.goal_W), std::array<std::uint8_t, 3>{230, 0, 0}}}) {
      for (int a = -3; a <= 3; ++a)
        for (int b = -3; b <= 3; ++b) put(pt[0] + a, pt[1] + b, c);
    }
  }
  WritePngRgb8(path, w, h, rgb);
}

}  // namespace
}  // namespace arcnav

int main(int argc, char** argv) {
  using namespace arcnav;
  if (argc != 2) {
    std::fprintf(stderr, "usage: disaster_pictures OUT_DIR\n");
    return 2;
  }
  const std::string out = argv[1];
  std::printf("| scene | pairs | triangles | boxes | cylinders | region (m) | build (s) |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const DisasterSceneInfo& info : DisasterScenes()) {
    const auto t0 = std::chrono::steady_clock::now();
    const SceneInstance s = MakeDisasterScene(info.name, 1);
    const double build_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    TopDown(s, out + "/" + info.name + "_top.png");
    const StartGoalPair& p = s.pairs.front();
    Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
    X_WB.translation() = p.start_W;
    X_WB.linear() = Eigen::AngleAxisd(p.start_yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const DepthFrame f = DepthCamera().Render(s.scene, X_WB, 0);
    WriteDepthPreviewPng(out + "/" + info.name + "_depth.png", f);
    const Eigen::Vector3d size = s.region.sizes();
    std::printf("| %s | %zu | %zu | %zu | %zu | %.0f x %.0f x %.0f | %.2f |\n", info.name.c_str(),
                s.pairs.size(), s.scene.triangle_count(), s.scene.boxes().size(),
                s.scene.cylinders().size(), size.x(), size.y(), size.z(), build_s);
  }
  return 0;
}
