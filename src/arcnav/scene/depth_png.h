#pragma once
// Depth frames as pictures: 16-bit millimetre PNGs (what a RealSense driver writes) and a
// false-colour preview (blue far to red near, black = no return).

#include <array>
#include <cstdint>
#include <string>

#include "arcnav/perception/depth_frame.h"

namespace arcnav {

/// The preview's colour of a depth: dark red near, through yellow, green and cyan, to dark
/// blue at max_m and beyond; black for 0 (no return).
std::array<std::uint8_t, 3> DepthFalseColour(float depth_m, float max_m);

/// Writes the frame as a 16-bit grayscale PNG of millimetres (0 = no return).
void WriteDepthPngMillimetres(const std::string& path, const DepthFrame& frame);

/// Writes a false-colour RGB preview, scaled to the frame's max range.
void WriteDepthPreviewPng(const std::string& path, const DepthFrame& frame);

}  // namespace arcnav
