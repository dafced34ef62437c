#pragma once
// Goal guidance (arcnav's extension, not in the paper; docs/forward_arc.md, "Guidance"): a
// persistent planar map of the depth returns seen at the flight altitude, the shortest path
// to the goal on it with unknown space assumed free, and the cost-to-go of a point as its
// straight-line distance to a visible point of that path plus the path length left from there.
//
// Why: the paper's cost, the Euclidean distance from a primitive's end to the goal, is
// greedy. With the goal behind a wall (rooms joined by tunnels, caverns, dead ends) the
// nearest-to-goal primitive leads into the wall's pocket and the 1 s depth history forgets
// the dead end as soon as the vehicle turns away. The map remembers every return for the whole
// flight, so a dead end once seen stays closed, and the path to the goal goes around it.
//
// Safety is untouched: feasibility is decided by the depth history alone; the guidance only
// ranks feasible primitives. With nothing seen between a point and the goal, the cost-to-go is
// exactly the paper's Euclidean distance.
//
// The map: cells of cell_m over the (x, y) box of the vehicle and the goal grown by margin_m
// (re-laid, keeping what was seen, when a new goal needs it); per cell, 32 altitude slices
// covering z_extent_m centred on the altitude at the first goal. A cell is blocked at altitude
// z when it holds a return within band_m of z; the path keeps blocked_radius_m from blocked
// cells (8-connected A*, no corner cutting).

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "arcnav/perception/depth_frame.h"
#include "arcnav/perception/depth_history.h"

namespace arcnav {

struct GuidanceOptions {
  /// false: the paper's cost (Euclidean distance to the goal).
  bool enabled = true;
  double cell_m = 0.25;
  /// The map covers the (x, y) box of the vehicle and the goal grown by this [m].
  double margin_m = 20.0;
  /// Returns within this of the flight altitude block their cell [m]. Less than the collision
  /// radius: a floor or ceiling 0.4–0.6 m away blocks the arcs only near it, and the depth
  /// history decides that (the stall escape closes what the map shows open wrongly).
  double band_m = 0.4;
  /// Altitude span stored per cell, centred on the altitude at the first goal [m].
  double z_extent_m = 8.0;
  /// The path keeps at least this from blocked cells [m]: the vehicle's radius, well below
  /// the collision radius, so that the map does not close a passage the depth history can fly.
  /// Not a configuration key: the planner sets it from vehicle.radius_m.
  double blocked_radius_m = 0.3;
  /// Every pixel_stride-th pixel of every pixel_stride-th row is inserted.
  int pixel_stride = 2;
  /// Returns behind a depth edge are not inserted: a return with a nearer one (by more than
  /// edge_jump_fraction of its depth) within edge_window_px pixels along its row or column.
  /// Stereo mixes foreground and background there (flying pixels, docs/sensing.md), and the
  /// map keeps every return it is given for the whole flight, so the points floating beside
  /// every trunk would close the gaps between them one frame at a time. What is lost is the
  /// background's rim beside each foreground, which its other pixels block anyway; the depth
  /// history, which decides what is feasible, still sees every return. 0 = insert all.
  int edge_window_px = 0;
  double edge_jump_fraction = 0.1;
  /// Returns farther than this [m] are not inserted (0 = all, to the camera's range). Stereo
  /// depth error grows as z² (a D455: 0.27 m RMS at 8 m), so far returns of a floor or a
  /// ceiling scatter into the altitude band and close a tunnel in the map that is open.
  double max_depth_m = 0.0;
  /// The path is searched again at most this often while the map changes [s], and at once
  /// when the map blocks it or the vehicle has left it.
  double replan_period_s = 0.5;
  /// A new path replaces a still-open old one only when shorter by this [m] (no dithering
  /// between two branches of nearly equal length).
  double switch_margin_m = 2.0;
  /// The vehicle has left the path when farther than this from it [m].
  double leave_distance_m = 2.0;
  /// A primitive is taken only when its end lowers the cost-to-go by at least this [m];
  /// when no feasible primitive does (the path turns back, or into a side passage the arcs
  /// cannot reach at speed), the vehicle stops on its verified stop and turns in place
  /// toward the path (ForwardArcOptions::recovery_yaw_rate_radps).
  double min_progress_m = 0.5;
  /// The vehicle slows down (as for the goal, ForwardArcOptions::goal_approach_min_speed_mps)
  /// before a bend of the path out of sight sharper than this [rad], so that its arcs can
  /// take the bend; gentler bends (round a trunk) keep the speed.
  double min_bend_rad = 0.6;
  /// Stall escape: when the vehicle's cost-to-go has not come down by 1 m for this long [s]
  /// (a passage the map shows open but the arcs cannot fly, a bend they cannot take), the
  /// path from 0.75 m to stall_block_m ahead is closed in the map, so that the next path
  /// goes another way. 0 disables.
  double stall_s = 10.0;
  double stall_block_m = 3.0;
  /// Clearing what is seen free (arcnav's; realistic sensing, docs/forward_arc.md "What a real
  /// sensor puts in the map"): at each Update, a cell within this of the vehicle [m] loses a
  /// return of an altitude slice within band when the caller's depth history verifies the
  /// ball about that cell-slice's centre free (radius: half its diagonal, so the ball holds the
  /// whole cell-slice). Stereo's flying pixels float in space that the next frames see through,
  /// and a drifting estimate registers a wall where the vehicle later flies; the map keeps every
  /// return for the whole flight, so without this they close passages that are open. Closures
  /// of the stall escape are kept. 0 = off (the default: every return kept).
  double clear_seen_free_m = 0.0;
  /// The clearing ball grows with the cell's range d from the vehicle by this times d^2 [1/m]:
  /// stereo's depth error grows as d^2 (a D455 at 424x240: sigma = 0.004 d^2, docs/sensing.md),
  /// and a ball narrower than that scatter passes beside a far obstacle's returns. 0 = the
  /// cell-slice's own ball at every range.
  double clear_margin_per_m = 0.0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("enabled", &enabled);
    a->Visit("cell_m", &cell_m);
    a->Visit("margin_m", &margin_m);
    a->Visit("band_m", &band_m);
    a->Visit("z_extent_m", &z_extent_m);
    a->Visit("pixel_stride", &pixel_stride);
    a->Visit("edge_window_px", &edge_window_px);
    a->Visit("edge_jump_fraction", &edge_jump_fraction);
    a->Visit("max_depth_m", &max_depth_m);
    a->Visit("replan_period_s", &replan_period_s);
    a->Visit("switch_margin_m", &switch_margin_m);
    a->Visit("leave_distance_m", &leave_distance_m);
    a->Visit("min_progress_m", &min_progress_m);
    a->Visit("min_bend_rad", &min_bend_rad);
    a->Visit("stall_s", &stall_s);
    a->Visit("stall_block_m", &stall_block_m);
    a->Visit("clear_seen_free_m", &clear_seen_free_m);
    a->Visit("clear_margin_per_m", &clear_margin_per_m);
  }
  void Validate(const std::string& path = "guidance") const;
};

