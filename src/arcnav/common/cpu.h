#pragma once

// Compiling a hot loop for several x86-64 ISA levels and picking one at run time.
//
// A dispatched function is a body marked ARCNAV_ALWAYS_INLINE, called from one thin function
// per ISA level (the baseline, and `__attribute__((target("avx2")))` and so on); each copy of
// the body, and of every helper it calls that is marked the same, is vectorised for its own
// level. The caller picks a copy once per process from CpuHasAvx2() / CpuHasAvx512().
// Examples: StereoDepthModel's passes (sim/sensing.cc), the depth history's pyramid
// (perception/depth_history.cc).

// Inlines a helper into each compiled variant of a dispatched function.
#define ARCNAV_ALWAYS_INLINE inline __attribute__((always_inline))

namespace arcnav {

/// Whether this CPU runs AVX2 code (decided once per process).
bool CpuHasAvx2();
/// Whether this CPU runs AVX-512 F, BW, DQ and VL code (decided once per process).
bool CpuHasAvx512();

}  // namespace arcnav
