#include "arcnav/sim/sgm_depth.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "arcnav/common/check.h"
#include "arcnav/sim/sensing_hash.h"

namespace arcnav {
namespace {

using sensing_hash::SplitMix64;
using sensing_hash::UnitUniform;

// The IR images are rendered out to this range [m] (beyond: nothing, grey 0), from this one
// (the ray caster's near limit; nearer than any camera's min_range_m).
constexpr double kIrMaxRange_m = 100.0;
constexpr double kIrMinRange_m = 0.02;

// The left imager at `s` × the resolution: pixel centres of the fine grid at s·u + (s − 1)/2
// for the coarse pixel u, so that an s × s block of fine pixels tiles each coarse one. No depth
// step, the IR render's range.
DepthCameraOptions FineCamera(const DepthCameraOptions& camera, int s) {
  DepthCameraOptions o = camera;
  CameraIntrinsics& k = o.intrinsics;
  k.width_px *= s;
  k.height_px *= s;
  k.fx_px *= s;
  k.fy_px *= s;
  k.cx_px = s * k.cx_px + 0.5 * (s - 1);
  k.cy_px = s * k.cy_px + 0.5 * (s - 1);
  k.min_range_m = kIrMinRange_m;
  k.max_range_m = kIrMaxRange_m;
  o.quantization_m = 0.0;
  return o;
}

int OpenCvMode(SgbmMode mode) {
  switch (mode) {
    case SgbmMode::kSgbm:
      return cv::StereoSGBM::MODE_SGBM;
    case SgbmMode::kHh:
      return cv::StereoSGBM::MODE_HH;
    case SgbmMode::kSgbm3Way:
      return cv::StereoSGBM::MODE_SGBM_3WAY;
    case SgbmMode::kHh4:
      return cv::StereoSGBM::MODE_HH4;
  }
  ARCNAV_DEMAND(false, "unknown SgbmMode");
  return 0;
}

// A lattice value in [−1, 1] for integer coordinates and an octave.
double LatticeValue(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t key) {
  std::uint64_t h = SplitMix64(key ^ static_cast<std::uint64_t>(x));
  h = SplitMix64(h ^ static_cast<std::uint64_t>(y));
  h = SplitMix64(h ^ static_cast<std::uint64_t>(z));
  return 2.0 * UnitUniform(h) - 1.0;
}

// Value noise: the lattice values trilinearly blended with a smoothstep.
double ValueNoise(const Eigen::Vector3d& p, std::uint64_t key) {
  const Eigen::Vector3d f = p.array().floor();
  const Eigen::Vector3d t = p - f;
  const Eigen::Vector3d w = t.array() * t.array() * (3.0 - 2.0 * t.array());
  const auto x0 = static_cast<std::int64_t>(f.x()), y0 = static_cast<std::int64_t>(f.y()),
             z0 = static_cast<std::int64_t>(f.z());
  double sum = 0.0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = c >> 2;
    const double weight =
        (dx ? w.x() : 1.0 - w.x()) * (dy ? w.y() : 1.0 - w.y()) * (dz ? w.z() : 1.0 - w.z());
    sum += weight * LatticeValue(x0 + dx, y0 + dy, z0 + dz, key);
  }
  return sum;
}

// The surface texture T(p_W) ∈ [−1, 1]: two octaves of value noise, features of `scale_m`.
double Texture(const Eigen::Vector3d& p_W, double scale_m) {
  const Eigen::Vector3d q = p_W / scale_m;
  return (ValueNoise(q, 0x7E47E1ULL) + 0.5 * ValueNoise(2.03 * q, 0x7E47E2ULL)) / 1.5;
}

// A unit Gaussian from a 64-bit hash (Box–Muller on its two halves).
double GaussianOf(std::uint64_t h) {
  const double u1 = (static_cast<double>(h >> 32) + 1.0) * 0x1.0p-32;  // (0, 1]
  const double u2 = static_cast<double>(h & 0xFFFFFFFFULL) * 0x1.0p-32;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace

SgmDepthModel::SgmDepthModel(const SgmOptions& options, const DepthCameraOptions& camera,
                             double baseline_m, std::uint64_t seed)
    : options_(options),
      camera_(camera),
      baseline_m_(baseline_m),
      seed_(SplitMix64(seed ^ 0x56D1A9E3C4B2F10FULL)),
      hi_camera_((options.Validate(), camera.Validate(),
                  FineCamera(camera, std::clamp(options.supersample, 1, 4)))) {
  CheckInRange("sensing.depth.baseline_m", baseline_m, 1e-3, 1.0);
  const MatcherOptions& m = options_.matcher;
  const int block2 = m.block_size_px * m.block_size_px;
  matcher_ = cv::StereoSGBM::create(0, m.num_disparities, m.block_size_px, m.p1_per_pixel * block2,
                                    m.p2_per_pixel * block2, m.disp12_max_diff_px, m.pre_filter_cap,
                                    m.uniqueness_ratio, m.speckle_window_px, m.speckle_range_px,
                                    OpenCvMode(m.mode));
}

SgmDepthModel::~SgmDepthModel() = default;

double SgmDepthModel::DotPattern(double u_px, double v_px) const {
  const ProjectorOptions& p = options_.projector;
  const double pitch = p.dot_pitch_px;
  const double inv_two_sigma2 = 1.0 / (2.0 * p.dot_sigma_px * p.dot_sigma_px);
  const double reach2 = 9.0 * p.dot_sigma_px * p.dot_sigma_px;  // 3σ
  const auto i0 = static_cast<std::int64_t>(std::floor(u_px / pitch));
  const auto j0 = static_cast<std::int64_t>(std::floor(v_px / pitch));
  const std::uint64_t key = SplitMix64(p.seed ^ 0xD07D07D07ULL);
  double sum = 0.0;
  for (std::int64_t j = j0 - 1; j <= j0 + 1; ++j) {
    for (std::int64_t i = i0 - 1; i <= i0 + 1; ++i) {
      const std::uint64_t h = SplitMix64(SplitMix64(key ^ static_cast<std::uint64_t>(i)) ^
                                         static_cast<std::uint64_t>(j));
      if (static_cast<double>(h >> 40) * 0x1.0p-24 >= p.dot_probability) continue;
      // The dot's centre: uniform in the inner 70 % of its cell.
      const double cu =
          (static_cast<double>(i) + 0.15 + 0.7 * ((h >> 20) & 0xFFFFF) * 0x1.0p-20) * pitch;
      const double cv = (static_cast<double>(j) + 0.15 + 0.7 * (h & 0xFFFFF) * 0x1.0p-20) * pitch;
      const double r2 = (u_px - cu) * (u_px - cu) + (v_px - cv) * (v_px - cv);
      if (r2 < reach2) sum += std::exp(-r2 * inv_two_sigma2);
    }
  }
  return sum;
}

void SgmDepthModel::Shade(const DepthFrame& rendered, bool right, const DepthFrame& left,
                          std::vector<float>* grey_hi) const {
  const CameraIntrinsics& kh = rendered.intrinsics;  // the fine grid
  const CameraIntrinsics& k = camera_.intrinsics;    // the projector's (the depth image's)
  const int W = kh.width_px, H = kh.height_px;
  grey_hi->assign(static_cast<std::size_t>(W) * H, 0.0f);
  const Eigen::Isometry3d& X_WL = left.X_WC;
  const Eigen::Vector3d p_LC(right ? baseline_m_ : 0.0, 0.0, 0.0);  // this imager in L
  const ProjectorOptions& proj = options_.projector;
  const bool texture = options_.texture_contrast > 0.0;
  for (int t = 0; t < H; ++t) {
    for (int s = 0; s < W; ++s) {
      const float z = rendered.Depth(s, t);
      if (z <= 0.0f) continue;  // nothing within the IR render's range: black
      const Eigen::Vector3d p_L = kh.BackProject(s, t, z) + p_LC;
      double grey = options_.ambient_grey;
      if (texture) {
        grey *= 1.0 + options_.texture_contrast * Texture(X_WL * p_L, options_.texture_scale_m);
      }
      if (proj.enabled && p_L.z() > 0.0) {
        bool lit = true;
        if (right) {
          // The projector sits at the left imager's centre: it lights what the left imager
          // sees. A point the left render has a nearer surface in front of is in its shadow.
          const Eigen::Vector2d st = kh.Project(p_L);
          const int sl = static_cast<int>(std::lround(st.x()));
          const int tl = static_cast<int>(std::lround(st.y()));
          if (sl >= 0 && sl < W && tl >= 0 && tl < H) {
            const float zl = left.Depth(sl, tl);
            lit = zl <= 0.0f || p_L.z() <= zl + 0.01 + 0.01 * p_L.z();
          }
        }
        if (lit) {
          const Eigen::Vector2d uv = k.Project(p_L);
          grey += proj.power_grey_at_1m * DotPattern(uv.x(), uv.y()) / p_L.squaredNorm();
        }
      }
      (*grey_hi)[static_cast<std::size_t>(t) * W + s] = static_cast<float>(grey);
    }
  }
}

IrStereoPair SgmDepthModel::RenderPair(const Scene& scene, const Eigen::Isometry3d& X_WB,
                                       long long frame_index) const {
  // The right imager's body pose: X_WC · (baseline along x_C) = X_WB' · X_BC.
  const Eigen::Isometry3d& X_BC = hi_camera_.X_BC();
  const Eigen::Isometry3d X_WB_right =
      X_WB * X_BC * Eigen::Translation3d(baseline_m_, 0.0, 0.0) * X_BC.inverse();
  const DepthFrame left = hi_camera_.Render(scene, X_WB, 0);
  const DepthFrame right = hi_camera_.Render(scene, X_WB_right, 0);

  const int S = hi_camera_.options().intrinsics.width_px / camera_.intrinsics.width_px;
  const int w = camera_.intrinsics.width_px, h = camera_.intrinsics.height_px;
  const std::uint64_t frame_key =
      SplitMix64(seed_ ^ SplitMix64(static_cast<std::uint64_t>(frame_index)));
  IrStereoPair pair;
  std::vector<float> grey_hi;
  for (int imager = 0; imager < 2; ++imager) {
    Shade(imager == 0 ? left : right, imager == 1, left, &grey_hi);
    IrImage& out = imager == 0 ? pair.left : pair.right;
    out.width_px = w;
    out.height_px = h;
    out.grey.resize(static_cast<std::size_t>(w) * h);
    const std::uint64_t key = SplitMix64(frame_key ^ (imager == 0 ? 0x1EF7ULL : 0x819E7ULL));
    const int W = w * S;
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        double sum = 0.0;
        for (int dt = 0; dt < S; ++dt) {
          for (int ds = 0; ds < S; ++ds) {
            sum += grey_hi[static_cast<std::size_t>(v * S + dt) * W + (u * S + ds)];
          }
        }
        const std::size_t i = static_cast<std::size_t>(v) * w + u;
        double g = sum / (S * S);
        if (options_.noise_rms_grey > 0.0) {
          g += options_.noise_rms_grey * GaussianOf(SplitMix64(key ^ i));
        }
        out.grey[i] = static_cast<std::uint8_t>(std::clamp(std::lround(g), 0L, 255L));
      }
    }
  }
  return pair;
}