/// Counts for diagnostics.
struct GuidanceStats {
  std::int64_t points_inserted = 0;  ///< returns that fell in the map's box and span
  int blocked_cells = 0;             ///< cells holding a return at the current altitude
  int searches = 0;                  ///< A* runs
  int path_switches = 0;             ///< an open path replaced by a shorter one
  int last_expansions = 0;           ///< cells expanded by the last search
  int stalls = 0;                    ///< times the path ahead was closed by the stall escape
  std::int64_t behind_edges = 0;     ///< returns not inserted: behind a depth edge
  std::int64_t beyond_depth = 0;     ///< returns not inserted: farther than max_depth_m
  std::int64_t cleared_slices = 0;   ///< cell-slices cleared as seen free (clear_seen_free_m)
  int cleared_cells = 0;             ///< cells no longer blocked at the altitude by that
};

class Guidance {
 public:
  explicit Guidance(const GuidanceOptions& options = {});

  /// Forgets the map and the goal.
  void Clear();
  /// Sets the goal; the vehicle is at p_WV. Lays out the map (keeping what was seen where the
  /// new box overlaps the old one). Disabled, only the goal is kept, and every query below
  /// answers as the paper's planner would (no map, no path). Throws InputError on non-finite
  /// input.
  void SetGoal(const Eigen::Vector3d& p_WG, const Eigen::Vector3d& p_WV);
  /// Inserts a validated depth frame's returns (no-op before SetGoal).
  void Insert(const DepthFrame& frame);
  /// Brings the path up to date for a vehicle at p_WV at time t_s. With clear_seen_free_m > 0
  /// and a `history`, first clears the returns near the vehicle whose cell-slice the newest
  /// frame sees and the history verifies free (DepthHistory::IsFree).
  void Update(const Eigen::Vector3d& p_WV, double t_s, const DepthHistory* history = nullptr);

  /// The cost-to-go of p_W: min over visible path points q of |p − q|_xy + L(q), combined
  /// with the altitude difference to the goal as sqrt(c² + Δz²); without a path (disabled,
  /// no goal, vehicle off the map, goal enclosed), the Euclidean distance to the goal.
  double CostToGo(const Eigen::Vector3d& p_W) const;
  /// True when the straight segment a–b (in x, y) crosses no blocked cell (dilated by
  /// blocked_radius_m); the first and last blocked_radius_m + cell_m are ignored, since a
  /// primitive's end or the goal may lie near a wall.
  bool Visible(const Eigen::Vector3d& a_W, const Eigen::Vector3d& b_W) const;

