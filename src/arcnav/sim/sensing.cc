#include "arcnav/sim/sensing.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {
namespace {

// A disparity drop below this [px] left by the opening is the curvature of a smooth surface (a
// trunk's rounded front), not a lost structure: such pixels keep their own disparity.
constexpr float kThinToleranceDisparityPx = 0.25f;

std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// A 32-bit integer hash with good avalanche (Wellons' lowbias32): one per pixel and frame.
inline std::uint32_t Hash32(std::uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

double UnitUniform(std::uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }

// Φ⁻¹((k + 1/2) / 4096) for k = 0..4095, scaled to unit RMS: a standard normal draw from 12
// random bits. Truncated at ±3.5σ, which a depth error model does not miss.
constexpr int kGaussianBits = 12;
const std::array<float, 1 << kGaussianBits>& GaussianTable() {
  static const std::array<float, 1 << kGaussianBits> table = [] {
    std::array<float, 1 << kGaussianBits> t{};
    constexpr int n = 1 << kGaussianBits;
    std::array<double, n> x{};
    double sum_sq = 0.0;
    for (int k = 0; k < n; ++k) {
      const double p = (k + 0.5) / n;
      // Invert Φ(x) = erfc(−x/√2)/2 by bisection (monotone, exact to double precision).
      double lo = -10.0, hi = 10.0;
      for (int it = 0; it < 200 && hi - lo > 1e-15; ++it) {
        const double mid = 0.5 * (lo + hi);
        (0.5 * std::erfc(-mid / std::numbers::sqrt2) < p ? lo : hi) = mid;
      }
      x[k] = 0.5 * (lo + hi);
      sum_sq += x[k] * x[k];
    }
    const double scale = 1.0 / std::sqrt(sum_sq / n);
    for (int k = 0; k < n; ++k) t[k] = static_cast<float>(x[k] * scale);
    return t;
  }();
  return table;
}

inline Eigen::Matrix3d YawRotation(double yaw) {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// One line (stride `step` between its n samples) of a flat-window erosion then dilation of
// width w (a morphological opening): out[i] = max_{j<w} min_{l<w} in[clamp(i - j + l)].
// Removes peaks narrower than w, keeps plateaus at least w wide, ramps and steps exactly.
void OpenLine(const float* in, int n, std::ptrdiff_t step, int w, float* tmp, float* out) {
  for (int i = 0; i < n; ++i) {
    float e = in[i * step];
    for (int l = 1; l < w; ++l) e = std::min(e, in[std::min(i + l, n - 1) * step]);
    tmp[i] = e;
  }
  for (int i = 0; i < n; ++i) {
    float o = tmp[i];
    for (int j = 1; j < w; ++j) o = std::max(o, tmp[std::max(i - j, 0)]);
    out[i * step] = o;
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
  GaussianTable();  // built once, before any frame
}

void StereoDepthModel::Apply(long long frame_index, DepthFrame* frame) {
  const CameraIntrinsics& k = frame->intrinsics;
  const int width = k.width_px, height = k.height_px;
  const std::size_t n = static_cast<std::size_t>(width) * height;
  ARCNAV_THROW_UNLESS(frame->depth_m.size() == n, "StereoDepthModel: frame size "
                                                      << frame->depth_m.size() << " != " << width
                                                      << "x" << height);
  disparity_.resize(n);
  opened_.resize(n);
  invalid_.assign(n, 0);
  scratch_.resize(static_cast<std::size_t>(std::max(width, height)));
  float* z = frame->depth_m.data();
  float* d = disparity_.data();
  std::uint8_t* invalid = invalid_.data();
  const float fB = static_cast<float>(k.fx_px * depth_.baseline_m);

  // Disparity of the rendered (true) surface; 0 where nothing was rendered (no return).
  for (std::size_t i = 0; i < n; ++i) d[i] = z[i] > 0.0f ? fB / z[i] : 0.0f;

  if (depth_.enabled && depth_.occlusion) {
    // A pixel at column u with disparity d is matched at u − d in the right image. Scanning
    // right to left, m is the least u' − d' of the pixels to its right: when u − d > m a
    // nearer surface to its right hides it from the right imager (the band left of a
    // foreground's left edge is f·B·(1/z_near − 1/z_far) px wide), and u − d < 0 falls left of
    // the right image.
    for (int v = 0; v < height; ++v) {
      const float* row = d + static_cast<std::size_t>(v) * width;
      std::uint8_t* out = invalid + static_cast<std::size_t>(v) * width;
      float m = std::numeric_limits<float>::infinity();
      for (int u = width - 1; u >= 0; --u) {
        const float x = static_cast<float>(u) - row[u];
        out[u] = static_cast<std::uint8_t>(row[u] > 0.0f && (x > m || x < 0.0f));
        m = std::min(m, x);
      }
    }
  }

  // Thin structure: open along rows, then along columns; what the opening lowered by more than
  // the tolerance is lost.
  if (thin_.enabled && thin_.min_width_px > 1) {
    const int w = thin_.min_width_px;
    std::copy(d, d + n, opened_.data());
    float* o = opened_.data();
    for (int v = 0; v < height; ++v) {
      float* row = o + static_cast<std::size_t>(v) * width;
      OpenLine(row, width, 1, w, scratch_.data(), row);
    }
    for (int u = 0; u < width; ++u) OpenLine(o + u, height, width, w, scratch_.data(), o + u);
    const bool to_invalid = thin_.replacement == ThinReplacement::kInvalid;
    for (std::size_t i = 0; i < n; ++i) {
      if (d[i] - o[i] > kThinToleranceDisparityPx) {
        if (to_invalid) invalid[i] = 1;
        d[i] = o[i];
      }
    }
  }

  if (!depth_.enabled) {
    for (std::size_t i = 0; i < n; ++i) {
      const float zi = (invalid[i] || d[i] <= 0.0f) ? 0.0f : fB / d[i];
      z[i] = (zi >= k.min_range_m && zi <= k.max_range_m) ? zi : 0.0f;
    }
    return;
  }

  const std::uint64_t key = SplitMix64(seed_ ^ SplitMix64(static_cast<std::uint64_t>(frame_index)));
  const std::uint32_t key_pixel = static_cast<std::uint32_t>(key);
  const std::uint32_t key_flying = static_cast<std::uint32_t>(key >> 32);

  // Flying pixels: a pixel whose disparity differs from a 4-neighbour's (both with a return)
  // by more than the edge jump takes, with the given probability, a uniform mix of the two.
  // `opened_` holds the disparities before mixing, so neighbours are read unmixed.
  if (depth_.flying_pixel_probability > 0.0) {
    std::copy(d, d + n, opened_.data());
    const float* before = opened_.data();
    const float jump = static_cast<float>(depth_.edge_jump_px);
    const std::uint32_t threshold =
        static_cast<std::uint32_t>(std::min(depth_.flying_pixel_probability, 1.0) * 4294967295.0);
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * width + u;
        const float di = before[i];
        if (di <= 0.0f) continue;
        float best = 0.0f, other = di;
        const auto consider = [&](std::size_t j) {
          const float dj = before[j];
          const float diff = std::abs(dj - di);
          if (dj > 0.0f && diff > best) {
            best = diff;
            other = dj;
          }
        };
        if (u > 0) consider(i - 1);
        if (u + 1 < width) consider(i + 1);
        if (v > 0) consider(i - width);
        if (v + 1 < height) consider(i + width);
        if (best <= jump) continue;
        const std::uint32_t h = Hash32(static_cast<std::uint32_t>(i) ^ key_flying);
        if (Hash32(h) > threshold) continue;
        const float t = static_cast<float>(h >> 8) * 0x1.0p-24f;
        d[i] = di + t * (other - di);
      }
    }
  }

  // Noise, quantization, search range, dropouts, range limits.
  const auto& gauss = GaussianTable();
  const float sigma = static_cast<float>(depth_.subpixel_rms_px);
  const float step = static_cast<float>(depth_.disparity_step_px);
  const float inv_step = step > 0.0f ? 1.0f / step : 0.0f;
  const float max_d = static_cast<float>(depth_.max_disparity_px);
  const float p0 = static_cast<float>(depth_.dropout_probability);
  const float dp_per_m = static_cast<float>(
      (depth_.dropout_probability_at_max_range - depth_.dropout_probability) / k.max_range_m);
  const float min_z = static_cast<float>(k.min_range_m), max_z = static_cast<float>(k.max_range_m);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t h = Hash32(static_cast<std::uint32_t>(i) ^ key_pixel);
    float di = d[i] + sigma * gauss[h >> (32 - kGaussianBits)];
    // Round to the nearest step (an int conversion: nearbyint is a library call without
    // SSE4.1); a disparity that rounds to 0 or below is invalid anyway.
    if (step > 0.0f) di = static_cast<float>(static_cast<int>(di * inv_step + 0.5f)) * step;
    const float zi = fB / di;
    const float p_drop = p0 + dp_per_m * zi;
    const float u01 = static_cast<float>(h & 0xFFFFFu) * 0x1.0p-20f;
    const bool ok = invalid[i] == 0 && d[i] > 0.0f && di > 0.0f && di <= max_d && zi >= min_z &&
                    zi <= max_z && u01 >= p_drop;
    z[i] = ok ? zi : 0.0f;
  }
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
