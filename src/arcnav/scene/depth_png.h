#pragma once
// Depth frames as pictures: 16-bit millimetre PNGs (what a RealSense driver writes) and a
// false-colour preview (blue far to red near, black = no return).

#include <string>

#include "arcnav/perception/depth_frame.h"

namespace arcnav {

/// Writes the frame as a 16-bit grayscale PNG of millimetres (0 = no return).
void WriteDepthPngMillimetres(const std::string& path, const DepthFrame& frame);

/// Writes a false-colour RGB preview, scaled to the frame's max range.
void WriteDepthPreviewPng(const std::string& path, const DepthFrame& frame);

}  // namespace arcnav