void SgmDepthModel::Match(const IrStereoPair& pair, DepthFrame* frame) {
  const CameraIntrinsics& k = camera_.intrinsics;
  const int w = k.width_px, h = k.height_px;
  ARCNAV_THROW_UNLESS(pair.left.width_px == w && pair.left.height_px == h &&
                          pair.right.width_px == w && pair.right.height_px == h &&
                          pair.left.grey.size() == static_cast<std::size_t>(w) * h &&
                          pair.right.grey.size() == pair.left.grey.size(),
                      "SgmDepthModel::Match: the pair is not " << w << "x" << h);
  const int pad = options_.matcher.num_disparities;
  cv::Mat left(h, w + pad, CV_8U, cv::Scalar(0)), right(h, w + pad, CV_8U, cv::Scalar(0));
  for (int v = 0; v < h; ++v) {
    std::copy_n(pair.left.grey.data() + static_cast<std::size_t>(v) * w, w, left.ptr(v) + pad);
    std::copy_n(pair.right.grey.data() + static_cast<std::size_t>(v) * w, w, right.ptr(v) + pad);
  }
  cv::Mat disparity;  // CV_16S, 16 × d; (minDisparity − 1) · 16 = −16 where there is none
  matcher_->compute(left, right, disparity);
  ARCNAV_DEMAND(disparity.type() == CV_16S, "StereoSGBM returned a non-CV_16S disparity");

  frame->intrinsics = k;
  frame->depth_m.assign(static_cast<std::size_t>(w) * h, 0.0f);
  frame->beyond_range.assign(static_cast<std::size_t>(w) * h, 0);
  const double fB = k.fx_px * baseline_m_;
  const double q = camera_.quantization_m;
  bool any_beyond = false;
  for (int v = 0; v < h; ++v) {
    const std::int16_t* row = disparity.ptr<std::int16_t>(v) + pad;
    for (int u = 0; u < w; ++u) {
      if (row[u] <= 0) continue;
      double z = fB * 16.0 / row[u];
      if (q > 0.0) z = std::round(z / q) * q;
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      if (z >= k.min_range_m && z <= k.max_range_m) {
        frame->depth_m[i] = static_cast<float>(z);
      } else if (z > k.max_range_m) {
        frame->beyond_range[i] = 1;  // a match beyond the range: a return the range cuts off
        any_beyond = true;
      }
    }
  }
  if (!any_beyond) frame->beyond_range.clear();
}

DepthFrame SgmDepthModel::Sense(const Scene& scene, const Eigen::Isometry3d& X_WB, TimeNs stamp_ns,
                                long long frame_index) {
  DepthFrame frame;
  frame.X_WC = X_WB * hi_camera_.X_BC();
  frame.stamp_ns = stamp_ns;
  Match(RenderPair(scene, X_WB, frame_index), &frame);
  return frame;
}

}  // namespace arcnav
