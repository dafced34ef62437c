#pragma once
// The high-fidelity stereo mode (sensing.depth.model: sgm; docs/sensing.md): what a D455's
// matcher makes of the IR images of a frame, to check that the fast model (StereoDepthModel,
// sim/sensing.h) is no kinder than real stereo. Not real-time (tens of ms per frame).
//
// The pair: the left imager is the depth camera (its pose X_WC and intrinsics), the right one
// sits baseline_m along +x_C with the same intrinsics and orientation (a rectified pair). Both
// are rendered with the simulator's ray caster (scene/depth_camera.h) at `supersample` × the
// resolution; each sample's surface point p_C gives its grey level
//
//   grey = ambient_grey · (1 + texture_contrast · T(p_W)) + power_grey_at_1m · D(p_P) / |p_P|²
//
// with T a two-octave value noise on the world point (the scenes' own texture, which they do
// not carry; 0 by default), D the projector's dot pattern at the point's projection p_P into
// the projector (at the left camera's centre, with the depth image's intrinsics; 0 where the
// left camera, hence the projector, does not see the point: its shadow). The samples are
// box-filtered to the output resolution, a seeded Gaussian sensor noise is added and the
// result rounded to 8 bits (saturating at 255). Nothing is rendered beyond 100 m: grey 0 plus
// noise there (the sky).
//
// The match: cv::StereoSGBM (OpenCV 4.6) over images padded on the left by num_disparities
// columns of black (OpenCV leaves its first num_disparities columns unmatched; the pad makes
// the left strip invalid only where the match would fall left of the right image, as on a
// D4xx), disparity in 1/16 px; z = f·B / d, 0 (invalid) where the matcher reports none or z is
// outside the camera's [min_range_m, max_range_m]; then the camera's depth step.
//
// Determinism: the pattern is fixed by projector.seed; the noise is a counter hash of (seed,
// frame index, imager, pixel); OpenCV's SGBM is deterministic. Not thread-safe (the matcher's
// buffers); one per simulator.

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "arcnav/common/time.h"
#include "arcnav/perception/depth_camera_options.h"
#include "arcnav/perception/depth_frame.h"
#include "arcnav/scene/depth_camera.h"
#include "arcnav/scene/scene.h"
#include "arcnav/sim/sensing.h"

namespace cv {
class StereoSGBM;
}

namespace arcnav {

/// An 8-bit IR image, row-major, width × height.
struct IrImage {
  int width_px = 0;
  int height_px = 0;
  std::vector<std::uint8_t> grey;
  std::uint8_t At(int u, int v) const { return grey[static_cast<std::size_t>(v) * width_px + u]; }
};

/// The left (depth camera) and right IR images of one frame.
struct IrStereoPair {
  IrImage left, right;
};

class SgmDepthModel {
 public:
  /// Validates the options. `camera`: the depth camera (intrinsics, range, depth step,
  /// mounting); `baseline_m`: the right imager's offset along +x_C; `seed`: the trial's
  /// SensingSeed (the sensor noise; the dot pattern is projector.seed's).
  SgmDepthModel(const SgmOptions& options, const DepthCameraOptions& camera, double baseline_m,
                std::uint64_t seed);
  ~SgmDepthModel();
  SgmDepthModel(const SgmDepthModel&) = delete;
  SgmDepthModel& operator=(const SgmDepthModel&) = delete;

  /// The IR pair of `scene` (committed) seen from body pose X_WB; `frame_index` selects the
  /// frame's sensor noise.
  IrStereoPair RenderPair(const Scene& scene, const Eigen::Isometry3d& X_WB,
                          long long frame_index) const;

  /// Matches `pair` (the camera's resolution) into `frame`'s depth (resized; intrinsics set to
  /// the camera's; X_WC and stamp left as they are): 0 = invalid.
  void Match(const IrStereoPair& pair, DepthFrame* frame);

  /// RenderPair then Match: the frame the sensor reports from X_WB, posed and stamped like
  /// DepthCamera::Render's.
  DepthFrame Sense(const Scene& scene, const Eigen::Isometry3d& X_WB, TimeNs stamp_ns,
                   long long frame_index);

  /// The projector's dot pattern D ∈ [0, ~1] at continuous projector coordinates (u, v) [px of
  /// the depth image]: the sum of the dots' Gaussians.
  double DotPattern(double u_px, double v_px) const;

  const SgmOptions& options() const { return options_; }
  double baseline_m() const { return baseline_m_; }

 private:
  void Shade(const DepthFrame& rendered, bool right, const DepthFrame& left_rendered,
             std::vector<float>* grey_hi) const;

  SgmOptions options_;
  DepthCameraOptions camera_;
  double baseline_m_;
  std::uint64_t seed_;
  DepthCamera hi_camera_;  // the left imager at supersample × resolution, no depth step
  std::shared_ptr<cv::StereoSGBM> matcher_;
};

}  // namespace arcnav
