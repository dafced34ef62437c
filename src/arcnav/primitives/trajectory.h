#pragma once
// A reference trajectory evaluable at any time for the whole flat state (DESIGN §2).

#include "arcnav/common/flat_state.h"

namespace arcnav {

/// A trajectory over local time [0, duration_s()]. Evaluate clamps t to that interval, so
/// evaluating past the end returns the end state (for a stop: at rest).
class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual double duration_s() const = 0;
  virtual FlatState Evaluate(double t_s) const = 0;
};

}  // namespace arcnav
