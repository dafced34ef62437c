#pragma once
// Seeded random flat states and commands shared by the primitives tests.

#include <cmath>
#include <numbers>
#include <random>

#include "arcnav/common/flat_state.h"
#include "arcnav/primitives/forward_arc.h"

namespace arcnav::test {

inline double Uniform(std::mt19937_64* rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(*rng);
}

inline Eigen::Vector3d UniformVector(std::mt19937_64* rng, double half_width) {
  return {Uniform(rng, -half_width, half_width), Uniform(rng, -half_width, half_width),
          Uniform(rng, -half_width, half_width)};
}

/// An arbitrary (not necessarily dynamically plausible) finite flat state.
inline FlatState RandomState(std::mt19937_64* rng) {
  FlatState s;
  s.p_W = UniformVector(rng, 10.0);
  s.v_W = UniformVector(rng, 4.0);
  s.a_W = UniformVector(rng, 4.0);
  s.j_W = UniformVector(rng, 10.0);
  s.s_W = UniformVector(rng, 20.0);
  s.yaw = Uniform(rng, -std::numbers::pi, std::numbers::pi);
  s.yaw_rate = Uniform(rng, -1.5, 1.5);
  s.yaw_acc = Uniform(rng, -3.0, 3.0);
  return s;
}

inline ArcCommand RandomCommand(std::mt19937_64* rng) {
  return {Uniform(rng, 0.5, 6.0), Uniform(rng, -1.0, 1.0), Uniform(rng, -1.5, 1.5)};
}

/// max |x − y| / (1 + |y|) over components.
inline double RelErr(const Eigen::Vector3d& x, const Eigen::Vector3d& y) {
  return ((x - y).array().abs() / (1.0 + y.array().abs())).maxCoeff();
}
inline double RelErr(double x, double y) { return std::abs(x - y) / (1.0 + std::abs(y)); }

}  // namespace arcnav::test
