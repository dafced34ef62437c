#pragma once
// Minimal PNG files through libpng: 16-bit grayscale (depth images in millimetres, the
// RealSense 16UC1 convention), 8-bit RGB (previews) and 8-bit palette images in memory
// (the replay page's depth thumbnails). Errors throw InputError naming the file.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace arcnav {

/// Writes a 16-bit grayscale PNG, row-major `pixels` of width x height samples.
void WritePngGray16(const std::string& path, int width, int height,
                    const std::vector<std::uint16_t>& pixels);

/// Writes an 8-bit RGB PNG, row-major interleaved `rgb` of width x height x 3 bytes.
void WritePngRgb8(const std::string& path, int width, int height,
                  const std::vector<std::uint8_t>& rgb);

/// An 8-bit palette PNG in memory: row-major `indices` of width x height into `palette` (RGB,
/// 1 to 256 entries). Throws InputError on a size mismatch or an index beyond the palette.
std::string EncodePngPalette8(int width, int height, const std::vector<std::uint8_t>& indices,
                              const std::vector<std::array<std::uint8_t, 3>>& palette);

/// A 16-bit grayscale image read back.
struct Gray16Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint16_t> pixels;
};

/// Reads a 16-bit grayscale PNG (exact samples, no gamma conversion). Throws InputError on a
/// missing file, a bad PNG, or another pixel format.
Gray16Image ReadPngGray16(const std::string& path);

}  // namespace arcnav
