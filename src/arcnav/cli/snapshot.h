#pragma once
// Pictures of single Forward-Arc planning rounds, like the bottom row of the paper's
// forest-flight figure: the library over the depth image and from above, infeasible red,
// feasible blue, selected yellow, its stop cyan.

#include <string>

#include "arcnav/perception/depth_frame.h"
#include "arcnav/planning/forward_arc_planner.h"

namespace arcnav::cli {

/// Writes dir/round_NNNN.csv (kind,index,verdict,selected,t_s,x,y,z: samples of every primitive
/// and of the selected primitive's stop), dir/round_NNNN.json (camera intrinsics, X_WC, takeover
/// state) and dir/round_NNNN_depth.png (16-bit mm) for the planner's last round.
/// Returns the base path dir/round_NNNN.
std::string WriteSnapshot(const std::string& dir, int round, const ForwardArcPlanner& planner,
                          const DepthFrame& newest);

}  // namespace arcnav::cli
