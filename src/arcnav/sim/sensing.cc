#include "arcnav/sim/sensing.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>

#include "arcnav/common/check.h"
#include "arcnav/common/cpu.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/sim/sensing_hash.h"

namespace arcnav {
namespace {

// A disparity drop below this [px] left by the opening is the curvature of a smooth surface (a
// trunk's rounded front), not a lost structure: such pixels keep their own disparity.
constexpr float kThinToleranceDisparityPx = 0.25f;

using sensing_hash::Hash32;
using sensing_hash::SplitMix64;
using sensing_hash::UnitUniform;

// A unit-RMS, zero-mean draw from the four bytes of a hash: an Irwin–Hall sum of four
// uniforms, close to a Gaussian (bounded at ±3.45σ, kurtosis 2.7 instead of 3) and made of
// shifts, masks and adds only, so the noise pass vectorises (a table lookup would be a gather,
// which is slow on CPUs with the gather data sampling mitigation).
ARCNAV_ALWAYS_INLINE float UnitNoise(std::uint32_t h) {
  // A byte is uniform on 0..255: mean 127.5, variance (256² − 1) / 12; four of them.
  constexpr float kScale = 0.0067658f;  // 1 / sqrt(4 · 5461.25)
  const std::uint32_t sum = (h & 0xFFu) + ((h >> 8) & 0xFFu) + ((h >> 16) & 0xFFu) + (h >> 24);
  return (static_cast<float>(static_cast<int>(sum)) - 510.0f) * kScale;
}

inline Eigen::Matrix3d YawRotation(double yaw) {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// The passes of the stereo model over one image row, each a branch-free loop over contiguous
// floats that the compiler vectorises. The model streams the image row by row through them, so
// that its working set stays in the caches (one pass per step over whole images was bound by
// memory traffic).

// A flat-window opening (erosion, then dilation, width w) of one line of n samples:
// out[i] = max_{j<w} min_{l<w} a[clamp(i - j + l)]. Removes peaks narrower than w, keeps
// plateaus at least w wide, ramps and steps exactly. `e` (n samples) holds the erosion. kW > 0
// fixes w at compile time (one fused loop per half, w loads each); kW = 0 takes the runtime w.
// Either way every sample is the same sequence of std::min, then of std::max (l, j ascending).
template <int kW>
ARCNAV_ALWAYS_INLINE void OpenLine(const float* a, int n, int w_runtime, float* e, float* out) {
  const int w = kW > 0 ? kW : w_runtime;
  const int inner = std::max(n - (w - 1), 0);
  // a, e and out are distinct rows: no dependence between iterations.
#pragma GCC ivdep
  for (int u = 0; u < inner; ++u) {
    float m = a[u];
    for (int l = 1; l < w; ++l) m = std::min(m, a[u + l]);
    e[u] = m;
  }
  for (int u = inner; u < n; ++u) {
    float m = a[u];
    for (int l = 1; l < w; ++l) m = std::min(m, a[std::min(u + l, n - 1)]);
    e[u] = m;
  }
  const int lead = std::min(w - 1, n);
  for (int u = 0; u < lead; ++u) {
    float m = e[u];
    for (int j = 1; j < w; ++j) m = std::max(m, e[std::max(u - j, 0)]);
    out[u] = m;
  }
#pragma GCC ivdep
  for (int u = lead; u < n; ++u) {
    float m = e[u];
    for (int j = 1; j < w; ++j) m = std::max(m, e[u - j]);
    out[u] = m;
  }
}

// The thin-structure pass: the opening of the disparity image d (width × height) along rows
// (into o), then along columns, and the loss test of every pixel against it: what the opening
// lowered by more than the tolerance is lost (replaced by the opening, the background around
// it), and also invalid if `to_invalid` is 1. The column erosion of row v is over rows
// v..v+w−1 (clamped) into e_col's row v; the dilation of row v over the erosions of rows
// v−w+1..v (computed already); `row_a` is a row of scratch.
template <int kW>
ARCNAV_ALWAYS_INLINE void ThinPass(int w_runtime, int width, int height, float to_invalid, float* d,
                                   float* o, float* e_col, float* row_a, float* invalid) {
  const int w = kW > 0 ? kW : w_runtime;
  const std::size_t W = static_cast<std::size_t>(width);
  for (int v = 0; v < height; ++v) OpenLine<kW>(d + v * W, width, w, row_a, o + v * W);
  constexpr int kMaxW = kW > 0 ? kW : 1;
  for (int v = 0; v < height; ++v) {
    float* e = e_col + v * W;
    const float* below[kMaxW];  // rows v..v+w−1 of the row opening (clamped), kW > 0
    const float* above[kMaxW];  // the erosions of rows v..v−w+1 (clamped), kW > 0
    for (int l = 0; l < kMaxW; ++l) {
      below[l] = o + std::min(v + l, height - 1) * W;
      above[l] = e_col + std::max(v - l, 0) * W;
    }
    // The arrays are distinct (d, o, e_col, invalid): no dependence between iterations.
#pragma GCC ivdep
    for (int u = 0; u < width; ++u) {
      float m = o[v * W + u];
      if constexpr (kW > 0) {
        for (int l = 1; l < kW; ++l) m = std::min(m, below[l][u]);
      } else {
        for (int l = 1; l < w; ++l) m = std::min(m, o[std::min(v + l, height - 1) * W + u]);
      }
      e[u] = m;
    }
    float* dv = d + v * W;
    float* iv = invalid + v * W;
#pragma GCC ivdep
    for (int u = 0; u < width; ++u) {
      float opened = e[u];
      if constexpr (kW > 0) {
        for (int j = 1; j < kW; ++j) opened = std::max(opened, above[j][u]);
      } else {
        for (int j = 1; j < w; ++j) opened = std::max(opened, e_col[std::max(v - j, 0) * W + u]);
      }
      const float lost = dv[u] - opened > kThinToleranceDisparityPx ? 1.0f : 0.0f;
      iv[u] = std::max(iv[u], lost * to_invalid);
      dv[u] += lost * (opened - dv[u]);
    }
  }
}

// ThinPass with w fixed at compile time when it is 2..kMaxFixed, with the runtime width
// otherwise.
template <int kMaxFixed>
ARCNAV_ALWAYS_INLINE void ThinPassDispatch(int w, int width, int height, float to_invalid, float* d,
                                           float* o, float* e_col, float* row_a, float* invalid) {
  if constexpr (kMaxFixed < 2) {
    ThinPass<0>(w, width, height, to_invalid, d, o, e_col, row_a, invalid);
  } else if (w == kMaxFixed) {
    ThinPass<kMaxFixed>(w, width, height, to_invalid, d, o, e_col, row_a, invalid);
  } else {
    ThinPassDispatch<kMaxFixed - 1>(w, width, height, to_invalid, d, o, e_col, row_a, invalid);
  }
}

// The occlusion of one row of n disparities d (0: no return) into `invalid`. A pixel at column
// u with disparity d[u] is matched at x[u] = u − d[u] in the right image: when x[u] exceeds
// m[u], the least x[u'] of the pixels to its right (u' > u), a nearer surface to its right
// hides it from the right imager (the band left of a foreground's left edge is
// f·B·(1/z_near − 1/z_far) px wide); x[u] < 0 falls left of the right image. m is a suffix
// minimum, computed by doubling (window L: the least of x[u+1..u+L]) over two rows of scratch,
// y and t, so that every pass vectorises. A window of the row's largest disparity suffices: a
// pixel farther right, u' > u + max d, has x[u'] > u >= x[u], so it never decides the test.
ARCNAV_ALWAYS_INLINE void OcclusionRow(const float* d, int n, float* y, float* t, float* invalid) {
  // The largest disparity, as integers: the bits of non-negative floats are ordered as their
  // values, and an integer maximum vectorises (a float one needs -ffinite-math-only).
  std::int32_t d_max_bits = 0;
  for (int u = 0; u < n; ++u) d_max_bits = std::max(d_max_bits, std::bit_cast<std::int32_t>(d[u]));
  const float d_max = std::bit_cast<float>(d_max_bits);
  for (int u = 0; u + 1 < n; ++u) y[u] = static_cast<float>(u + 1) - d[u + 1];
  if (n > 0) y[n - 1] = std::numeric_limits<float>::infinity();
  for (int L = 1; static_cast<float>(L) < d_max && L < n; L *= 2) {
    for (int u = 0; u < n - L; ++u) t[u] = std::min(y[u], y[u + L]);
    for (int u = std::max(n - L, 0); u < n; ++u) t[u] = y[u];
    std::swap(y, t);
  }
  for (int u = 0; u < n; ++u) {
    const float x = static_cast<float>(u) - d[u];
    invalid[u] = (d[u] > 0.0f) & ((x > y[u]) | (x < 0.0f)) ? 1.0f : 0.0f;
  }
}

// Noise, quantization, the search range, dropouts and the range limits of one row: z[u] from
// the disparity d[u] of pixel i0 + u.
struct NoisePass {
  float sigma, step, inv_step, max_d, p0, dp_per_m, min_z, max_z, fB;
  std::uint32_t key_noise, key_dropout;
};

template <bool kQuantize>
ARCNAV_ALWAYS_INLINE void NoiseRowImpl(const NoisePass& p, const float* d, const float* invalid,
                                       int n, std::uint32_t i0, float* z) {
  const NoisePass q = p;  // locals: no aliasing with the arrays
  for (int u = 0; u < n; ++u) {
    const std::uint32_t i = i0 + static_cast<std::uint32_t>(u);
    const std::uint32_t h = Hash32(i ^ q.key_noise);
    const std::uint32_t g = Hash32(i ^ q.key_dropout);
    const bool had_return = d[u] > 0.0f;
    float di = d[u] + q.sigma * UnitNoise(h);
    // Round to the nearest step (an int conversion: nearbyint is a library call without
    // SSE4.1); a disparity that rounds to 0 or below is invalid anyway.
    if constexpr (kQuantize) {
      di = static_cast<float>(static_cast<int>(di * q.inv_step + 0.5f)) * q.step;
    }
    const float zi = q.fB / (di > 0.0f ? di : 1.0f);
    const float p_drop = q.p0 + q.dp_per_m * zi;
    const float u01 = static_cast<float>(static_cast<int>(g >> 8)) * 0x1.0p-24f;
    // Bitwise &: no short-circuit branches, so the loop vectorises.
    const bool ok = (invalid[u] == 0.0f) & had_return & (di > 0.0f) & (di <= q.max_d) &
                    (zi >= q.min_z) & (zi <= q.max_z) & (u01 >= p_drop);
    z[u] = ok ? zi : 0.0f;
  }
}

ARCNAV_ALWAYS_INLINE void NoiseRow(const NoisePass& q, const float* d, const float* invalid, int n,
                                   std::uint32_t i0, float* z) {
  if (q.step > 0.0f) {
    NoiseRowImpl<true>(q, d, invalid, n, i0, z);
  } else {
    NoiseRowImpl<false>(q, d, invalid, n, i0, z);
  }
}

}  // namespace

const char* ToString(SensingMode mode) {
  return mode == SensingMode::kRealistic ? "realistic" : "ideal";
}

SensingMode ParseSensingMode(const std::string& text, const std::string& what) {
  if (text == "ideal") return SensingMode::kIdeal;
  if (text == "realistic") return SensingMode::kRealistic;
  throw InputError(what + ": '" + text + "' is not one of {ideal, realistic}");
}

void StereoDepthOptions::Validate(const std::string& path) const {
  ARCNAV_THROW_UNLESS(model == DepthModelKind::kFast || model == DepthModelKind::kSgm,
                      path << ".model: unknown value");
  CheckInRange(path + ".baseline_m", baseline_m, 1e-3, 1.0);
  CheckInRange(path + ".subpixel_rms_px", subpixel_rms_px, 0.0, 5.0);
  CheckInRange(path + ".disparity_step_px", disparity_step_px, 0.0, 1.0);
  CheckInRange(path + ".max_disparity_px", max_disparity_px, 1.0, 1e4);
  CheckInRange(path + ".flying_pixel_probability", flying_pixel_probability, 0.0, 1.0);
  CheckInRange(path + ".edge_jump_px", edge_jump_px, 0.0, 1e4);
  CheckInRange(path + ".dropout_probability", dropout_probability, 0.0, 1.0);
  CheckInRange(path + ".dropout_probability_at_max_range", dropout_probability_at_max_range, 0.0,
               1.0);
}

void ThinStructureOptions::Validate(const std::string& path) const {
  ARCNAV_THROW_UNLESS(min_width_px >= 1 && min_width_px <= 32,
                      path << ".min_width_px: must be in [1, 32], got " << min_width_px);
  ARCNAV_THROW_UNLESS(
      replacement == ThinReplacement::kBackground || replacement == ThinReplacement::kInvalid,
      path << ".replacement: unknown value");
}

void ProjectorOptions::Validate(const std::string& path) const {
  CheckInRange(path + ".dot_pitch_px", dot_pitch_px, 1.0, 100.0);
  CheckInRange(path + ".dot_probability", dot_probability, 0.0, 1.0);
  // A dot wider than a third of the pitch would reach beyond the neighbouring cells the
  // renderer sums over.
  CheckInRange(path + ".dot_sigma_px", dot_sigma_px, 0.05, dot_pitch_px / 3.0);
  CheckInRange(path + ".power_grey_at_1m", power_grey_at_1m, 0.0, 1e5);
}

void MatcherOptions::Validate(const std::string& path) const {
  ARCNAV_THROW_UNLESS(block_size_px >= 1 && block_size_px <= 11 && block_size_px % 2 == 1,
                      path << ".block_size_px: must be odd and in [1, 11], got " << block_size_px);
  ARCNAV_THROW_UNLESS(
      num_disparities >= 16 && num_disparities <= 256 && num_disparities % 16 == 0,
      path << ".num_disparities: must be a multiple of 16 in [16, 256], got " << num_disparities);
  CheckAtLeast(path + ".p1_per_pixel", p1_per_pixel, 0);
  ARCNAV_THROW_UNLESS(p2_per_pixel > p1_per_pixel, path << ".p2_per_pixel: must exceed "
                                                        << "p1_per_pixel (" << p1_per_pixel
                                                        << "), got " << p2_per_pixel);
  ARCNAV_THROW_UNLESS(
      disp12_max_diff_px >= -1 && disp12_max_diff_px <= 256,
      path << ".disp12_max_diff_px: must be in [-1, 256], got " << disp12_max_diff_px);
  ARCNAV_THROW_UNLESS(uniqueness_ratio >= 0 && uniqueness_ratio <= 100,
                      path << ".uniqueness_ratio: must be in [0, 100], got " << uniqueness_ratio);
  ARCNAV_THROW_UNLESS(
      speckle_window_px >= 0 && speckle_window_px <= 100000,
      path << ".speckle_window_px: must be in [0, 100000], got " << speckle_window_px);
  ARCNAV_THROW_UNLESS(speckle_range_px >= 0 && speckle_range_px <= 256,
                      path << ".speckle_range_px: must be in [0, 256], got " << speckle_range_px);
  ARCNAV_THROW_UNLESS(pre_filter_cap >= 1 && pre_filter_cap <= 63,
                      path << ".pre_filter_cap: must be in [1, 63], got " << pre_filter_cap);
  ARCNAV_THROW_UNLESS(mode == SgbmMode::kSgbm || mode == SgbmMode::kHh ||
                          mode == SgbmMode::kSgbm3Way || mode == SgbmMode::kHh4,
                      path << ".mode: unknown value");
}

void SgmOptions::Validate(const std::string& path) const {
  projector.Validate(path + ".projector");
  CheckInRange(path + ".ambient_grey", ambient_grey, 0.0, 255.0);
  CheckInRange(path + ".texture_contrast", texture_contrast, 0.0, 1.0);
  CheckInRange(path + ".texture_scale_m", texture_scale_m, 1e-3, 10.0);
  CheckInRange(path + ".noise_rms_grey", noise_rms_grey, 0.0, 100.0);
  ARCNAV_THROW_UNLESS(supersample >= 1 && supersample <= 4,
                      path << ".supersample: must be in [1, 4], got " << supersample);
  matcher.Validate(path + ".matcher");
}

void OdometryErrorOptions::Validate(const std::string& path) const {
  CheckInRange(path + ".scale_error_rms", scale_error_rms, 0.0, 0.5);
  CheckInRange(path + ".position_random_walk_m_per_sqrt_m", position_random_walk_m_per_sqrt_m, 0.0,
               10.0);
  CheckInRange(path + ".position_random_walk_m_per_sqrt_s", position_random_walk_m_per_sqrt_s, 0.0,
               10.0);
  CheckInRange(path + ".vertical_factor", vertical_factor, 0.0, 100.0);
  CheckInRange(path + ".yaw_random_walk_rad_per_sqrt_m", yaw_random_walk_rad_per_sqrt_m, 0.0, 1.0);
  CheckInRange(path + ".yaw_random_walk_rad_per_sqrt_s", yaw_random_walk_rad_per_sqrt_s, 0.0, 1.0);
  CheckInRange(path + ".stop_speed_mps", stop_speed_mps, 0.0, 10.0);
  CheckInRange(path + ".altitude_step_rate_hz", altitude_step_rate_hz, 0.0, 100.0);
  CheckInRange(path + ".altitude_step_m", altitude_step_m, 0.0, 100.0);
  CheckInRange(path + ".jitter_position_m", jitter_position_m, 0.0, 10.0);
  CheckInRange(path + ".jitter_yaw_rad", jitter_yaw_rad, 0.0, 1.0);
  CheckInRange(path + ".jitter_velocity_mps", jitter_velocity_mps, 0.0, 10.0);
  CheckInRange(path + ".latency_s", latency_s, 0.0, 1.0);
}

void SensingOptions::Validate(const std::string& path) const {
  ARCNAV_THROW_UNLESS(mode == SensingMode::kIdeal || mode == SensingMode::kRealistic,
                      path << ".mode: unknown value");
  depth.Validate(path + ".depth");
  thin_structure.Validate(path + ".thin_structure");
  sgm.Validate(path + ".sgm");
  odometry.Validate(path + ".odometry");
}

std::uint64_t SensingSeed(std::uint64_t seed, int pair, int run) {
  // A fixed tag keeps this stream apart from the start perturbation's (same three inputs).
  std::uint64_t h = SplitMix64(seed ^ 0x5E4517A6DEC0DE18ULL);
  h = SplitMix64(h ^ static_cast<std::uint64_t>(static_cast<std::uint32_t>(pair)));
  return SplitMix64(h ^ (static_cast<std::uint64_t>(static_cast<std::uint32_t>(run)) << 32));
}

// ---- The stereo depth model ---------------------------------------------------------------

StereoDepthModel::StereoDepthModel(const StereoDepthOptions& depth,
                                   const ThinStructureOptions& thin, std::uint64_t seed)
    : depth_(depth), thin_(thin), seed_(SplitMix64(seed ^ 0xD3E97F1A2B3C4D5EULL)) {
  depth_.Validate();
  thin_.Validate();
}

namespace {

// The arguments of one compiled variant of the model (below).
struct StereoModelCall {
  const StereoDepthOptions* depth;
  const ThinStructureOptions* thin;
  std::uint64_t seed;
  long long frame_index;
  const std::uint8_t* beyond_in;  // the frame's flags before the model, or nullptr
  DepthFrame* frame;
  std::vector<float>*disparity, *opened, *scratch, *invalid;
  std::uint64_t flag_key;    // the flags' dropout draw
  double p_drop;             // its probability
  std::uint8_t* beyond_out;  // the surviving flags (n), when beyond_in is not nullptr
};

// The model's passes (StereoDepthModel::Apply), compiled three times: for the baseline x86-64,
// for AVX2 (eight lanes and native 32-bit multiplies for the hashes) and for AVX-512 (sixteen
// lanes), dispatched once per process by __builtin_cpu_supports. Every pass is elementwise or
// a running minimum or maximum, and GCC's "avx2" and "avx512f" targets have no FMA, so every
// variant computes the same bits on any machine
// (StereoDepthModel.VectorVariantsGiveTheSameBitsAsTheDefault). The body and the helpers it
// calls are always inlined so that each variant vectorises its own copy of every loop.
ARCNAV_ALWAYS_INLINE void ApplyStereoPasses(const StereoDepthOptions& depth,
                                            const ThinStructureOptions& thin, std::uint64_t seed,
                                            long long frame_index, const std::uint8_t* beyond,
                                            DepthFrame* frame, std::vector<float>* disparity,
                                            std::vector<float>* opened, std::vector<float>* scratch,
                                            std::vector<float>* invalid_mask) {
  const CameraIntrinsics& k = frame->intrinsics;
  const int width = k.width_px, height = k.height_px;
  const std::size_t n = static_cast<std::size_t>(width) * height;
  ARCNAV_THROW_UNLESS(frame->depth_m.size() == n, "StereoDepthModel: frame size "
                                                      << frame->depth_m.size() << " != " << width
                                                      << "x" << height);
  const std::size_t W = static_cast<std::size_t>(width);
  disparity->resize(n);
  opened->resize(n);
  scratch->resize(n + 3 * W);
  invalid_mask->resize(n);
  float* z = frame->depth_m.data();
  float* d = disparity->data();
  float* o = opened->data();
  float* e_col = scratch->data();  // the column erosion, whole rows
  float* row_a = e_col + n;        // three row buffers
  float* row_b = row_a + W;
  float* row_c = row_b + W;
  float* invalid = invalid_mask->data();
  const float fB = static_cast<float>(k.fx_px * depth.baseline_m);
  const float min_z = static_cast<float>(k.min_range_m), max_z = static_cast<float>(k.max_range_m);

  // Disparity of the rendered (true) surface; 0 where nothing was rendered (no return). A
  // pixel flagged beyond the range (`beyond`, when the frame has flags) is matched as a surface
  // at 1.5 × the range. Every z[i] is written below, so z is only read here.
  const auto disparity_of = [fB](float zi) {
    const float q = fB / (zi > 0.0f ? zi : 1.0f);
    return zi > 0.0f ? q : 0.0f;
  };
  if (beyond != nullptr) {
    const float far_z = static_cast<float>(1.5 * k.max_range_m);
    for (std::size_t i = 0; i < n; ++i) d[i] = disparity_of(beyond[i] != 0 ? far_z : z[i]);
  } else {
    for (std::size_t i = 0; i < n; ++i) d[i] = disparity_of(z[i]);
  }

  if (depth.enabled && depth.occlusion) {
    for (int v = 0; v < height; ++v) {
      OcclusionRow(d + v * W, width, row_a, row_b, invalid + v * W);
    }
  } else {
    std::fill(invalid, invalid + n, 0.0f);
  }

  // Thin structure: open along rows, then along columns; what the opening lowered by more than
  // the tolerance is lost (replaced by the opening: the background around it).
  if (thin.enabled && thin.min_width_px > 1) {
    const float to_invalid = thin.replacement == ThinReplacement::kInvalid ? 1.0f : 0.0f;
    // A fixed width compiles into fused loops (ThinPass); others take the runtime width.
    ThinPassDispatch<6>(thin.min_width_px, width, height, to_invalid, d, o, e_col, row_a, invalid);
  }

  if (!depth.enabled) {
    for (std::size_t i = 0; i < n; ++i) {
      const float zi = fB / (d[i] > 0.0f ? d[i] : 1.0f);
      const bool ok = (invalid[i] == 0.0f) & (d[i] > 0.0f) & (zi >= min_z) & (zi <= max_z);
      z[i] = ok ? zi : 0.0f;
    }
    return;
  }

  const std::uint64_t key = SplitMix64(seed ^ SplitMix64(static_cast<std::uint64_t>(frame_index)));
  NoisePass q;
  q.sigma = static_cast<float>(depth.subpixel_rms_px);
  q.step = static_cast<float>(depth.disparity_step_px);
  q.inv_step = q.step > 0.0f ? 1.0f / q.step : 0.0f;
  q.max_d = static_cast<float>(depth.max_disparity_px);
  q.p0 = static_cast<float>(depth.dropout_probability);
  q.dp_per_m = static_cast<float>(
      (depth.dropout_probability_at_max_range - depth.dropout_probability) / k.max_range_m);
  q.min_z = min_z;
  q.max_z = max_z;
  q.fB = fB;
  q.key_noise = static_cast<std::uint32_t>(key);
  q.key_dropout = static_cast<std::uint32_t>(SplitMix64(key));
  const std::uint32_t key_flying = static_cast<std::uint32_t>(key >> 32);

  // Flying pixels: a pixel whose disparity differs from a 4-neighbour's (both with a return)
  // by more than the edge jump takes, with the given probability, a uniform mix of the two
  // (the neighbour of the largest difference; a neighbour outside the image is the pixel
  // itself: no difference). Then the noise, row by row; `d` is read unmixed throughout.
  const bool flying = depth.flying_pixel_probability > 0.0;
  const float jump = static_cast<float>(depth.edge_jump_px);
  const std::uint32_t threshold =
      static_cast<std::uint32_t>(std::min(depth.flying_pixel_probability, 1.0) * 4294967295.0);
  for (int v = 0; v < height; ++v) {
    const float* c = d + v * W;
    const float* row = c;
    if (flying) {
      const float* up = v > 0 ? c - W : c;
      const float* down = v + 1 < height ? c + W : c;
      float* best = row_a;
      float* other = row_b;
      const auto consider = [](float di, float dj, float* b, float* x) {
        const float diff = std::abs(dj - di);
        const bool take = (dj > 0.0f) & (diff > *b);
        *b = take ? diff : *b;
        *x = take ? dj : *x;
      };
      const auto at = [&](int u, int left, int right) {
        const float di = c[u];
        float b = 0.0f, x = di;
        consider(di, c[left], &b, &x);
        consider(di, c[right], &b, &x);
        consider(di, up[u], &b, &x);
        consider(di, down[u], &b, &x);
        best[u] = di > 0.0f ? b : 0.0f;
        other[u] = x;
      };
      at(0, 0, std::min(1, width - 1));
      for (int u = 1; u + 1 < width; ++u) at(u, u - 1, u + 1);
      if (width > 1) at(width - 1, width - 2, width - 1);
      // The mix, branch-free (a draw for every pixel; only those beyond the jump use it).
      float* mixed = row_c;
      const std::uint32_t i0 = static_cast<std::uint32_t>(v * W);
      for (int u = 0; u < width; ++u) {
        const std::uint32_t h = Hash32((i0 + static_cast<std::uint32_t>(u)) ^ key_flying);
        const bool fly = (best[u] > jump) & (Hash32(h) <= threshold);
        const float t = static_cast<float>(static_cast<int>(h >> 8)) * 0x1.0p-24f;
        mixed[u] = fly ? c[u] + t * (other[u] - c[u]) : c[u];
      }
      row = mixed;
    }
    NoiseRow(q, row, invalid + v * W, width, static_cast<std::uint32_t>(v * W), z + v * W);
  }
}

// The flags that survive the model (`out`, n pixels): flagged in `in`, valid in the matcher's
// passes, no return within range, and not dropped: a draw of its own, kept where
// UnitUniform(SplitMix64(key ^ i)) >= p_drop, in the exact integer form
// (SplitMix64(key ^ i) >> 11) >= ceil(p_drop · 2⁵³) so that the loop vectorises. Returns
// whether any flag survives.
ARCNAV_ALWAYS_INLINE bool SurvivingFlags(const std::uint8_t* in, const float* invalid,
                                         const float* z, std::size_t n, std::uint64_t key,
                                         double p_drop, std::uint8_t* out) {
  std::uint8_t any = 0;
  if (p_drop > 0.0) {
    const auto threshold = static_cast<std::uint64_t>(std::ceil(std::min(p_drop, 1.0) * 0x1.0p53));
    for (std::size_t i = 0; i < n; ++i) {
      const bool kept = (SplitMix64(key ^ i) >> 11) >= threshold;
      const auto f =
          static_cast<std::uint8_t>((in[i] != 0) & (invalid[i] == 0.0f) & (z[i] == 0.0f) & kept);
      out[i] = f;
      any |= f;
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const auto f =
          static_cast<std::uint8_t>((in[i] != 0) & (invalid[i] == 0.0f) & (z[i] == 0.0f));
      out[i] = f;
      any |= f;
    }
  }
  return any != 0;
}

// One compiled variant of the model: the passes, then (when the frame had beyond-range flags)
// the flags that survive them; returns whether any does.
ARCNAV_ALWAYS_INLINE bool ApplyStereoModelBody(const StereoModelCall& c) {
  ApplyStereoPasses(*c.depth, *c.thin, c.seed, c.frame_index, c.beyond_in, c.frame, c.disparity,
                    c.opened, c.scratch, c.invalid);
  if (c.beyond_in == nullptr) return false;
  return SurvivingFlags(c.beyond_in, c.invalid->data(), c.frame->depth_m.data(),
                        c.frame->depth_m.size(), c.flag_key, c.p_drop, c.beyond_out);
}

bool ApplyStereoModelDefault(const StereoModelCall& c) { return ApplyStereoModelBody(c); }

__attribute__((target("avx2"))) bool ApplyStereoModelAvx2(const StereoModelCall& c) {
  return ApplyStereoModelBody(c);
}

// Sixteen lanes, native 64-bit multiplies for the flags' hash; the 512-bit vectors are
// preferred (GCC's generic tuning would otherwise keep 256-bit ones).
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl,prefer-vector-width=512"))) bool
ApplyStereoModelAvx512(const StereoModelCall& c) {
  return ApplyStereoModelBody(c);
}

}  // namespace

const char* ToString(StereoDepthModel::Isa isa) {
  switch (isa) {
    case StereoDepthModel::Isa::kDefault:
      return "x86-64";
    case StereoDepthModel::Isa::kAvx2:
      return "avx2";
    case StereoDepthModel::Isa::kAvx512:
      return "avx512";
  }
  return "?";
}

StereoDepthModel::Isa StereoDepthModel::DispatchedIsa() {
  return CpuHasAvx512() ? Isa::kAvx512 : CpuHasAvx2() ? Isa::kAvx2 : Isa::kDefault;
}

bool StereoDepthModel::Supports(Isa isa) {
  switch (isa) {
    case Isa::kDefault:
      return true;
    case Isa::kAvx2:
      return CpuHasAvx2();
    case Isa::kAvx512:
      return CpuHasAvx512();
  }
  return false;
}

void StereoDepthModel::Apply(long long frame_index, DepthFrame* frame) {
  ApplyWith(DispatchedIsa(), frame_index, frame);
}

void StereoDepthModel::ApplyWith(Isa isa, long long frame_index, DepthFrame* frame) {
  ARCNAV_THROW_UNLESS(Supports(isa), "StereoDepthModel: this CPU has no " << ToString(isa));
  beyond_in_.swap(frame->beyond_range);
  frame->beyond_range.clear();
  const std::size_t n = frame->depth_m.size();
  const bool far = !beyond_in_.empty();
  ARCNAV_THROW_UNLESS(
      !far || beyond_in_.size() == n,
      "StereoDepthModel: " << beyond_in_.size() << " beyond-range flags for " << n << " pixels");
  if (far) frame->beyond_range.resize(n);
  StereoModelCall call;
  call.depth = &depth_;
  call.thin = &thin_;
  call.seed = seed_;
  call.frame_index = frame_index;
  call.beyond_in = far ? beyond_in_.data() : nullptr;
  call.frame = frame;
  call.disparity = &disparity_;
  call.opened = &opened_;
  call.scratch = &scratch_;
  call.invalid = &invalid_;
  // The surviving flags' dropouts: at the far range's probability when depth is enabled.
  call.flag_key =
      SplitMix64(seed_ ^ 0xBE70ADULL ^ SplitMix64(static_cast<std::uint64_t>(frame_index)));
  call.p_drop = depth_.enabled ? depth_.dropout_probability_at_max_range : 0.0;
  call.beyond_out = far ? frame->beyond_range.data() : nullptr;
  const auto apply = isa == Isa::kAvx512 ? ApplyStereoModelAvx512
                     : isa == Isa::kAvx2 ? ApplyStereoModelAvx2
                                         : ApplyStereoModelDefault;
  if (!apply(call)) frame->beyond_range.clear();
}

// ---- The odometry error model -------------------------------------------------------------

OdometryErrorModel::OdometryErrorModel(const OdometryErrorOptions& options, std::uint64_t seed,
                                       const QuadrotorState& start)
    : options_(options), last_p_W_(start.p_WB), latency_ns_(FromSeconds(options.latency_s)) {
  options_.Validate();
  std::uint64_t s = seed ^ 0x0D0E7A1C5EEDULL;
  for (auto& word : rng_state_) word = s = SplitMix64(s);
  scale_error_ = options_.scale_error_rms * Gaussian();
}

double OdometryErrorModel::Gaussian() {
  // xoshiro256** (Blackman and Vigna), then Box–Muller on two portable uniforms.
  const auto next = [this]() {
    std::uint64_t* s = rng_state_;
    const std::uint64_t result = std::rotl(s[1] * 5, 7) * 9;
    const std::uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = std::rotl(s[3], 45);
    return result;
  };
  const double u1 = 1.0 - UnitUniform(next());  // (0, 1]
  const double u2 = UnitUniform(next());
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

void OdometryErrorModel::Update(TimeNs t_ns, const QuadrotorState& truth) {
  ARCNAV_THROW_UNLESS(t_ns >= last_t_ns_, "odometry model: time went backwards");
  const OdometryErrorOptions& o = options_;
  const double dt = ToSeconds(t_ns - last_t_ns_);
  const Eigen::Vector3d dp = truth.p_WB - last_p_W_;
  const double ds = dp.norm();
  // The same number of draws at every update, whatever the branches below take.
  double g[12];
  for (double& x : g) x = Gaussian();
  const double walk_h =
      std::sqrt(o.position_random_walk_m_per_sqrt_m * o.position_random_walk_m_per_sqrt_m * ds +
                o.position_random_walk_m_per_sqrt_s * o.position_random_walk_m_per_sqrt_s * dt);
  e_W_ += (YawRotation(yaw_error_rad_) - Eigen::Matrix3d::Identity()) * dp + scale_error_ * dp;
  e_W_ += walk_h * Eigen::Vector3d(g[0], g[1], o.vertical_factor * g[2]);
  yaw_error_rad_ +=
      std::sqrt(o.yaw_random_walk_rad_per_sqrt_m * o.yaw_random_walk_rad_per_sqrt_m * ds +
                o.yaw_random_walk_rad_per_sqrt_s * o.yaw_random_walk_rad_per_sqrt_s * dt) *
      g[3];
  // An altitude step while stopped: probability rate·dt this tick (a Poisson process for
  // dt ≪ 1 / rate), from a uniform made of a Gaussian draw's CDF.
  if (truth.v_WB.norm() < o.stop_speed_mps && o.altitude_step_rate_hz > 0.0) {
    const double u = 0.5 * std::erfc(-g[4] / std::numbers::sqrt2);
    if (u < o.altitude_step_rate_hz * dt) e_W_.z() += o.altitude_step_m * g[5];
  }
  jitter_p_W_ = o.jitter_position_m * Eigen::Vector3d(g[6], g[7], g[8]);
  jitter_v_W_ = o.jitter_velocity_mps * Eigen::Vector3d(g[9], g[10], g[11]);
  jitter_yaw_rad_ = o.jitter_yaw_rad * Gaussian();
  last_t_ns_ = t_ns;
  last_p_W_ = truth.p_WB;

  const double error_m = (e_W_ + jitter_p_W_).norm();
  stats_.max_m = std::max(stats_.max_m, error_m);
  error_sum_m_ += error_m;
  ++stats_.samples;
  stats_.mean_m = error_sum_m_ / static_cast<double>(stats_.samples);
  stats_.final_m = error_m;

  if (latency_ns_ > 0) {
    history_.push_back(ToOdometry(Estimate(truth), t_ns));
    while (history_.size() >= 2 && history_[1].stamp_ns <= t_ns - latency_ns_) {
      history_.pop_front();
    }
  }
}

QuadrotorState OdometryErrorModel::Estimate(const QuadrotorState& truth) const {
  QuadrotorState s = truth;
  s.p_WB = truth.p_WB + e_W_ + jitter_p_W_;
  s.v_WB = (1.0 + scale_error_) * (YawRotation(yaw_error_rad_) * truth.v_WB) + jitter_v_W_;
  s.q_WB = Eigen::Quaterniond(
               Eigen::AngleAxisd(yaw_error_rad_ + jitter_yaw_rad_, Eigen::Vector3d::UnitZ())) *
           truth.q_WB;
  s.q_WB.normalize();
  return s;
}

Eigen::Isometry3d OdometryErrorModel::EstimatePose(const Eigen::Isometry3d& X_WB) const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = YawRotation(yaw_error_rad_ + jitter_yaw_rad_) * X_WB.linear();
  X.translation() = X_WB.translation() + e_W_ + jitter_p_W_;
  return X;
}

Odometry OdometryErrorModel::Observe(TimeNs now_ns, const QuadrotorState& truth) const {
  if (latency_ns_ == 0 || history_.empty()) return ToOdometry(Estimate(truth), now_ns);
  const TimeNs wanted = now_ns - latency_ns_;
  const Odometry* best = &history_.front();
  for (const Odometry& o : history_) {
    if (o.stamp_ns <= wanted) best = &o;
  }
  return *best;
}

}  // namespace arcnav
