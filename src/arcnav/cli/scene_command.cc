// `arcnav scene NAME [--density R] [--seed S] [--sensing ideal|realistic] --out DIR`: builds a
// named scene and writes what it holds — pairs.csv, obstacles.csv (forests), depth.png (16-bit
// millimetres, 0 = no return, from the first start looking at its goal), depth_preview.png
// (false colour) and topdown.png. With --sensing realistic, depth.png is the frame the stereo
// model (sim/sensing.h, the --config file's `sensing:` section; with sensing.depth.model: sgm
// the high-fidelity mode, sim/sgm_depth.h) makes of the rendered one, and depth_ideal.png (with
// depth_ideal_preview.png) is the rendered frame itself.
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
#include "arcnav/cli/scene_files.h"
#include "arcnav/common/check.h"
#include "arcnav/common/png.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/scene/depth_camera.h"
#include "arcnav/scene/depth_png.h"
#include "arcnav/scene/scene_registry.h"
#include "arcnav/sim/sensing.h"
#include "arcnav/sim/sgm_depth.h"

namespace arcnav::cli {
namespace {

struct SceneArgs {
  std::string name;
  std::string out;
  std::string config;
  double density = -1.0;
  std::uint64_t seed = 1;
  std::string sensing = "ideal";
};

void Run(const SceneArgs& args) {
  namespace fs = std::filesystem;
  SceneOptions options;
  SensingOptions sensing;
  sensing.mode = ParseSensingMode(args.sensing, "--sensing");
  if (!args.config.empty()) {
    const YAML::Node root = LoadYamlFile(args.config);
    options = LoadOptions<SceneOptions>(root["scene"] ? root["scene"] : root, "scene");
    if (root["sensing"]) {
      const SensingMode mode = sensing.mode;
      sensing = LoadOptions<SensingOptions>(root["sensing"], "sensing");
      ARCNAV_THROW_UNLESS(!root["sensing"]["mode"] || sensing.mode == mode,
                          args.config << ": sensing.mode (" << ToString(sensing.mode)
                                      << ") conflicts with --sensing (" << args.sensing << ")");
      sensing.mode = mode;
    }
  }
  if (args.density >= 0.0) options.forest.density_per_m2 = args.density;
  options.Validate();
  const SceneInstance s = MakeScene(args.name, options, args.seed);
  fs::create_directories(args.out);

  std::vector<std::string> plot = cli::WriteSceneFiles(s, args.out);

  if (!s.pairs.empty()) {
    const StartGoalPair& p = s.pairs.front();
    Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
    X_WB.translation() = p.start_W;
    const Eigen::Vector3d to_goal = p.goal_W - p.start_W;
    X_WB.linear() =
        Eigen::AngleAxisd(std::atan2(to_goal.y(), to_goal.x()), Eigen::Vector3d::UnitZ())
            .toRotationMatrix();
    const DepthFrame ideal = DepthCamera().Render(s.scene, X_WB, 0);
    DepthFrame f = ideal;
    if (sensing.depth_model()) {
      // The first frame of pair 0, run 0 of a flight with this seed.
      if (sensing.sgm_depth_model()) {
        f = SgmDepthModel(sensing.sgm, DepthCameraOptions{}, sensing.depth.baseline_m,
                          SensingSeed(args.seed, 0, 0))
                .Sense(s.scene, X_WB, 0, 0);
      } else {
        StereoDepthModel(sensing.depth, sensing.thin_structure, SensingSeed(args.seed, 0, 0))
            .Apply(0, &f);
      }
      WriteDepthPngMillimetres(args.out + "/depth_ideal.png", ideal);
      WriteDepthPreviewPng(args.out + "/depth_ideal_preview.png", ideal);
      spdlog::info("ideal depth frame from pair 0: {} of {} pixels with a return",
                   ideal.CountValid(), ideal.depth_m.size());
    }
    WriteDepthPngMillimetres(args.out + "/depth.png", f);
    WriteDepthPreviewPng(args.out + "/depth_preview.png", f);
    spdlog::info("{} depth frame from pair 0: {} of {} pixels with a return",
                 ToString(sensing.mode), f.CountValid(), f.depth_m.size());
  }

  plot.insert(plot.end(), {"--out", args.out + "/topdown.png", "--title",
                           args.name + " (seed " + std::to_string(args.seed) + ", " +
                               std::to_string(s.obstacles.size()) + " obstacles)"});
  RunPythonScript("plot_scene.py", plot);
  spdlog::info("scene '{}' seed {}: {} pairs, {} obstacles -> {}", args.name, args.seed,
               s.pairs.size(), s.obstacles.size(), args.out);
}

}  // namespace

void AddSceneCommand(CLI::App* app) {
  auto args = std::make_shared<SceneArgs>();
  auto* cmd = app->add_subcommand("scene",
                                  "Build a named scene and write its pairs, obstacles, "
                                  "a depth frame and a top-down figure");
  cmd->add_option("name", args->name, "scene name (forest, empty, ...)")->required();
  cmd->add_option("--density", args->density, "forest density rho [trunks/m^2]");
  cmd->add_option("--seed", args->seed, "scene seed")->capture_default_str();
  cmd->add_option("--sensing", args->sensing,
                  "ideal, or realistic: depth.png is the D455 stereo model's frame and "
                  "depth_ideal.png the rendered one (docs/sensing.md)")
      ->capture_default_str();
  cmd->add_option("--config", args->config,
                  "YAML with the scene options (e.g. config/forest.yaml) and a sensing: section");
  cmd->add_option("--out", args->out, "output directory")->required();
  cmd->callback([args] { Run(*args); });
}

}  // namespace arcnav::cli
