#pragma once
// Named scenes: `MakeScene("forest", options, seed)` builds the committed Scene with its
// start–goal pairs. Built in: "forest" (the paper §IV-C) and "empty" (ground only, the same
// start–goal layout, for open-field runs). Further scenes (the disaster suite) register a
// factory with `RegisterScene` and add their parameters to `SceneOptions`.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "arcnav/scene/forest.h"
#include "arcnav/scene/scene.h"

namespace arcnav {

/// Parameters of every named scene, one sub-struct per family.
struct SceneOptions {
  ForestOptions forest;  ///< "forest"; its layout fields also place the "empty" pairs

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("forest", &forest);
  }
  void Validate(const std::string& path = "scene") const { forest.Validate(path + ".forest"); }
};

/// A built scene ready for simulation.
struct SceneInstance {
  std::string name;
  std::uint64_t seed = 0;
  Scene scene;                        ///< committed
  std::vector<StartGoalPair> pairs;   ///< start–goal pairs, in W
  std::vector<Obstacle2d> obstacles;  ///< vertical obstacles (forest trunks); may be empty
  Eigen::AlignedBox3d region;         ///< the area the scene is laid out in (for plots)
};

using SceneFactory = std::function<SceneInstance(const SceneOptions&, std::uint64_t seed)>;

/// Builds the scene called `name`. Throws InputError for an unknown name (listing the known
/// ones) or invalid options. Deterministic in (name, options, seed).
SceneInstance MakeScene(const std::string& name, const SceneOptions& options, std::uint64_t seed);

/// How many start–goal pairs `MakeScene(name, options, seed)` gives, without building the
/// scene (for checking a campaign before it runs): the forest layout's count for "forest" and
/// "empty", the suite's for the disaster scenes, the pairs file's for mesh:PATH; -1 for a
/// scene registered with RegisterScene, which does not say. Throws InputError as MakeScene
/// does for an unknown name (or a missing or malformed pairs file).
int ScenePairCount(const std::string& name, const SceneOptions& options);

/// Adds (or replaces) a named scene. Thread-safe.
void RegisterScene(const std::string& name, SceneFactory factory);

/// The registered names, sorted.
std::vector<std::string> SceneNames();

/// The forest scene from a generated forest (trunks as cylinders on the ground plane).
SceneInstance MakeForestScene(const ForestOptions& options, std::uint64_t seed);

}  // namespace arcnav
