#pragma once
// Pictures of single planning rounds, like the bottom row of the paper's forest-flight figure:
// the round's candidates (Forward-Arc: the library) over the depth image and from above,
// infeasible red, feasible blue, selected yellow, its stop cyan. Drawn from the planner's
// generic round view, so any planner that keeps its candidates can be drawn.

#include <string>

#include "arcnav/perception/depth_frame.h"
#include "arcnav/planning/planner.h"

namespace arcnav::cli {

/// Writes dir/round_NNNN.csv (kind,index,verdict,selected,t_s,x,y,z: samples of every
/// candidate and of the selected one's stop), dir/round_NNNN.json (camera intrinsics, X_WC,
/// takeover state, pass, counts, guidance) and dir/round_NNNN_depth.png (16-bit mm) for
/// `round` (a planner's last_round() with details kept). Returns the base path dir/round_NNNN.
std::string WriteSnapshot(const std::string& dir, int index, const RoundView& round,
                          const DepthFrame& newest);

}  // namespace arcnav::cli
