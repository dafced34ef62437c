#include "arcnav/scene/scene_registry.h"

#include <filesystem>
#include <map>
#include <mutex>

#include "arcnav/common/check.h"
#include "arcnav/scene/disaster_scenes.h"

namespace arcnav {
namespace {

SceneInstance MakeEmptyScene(const SceneOptions& options, std::uint64_t seed) {
  options.forest.Validate("scene.forest");
  SceneInstance s;
  s.name = "empty";
  s.seed = seed;
  s.scene.SetGroundPlane(true);
  s.scene.Commit();
  s.pairs = MakeStartGoalPairs(options.forest);
  const ForestOptions& f = options.forest;
  s.region = Eigen::AlignedBox3d(Eigen::Vector3d(0.0, -0.5 * f.width_m, 0.0),
                                 Eigen::Vector3d(f.length_m, 0.5 * f.width_m, f.trunk_height_m));
  return s;
}

struct Registry {
  std::mutex mutex;
  std::map<std::string, SceneFactory> factories{
      {"forest",
       [](const SceneOptions& o, std::uint64_t seed) { return MakeForestScene(o.forest, seed); }},
      {"empty", MakeEmptyScene},
  };
};

Registry& GetRegistry() {
  static Registry registry;
  [[maybe_unused]] static const bool disaster = (AddDisasterScenes(&registry.factories), true);
  return registry;
}

}  // namespace

SceneInstance MakeForestScene(const ForestOptions& options, std::uint64_t seed) {
  const Forest forest = GenerateForest(options, seed);
  SceneInstance s;
  s.name = "forest";
  s.seed = seed;
  s.scene.SetGroundPlane(true);
  for (const Obstacle2d& t : forest.trunks) {
    s.scene.AddCylinder({t.x_m, t.y_m, t.radius_m, 0.0, options.trunk_height_m});
  }
  for (const Capsule& c : forest.branches) s.scene.AddCapsule(c);
  s.scene.Commit();
  s.pairs = forest.pairs;
  s.obstacles = forest.trunks;
  s.region = Eigen::AlignedBox3d(
      Eigen::Vector3d(0.0, -0.5 * options.width_m, 0.0),
      Eigen::Vector3d(options.length_m, 0.5 * options.width_m, options.trunk_height_m));
  return s;
}

SceneInstance MakeScene(const std::string& name, const SceneOptions& options, std::uint64_t seed) {
  if (IsMeshSceneName(name)) return MakeMeshFileScene(name);
  SceneFactory factory;
  {
    Registry& r = GetRegistry();
    std::lock_guard<std::mutex> lock(r.mutex);
    const auto it = r.factories.find(name);
    if (it == r.factories.end()) {
      std::string known;
      for (const auto& [n, f] : r.factories) known += (known.empty() ? "" : ", ") + n;
      throw InputError("scene '" + name + "' is unknown (known: " + known + ")");
    }
    factory = it->second;
  }
  return factory(options, seed);
}

int ScenePairCount(const std::string& name, const SceneOptions& options) {
  if (IsMeshSceneName(name)) {
    const std::string path = name.substr(5);
    ARCNAV_THROW_UNLESS(!path.empty(), "mesh scene: empty path (use mesh:PATH)");
    ARCNAV_THROW_UNLESS(std::filesystem::exists(path), "mesh scene '" << path << "': no such file");
    return static_cast<int>(LoadMeshPairsFile(path + ".pairs.yaml").pairs.size());
  }
  {
    Registry& r = GetRegistry();
    std::lock_guard<std::mutex> lock(r.mutex);
    if (r.factories.count(name) == 0) {
      std::string known;
      for (const auto& [n, f] : r.factories) known += (known.empty() ? "" : ", ") + n;
      throw InputError("scene '" + name + "' is unknown (known: " + known + ")");
    }
  }
  if (name == "forest" || name == "empty") {
    options.forest.Validate("scene.forest");
    return static_cast<int>(MakeStartGoalPairs(options.forest).size());
  }
  for (const DisasterSceneInfo& info : DisasterScenes()) {
    if (info.name == name) return info.pair_count;
  }
  return -1;
}

void RegisterScene(const std::string& name, SceneFactory factory) {
  ARCNAV_THROW_UNLESS(!name.empty() && factory, "RegisterScene: empty name or factory");
  Registry& r = GetRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  r.factories[name] = std::move(factory);
}

std::vector<std::string> SceneNames() {
  Registry& r = GetRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<std::string> names;
  for (const auto& [n, f] : r.factories) names.push_back(n);
  return names;
}

}  // namespace arcnav
