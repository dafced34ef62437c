#include "arcnav/scene/depth_png.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "arcnav/common/png.h"

namespace arcnav {

std::array<std::uint8_t, 3> DepthFalseColour(float depth_m, float max_m) {
  if (depth_m <= 0.0f) return {0, 0, 0};
  const float s = std::clamp(depth_m / max_m, 0.0f, 1.0f);
  auto ramp = [](float x) { return static_cast<std::uint8_t>(255.0f * std::clamp(x, 0.0f, 1.0f)); };
  return {ramp(1.5f - std::abs(4.0f * s - 1.0f)), ramp(1.5f - std::abs(4.0f * s - 2.0f)),
          ramp(1.5f - std::abs(4.0f * s - 3.0f))};
}

void WriteDepthPngMillimetres(const std::string& path, const DepthFrame& frame) {
  std::vector<std::uint16_t> mm(frame.depth_m.size());
  for (std::size_t i = 0; i < mm.size(); ++i) {
    mm[i] = static_cast<std::uint16_t>(std::lround(frame.depth_m[i] * 1000.0f));
  }
  WritePngGray16(path, frame.intrinsics.width_px, frame.intrinsics.height_px, mm);
}

void WriteDepthPreviewPng(const std::string& path, const DepthFrame& frame) {
  std::vector<std::uint8_t> rgb(frame.depth_m.size() * 3);
  const float max_m = static_cast<float>(frame.intrinsics.max_range_m);
  for (std::size_t i = 0; i < frame.depth_m.size(); ++i) {
    const auto c = DepthFalseColour(frame.depth_m[i], max_m);
    for (int k = 0; k < 3; ++k) rgb[3 * i + k] = c[k];
  }
  WritePngRgb8(path, frame.intrinsics.width_px, frame.intrinsics.height_px, rgb);
}

}  // namespace arcnav
