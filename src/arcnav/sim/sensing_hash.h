#pragma once
// Counter hashes shared by the sensing models (sensing.cc, sgm_depth.cc): every random number
// of a frame is a hash of (seed, frame index, pixel, ...), so a frame never depends on the
// frames before it and a trial's sensing is the same on any machine. Internal to sim/.

#include <cstdint>

namespace arcnav::sensing_hash {

/// SplitMix64's finaliser (Steele, Lea, Flood 2014): a 64-bit mix with full avalanche.
inline std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/// A 32-bit integer hash with good avalanche (Wellons' lowbias32): one per pixel and frame.
inline std::uint32_t Hash32(std::uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

/// A uniform double in [0, 1) from the top 53 bits.
inline double UnitUniform(std::uint64_t bits) {
  return static_cast<double>(bits >> 11) * 0x1.0p-53;
}

}  // namespace arcnav::sensing_hash
