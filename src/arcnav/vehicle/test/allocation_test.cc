// The physics step and the rate loop run 1000 times per simulated second: they must not touch
// the heap. This binary replaces the global operator new to count allocations (kept apart from
// vehicle_test so the replacement affects nothing else).

#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "arcnav/vehicle/controller.h"
#include "arcnav/vehicle/quadrotor.h"

namespace {
std::atomic<long long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace arcnav {
namespace {

TEST(VehicleAllocationTest, FlightLoopDoesNotAllocate) {
  const VehicleParams vp;
  Quadrotor quad(vp.quadrotor, QuadrotorState::Hover(vp.quadrotor, Eigen::Vector3d(0, 0, 2), 0));
  CascadedController ctrl(vp.quadrotor, vp.controller);
  FlatState ref = FlatState::Hover(Eigen::Vector3d(3, -2, 4), 1.0);
  ref.j_W = Eigen::Vector3d(0.5, 0.2, 0.0);
  const long long before = g_allocations.load();
  for (int k = 0; k < 2000; ++k) {
    if (k % 10 == 0) ctrl.UpdateOuter(quad.state(), ref);
    quad.Step(1e-3, ctrl.RotorCommands(quad.state()));
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  // The counter itself works.
  int* volatile probe = new int(1);
  delete probe;
  EXPECT_EQ(g_allocations.load() - before, 1);
  EXPECT_GT(ctrl.diagnostics().outer_updates, 0);
}

}  // namespace
}  // namespace arcnav