  /// How far along the path p_W sees [m] where the path bends out of sight: the path length
  /// to the last point q before the first one hidden from p_W, when the path turns there by
  /// more than `min_bend_rad` (the direction of the next 2 m of path against q − p_W); at most
  /// `max_length_m` (without a path, seeing the goal, or round a gentle bend: that).
  double SightDistance(const Eigen::Vector3d& p_W, double max_length_m,
                       double min_bend_rad = 0.0) const;

  /// The first path point at least `along_m` along the path (its end when shorter); the goal
  /// without a path.
  Eigen::Vector3d PointAhead(double along_m) const;

  bool has_path() const { return !path_.empty(); }
  /// The current path (x, y of cell centres at the flight altitude, ending at the goal).
  const std::vector<Eigen::Vector3d>& path() const { return path_; }
  /// Path length left from path()[i] to the goal.
  const std::vector<double>& path_remaining() const { return remaining_; }
  /// True when (x, y) of p_W lies in a cell blocked (dilated) at the current altitude.
  bool Blocked(const Eigen::Vector3d& p_W) const;
  /// Centres of the cells holding a return at the current altitude within `radius` of
  /// `centre` (for pictures).
  std::vector<Eigen::Vector2d> BlockedCells(const Eigen::Vector2d& centre, double radius) const;
  double cell_m() const { return options_.cell_m; }
  const GuidanceStats& stats() const { return stats_; }
  const GuidanceOptions& options() const { return options_; }

 private:
  int CellOf(double x, double y) const;  // -1 outside
  Eigen::Vector2d Centre(int cell) const;
  std::uint32_t SliceMask(double z) const;
  void LayOut(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi);
  void RebuildBlocked();
  /// Whether the return at (u, v), depth d, lies behind a depth edge (edge_window_px).
  bool BehindAnEdge(const DepthFrame& frame, int u, int v, float d) const;
  /// Counts a raw cell in (delta 1) or out of (delta -1) the closed counts of its disk.
  void MarkBlocked(int cell, int delta = 1);
  /// clear_seen_free_m: clears the cell-slices within band near p_WV that `history` verifies.
  void ClearSeenFree(const Eigen::Vector3d& p_WV, const DepthHistory& history);
  bool PathOpen() const;
  double DistanceToPath(const Eigen::Vector2d& p, int* nearest) const;
  /// A* from the vehicle's cell to the goal's: the path points, the length left from each,
  /// and its cells. False (all empty) when either end has no open cell or no path exists.
  bool Search(const Eigen::Vector3d& p_WV, std::vector<Eigen::Vector3d>* path,
              std::vector<double>* remaining, std::vector<int>* cells);
  /// Drops the path points before `nearest` (behind the vehicle).
  void DropBehind(int nearest);
  int NearestOpen(int cell) const;
  void Stall(const Eigen::Vector3d& p_WV);

  GuidanceOptions options_;
  bool has_goal_ = false;
  Eigen::Vector3d p_WG_ = Eigen::Vector3d::Zero();
  double z0_ = 0.0;  ///< centre of the altitude span
  // The map.
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();  ///< corner of cell 0
  int nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> slices_;  ///< per cell, one bit per altitude slice with a return
  std::vector<std::uint8_t> raw_;      ///< per cell: a return within band of the altitude
  std::vector<std::uint8_t> stalled_;  ///< per cell: closed by the stall escape (any altitude)
  std::vector<std::uint16_t> closed_;  ///< per cell: number of raw cells within the radius
  std::vector<std::int8_t> disk_dx_, disk_dy_;
  std::uint32_t mask_ = 0;     ///< slices within band of the current altitude
  std::vector<int> new_raw_;   ///< cells that became raw since the last Update
  bool path_blocked_ = false;  ///< a new raw cell closed a path cell
  double last_search_s_ = -1e9;
  bool dirty_ = false;  ///< the map changed since the last search
  // The path.
  std::vector<Eigen::Vector3d> path_;
  std::vector<double> remaining_;
  std::vector<int> path_cells_;
  // A* scratch.
  std::vector<float> g_;
  std::vector<int> parent_;
  std::vector<std::uint32_t> visit_stamp_;
  std::uint32_t stamp_ = 0;
  /// Scratch of CostToGo (a Guidance is used from one thread, like its planner).
  mutable std::vector<std::pair<double, int>> cost_keys_;
  double best_cost_ = 0.0;  ///< lowest cost-to-go of the vehicle since the last stall check
  double best_t_s_ = 0.0;
  GuidanceStats stats_;
};

}  // namespace arcnav
