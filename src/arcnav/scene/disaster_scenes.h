#pragma once
// The disaster suite (the paper §IV-B, Table I; DESIGN §7): eleven procedural, seeded scenes
// with the paper's names, start–goal counts and character, plus `mesh:PATH` for any imported
// mesh.
//
//   cave1      6 pairs  natural corridors, rough rock, three narrow passages (1.55–1.7 m high)
//   cave2      8 pairs  caverns joined by corridors, breakdown boulders, rock columns
//   industry1  6 pairs  open yard: buildings, tanks, pipe racks on supports, poles, machinery
//   industry2 20 pairs  enclosed factory hall: column grid, machine rows, partition walls with
//                       doorways, overhead pipes
//   mine       2 pairs  drift with sharp turns and a side branch, timber sets every 3 m
//   sewer1..6           rooms (pillars, debris) or small junctions joined by round tunnels
//                       (1,2,3,5: rooms; 4,6: tunnel networks with dog-legs)
//
// Geometry: rock and concrete shells are a signed field on a 0.25–0.3 m grid (air
// primitives: elliptic tubes, ellipsoids, boxes, unioned; seeded value noise on the walls;
// solid blobs for boulders) turned into one closed mesh by MarchingTetrahedra; supports,
// pillars, buildings and machinery are the scene's analytic boxes and cylinders; horizontal
// pipes are small closed meshes. Enclosed scenes (all but industry1) have no ground plane
// and no opening: every ray from inside hits a surface.
//
// Flight level: every start and goal is at z = kDisasterFlightAltitudeM (1.6 m) and every
// scene keeps that level open (floors ~1.2 m below, ceilings >= 0.85 m above in the narrow
// passages): the planner flies with v_z = 0 in simulation, as the paper's, so reachability is
// checked in the one-cell horizontal slab at that altitude (DisasterSearchRegion).
//
// Pairs: candidate way-points (chamber centres, tunnel nodes, street crossings) at the flight
// level with >= 1 m clearance; pairs 10–40 m apart (straight line) chosen in a seeded
// order, preferring (at least a third) pairs without line of sight, each accepted only when
// ClearanceGrid::FindPath (0.25 m cells, 0.55 m clearance: a 0.3 m sphere along the whole
// path) finds a path no longer than 1.5x the straight line. The start yaw faces the path
// 2.5 m ahead. A layout that cannot supply its pairs throws InputError (never happens for
// the shipped generators: all eleven built for seeds 1–10 once, and the tests check seed 1
// in full).
//
// Determinism: std::mt19937_64 seeded by (name, seed), uniforms from raw bits; the same
// (name, seed) gives the same scene on any machine.

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "arcnav/scene/disaster_reachability.h"
#include "arcnav/scene/scene_registry.h"

namespace arcnav {

/// The altitude (z in W, m) of every start, goal and checked path of the suite.
constexpr double kDisasterFlightAltitudeM = 1.6;

/// One scene of the suite: its name, number of start–goal pairs and character.
struct DisasterSceneInfo {
  std::string name;
  int pair_count = 0;
  std::string character;  ///< the paper's label, e.g. "natural corridors"
  bool enclosed = true;   ///< no opening to the outside (watertightness applies)
};

/// The eleven scenes, in the paper's order (90 pairs in all).
const std::vector<DisasterSceneInfo>& DisasterScenes();

/// Builds one disaster scene. Throws InputError for an unknown name.
SceneInstance MakeDisasterScene(const std::string& name, std::uint64_t seed);

/// The search region of a built disaster scene: its region cut to the one-cell slab about
/// kDisasterFlightAltitudeM (the volume its pairs were checked in).
Eigen::AlignedBox3d DisasterSearchRegion(const SceneInstance& instance);

/// The reachability options used to check the pairs.
ReachabilityOptions DisasterReachability();

/// `mesh:PATH`: the mesh file at PATH (anything LoadMesh reads) with its pairs from
/// PATH.pairs.yaml:
///   ground_plane: false          # optional, default false
///   pairs:
///     - {start: [x, y, z], goal: [x, y, z]}            # yaw faces the goal
///     - {start: [x, y, z], goal: [x, y, z], yaw_rad: 1.57}
/// Throws InputError naming the file and the entry for unknown keys and missing or malformed
/// fields.
SceneInstance MakeMeshFileScene(const std::string& path);

/// The contents of a mesh scene's pairs file (above). Throws InputError naming the file and
/// the entry for a missing file, unknown keys, missing or malformed fields.
struct MeshPairsFile {
  bool ground_plane = false;
  std::vector<StartGoalPair> pairs;
};
MeshPairsFile LoadMeshPairsFile(const std::string& pairs_path);

/// True for names of the form "mesh:PATH".
bool IsMeshSceneName(const std::string& name);

/// Adds the eleven factories to a registry table (called by scene_registry.cc).
void AddDisasterScenes(std::map<std::string, SceneFactory>* factories);

}  // namespace arcnav
