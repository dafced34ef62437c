// `arcnav scene NAME [--density R] [--seed S] --out DIR`: builds a named scene and writes
// what it holds — pairs.csv, obstacles.csv (forests), depth.png (16-bit millimetres, from
// the first start looking at its goal), depth_preview.png (false colour) and topdown.png.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include <spdlog/spdlog.h>

#include "arcnav/cli/commands.h"
#include "arcnav/cli/python_plot.h"
#include "arcnav/common/check.h"
#include "arcnav/common/png.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/scene/depth_camera.h"
#include "arcnav/scene/scene_registry.h"

namespace arcnav::cli {
namespace {

struct SceneArgs {
  std::string name;
  std::string out;
  std::string config;
  double density = -1.0;
  std::uint64_t seed = 1;
};

// A blue (far) to red (near) ramp; no return is black.
std::array<std::uint8_t, 3> FalseColour(float depth_m, float max_m) {
  if (depth_m <= 0.0f) return {0, 0, 0};
  const float s = std::clamp(depth_m / max_m, 0.0f, 1.0f);
  auto ramp = [](float x) { return static_cast<std::uint8_t>(255.0f * std::clamp(x, 0.0f, 1.0f)); };
  return {ramp(1.5f - std::abs(4.0f * s - 1.0f)), ramp(1.5f - std::abs(4.0f * s - 2.0f)),
          ramp(1.5f - std::abs(4.0f * s - 3.0f))};
}

void WriteDepthImages(const DepthFrame& f, const std::string& dir) {
  const int w = f.intrinsics.width_px, h = f.intrinsics.height_px;
  std::vector<std::uint16_t> mm(f.depth_m.size());
  std::vector<std::uint8_t> rgb(f.depth_m.size() * 3);
  for (std::size_t i = 0; i < f.depth_m.size(); ++i) {
    mm[i] = static_cast<std::uint16_t>(std::lround(f.depth_m[i] * 1000.0f));
    const auto c = FalseColour(f.depth_m[i], static_cast<float>(f.intrinsics.max_range_m));
    for (int k = 0; k < 3; ++k) rgb[3 * i + k] = c[k];
  }
  WritePngGray16(dir + "/depth.png", w, h, mm);
  WritePngRgb8(dir + "/depth_preview.png", w, h, rgb);
}

void Run(const SceneArgs& args) {
  namespace fs = std::filesystem;
  SceneOptions options;
  if (!args.config.empty()) {
    const YAML::Node root = LoadYamlFile(args.config);
    options = LoadOptions<SceneOptions>(root["scene"] ? root["scene"] : root, "scene");
  }
  if (args.density >= 0.0) options.forest.density_per_m2 = args.density;
  options.Validate();
  const SceneInstance s = MakeScene(args.name, options, args.seed);
  fs::create_directories(args.out);

  {
    std::ofstream pairs(args.out + "/pairs.csv");
    pairs << "pair,start_x,start_y,start_z,goal_x,goal_y,goal_z\n";
    pairs.precision(9);
    for (std::size_t i = 0; i < s.pairs.size(); ++i) {
      const auto& p = s.pairs[i];
      pairs << i << "," << p.start_W.x() << "," << p.start_W.y() << "," << p.start_W.z() << ","
            << p.goal_W.x() << "," << p.goal_W.y() << "," << p.goal_W.z() << "\n";
    }
    ARCNAV_THROW_UNLESS(pairs.good(), "cannot write " << args.out << "/pairs.csv");
  }
  const bool has_obstacles = !s.obstacles.empty() || args.name == "forest";
  if (has_obstacles) {
    std::ofstream obs(args.out + "/obstacles.csv");
    obs << "x_m,y_m,radius_m\n";
    obs.precision(9);
    for (const auto& o : s.obstacles) obs << o.x_m << "," << o.y_m << "," << o.radius_m << "\n";
    ARCNAV_THROW_UNLESS(obs.good(), "cannot write " << args.out << "/obstacles.csv");
  }

  if (!s.pairs.empty()) {
    const StartGoalPair& p = s.pairs.front();
    Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
    X_WB.translation() = p.start_W;
    const Eigen::Vector3d to_goal = p.goal_W - p.start_W;
    X_WB.linear() = Eigen::AngleAxisd(std::atan2(to_goal.y(), to_goal.x()),
                                      Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const DepthFrame f = DepthCamera().Render(s.scene, X_WB, 0);
    WriteDepthImages(f, args.out);
    spdlog::info("depth frame from pair 0: {} of {} pixels with a return", f.CountValid(),
                 f.depth_m.size());
  }

  std::vector<std::string> plot{"--pairs", args.out + "/pairs.csv", "--out",
                                args.out + "/topdown.png", "--title",
                                args.name + " (seed " + std::to_string(args.seed) + ", " +
                                    std::to_string(s.obstacles.size()) + " obstacles)",
                                "--region"};
  for (double v : {s.region.min().x(), s.region.max().x(), s.region.min().y(), s.region.max().y()}) {
    plot.push_back(std::to_string(v));
  }
  if (has_obstacles) {
    plot.push_back("--obstacles");
    plot.push_back(args.out + "/obstacles.csv");
  }
  RunPythonScript("plot_scene.py", plot);
  spdlog::info("scene '{}' seed {}: {} pairs, {} obstacles -> {}", args.name, args.seed,
               s.pairs.size(), s.obstacles.size(), args.out);
}

}  // namespace

void AddSceneCommand(CLI::App* app) {
  auto args = std::make_shared<SceneArgs>();
  auto* cmd = app->add_subcommand("scene", "Build a named scene and write its pairs, obstacles, "
                                           "a depth frame and a top-down figure");
  cmd->add_option("name", args->name, "scene name (forest, empty, ...)")->required();
  cmd->add_option("--density", args->density, "forest density rho [trunks/m^2]");
  cmd->add_option("--seed", args->seed, "scene seed")->capture_default_str();
  cmd->add_option("--config", args->config, "YAML with the scene options (e.g. config/forest.yaml)");
  cmd->add_option("--out", args->out, "output directory")->required();
  cmd->callback([args] { Run(*args); });
}

}  // namespace arcnav::cli
