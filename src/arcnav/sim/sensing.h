#pragma once
// The simulator's sensor stage (docs/sensing.md; DESIGN §12): what a D455 and a VIO estimator
// do to the perfect depth and pose the simulator knows.
//
//   sensing.mode: ideal       the rendered depth and the true state, unchanged (every result
//                             before issue 18);
//   sensing.mode: realistic   the fast models below, each part switchable:
//     sensing.depth           stereo depth of a D455 from the rendered (ideal) depth: error
//                             growing as z², disparity quantization, the occlusion band beside
//                             the left edges of foreground objects, flying pixels at depth
//                             edges, random dropouts, the disparity search range;
//     sensing.thin_structure  what a window-based matcher loses: a foreground narrower than
//                             the matching window at its range is replaced by the background
//                             (or made invalid);
//     sensing.odometry        VIO-like drift: scale error, yaw and position random walks in
//                             distance and time, altitude steps while stopped, jitter, latency.
//
// The high-fidelity check of the fast depth model (sensing.depth.model: sgm, sim/sgm_depth.h):
// an IR stereo pair of the same frame with a projector dot pattern, matched by OpenCV's
// semi-global matcher (cv::StereoSGBM); slow (tens of ms per frame), for measurements and
// spot checks that the fast model is no kinder than a real matcher.
//
// Determinism: every random number comes from `SensingSeed(seed, pair, run)` through counter
// hashes (depth: per frame index and pixel; the depth noise an Irwin–Hall sum of four uniform
// bytes, unit RMS) and a xoshiro256** stream (odometry) with portable uniforms and Gaussians,
// so a trial's sensing is the same on any machine and at any worker count, and the depth and
// odometry streams do not depend on each other.

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "arcnav/common/odometry.h"
#include "arcnav/common/time.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/perception/depth_frame.h"
#include "arcnav/vehicle/quadrotor.h"

namespace arcnav {

enum class SensingMode { kIdeal, kRealistic };
const char* ToString(SensingMode mode);
/// "ideal" or "realistic"; InputError naming `what` otherwise.
SensingMode ParseSensingMode(const std::string& text, const std::string& what);

/// Which stereo depth model makes the sensed frames.
enum class DepthModelKind {
  kFast,  ///< StereoDepthModel: analytic effects on the rendered depth (≈ 0.4 ms per frame)
  kSgm,   ///< SgmDepthModel (sim/sgm_depth.h): an IR pair matched by cv::StereoSGBM (slow)
};

/// The stereo depth model of a RealSense D455 (Intel's D4xx white papers; DESIGN §12). Works in
/// disparity d = f·B / z [px] of the depth image's own intrinsics (f = fx).
struct StereoDepthOptions {
  /// Apply this part (with sensing.mode: realistic).
  bool enabled = true;
  /// fast (the default: the keys below and sensing.thin_structure) | sgm (the keys of
  /// sensing.sgm; of this section only enabled and baseline_m apply, and thin_structure does
  /// not: the matcher loses what it loses).
  DepthModelKind model = DepthModelKind::kFast;
  /// Stereo baseline B [m]: the right imager sits B to the right (+x_C) of the depth (left)
  /// imager. D455: 95 mm.
  double baseline_m = 0.095;
  /// RMS subpixel matching error s [px] of the disparity. Intel's RMS depth error is
  /// z² · s / (f · B); s ≈ 0.08 px for a well-textured scene (0.05–0.1). 0 = no noise.
  double subpixel_rms_px = 0.08;
  /// Disparity step [px]: the D4xx report disparity in 1/32 px. 0 = no quantization.
  double disparity_step_px = 0.03125;
  /// The disparity search range [px]: nearer surfaces (d above this, z below f·B / this) have
  /// no match and are invalid. The D4xx search 126 disparities (min-Z ≈ 0.16 m at 424×240,
  /// below the camera's min_range_m, which applies as well).
  double max_disparity_px = 126.0;
  /// Invalid pixels where the right imager cannot see what the left one sees: the band beside
  /// the left edge of a foreground object, f·B·(1/z_near − 1/z_far) px wide, and the image's
  /// left strip whose match would lie left of the right image.
  bool occlusion = true;
  /// Probability that a pixel at a depth edge (a 4-neighbour whose disparity differs by more
  /// than edge_jump_px) is a flying pixel: its disparity a uniform mix of its own and the
  /// neighbour's, so its depth lies between foreground and background.
  double flying_pixel_probability = 0.3;
  /// Disparity jump [px] that makes a depth edge for flying pixels (1 px: 0.8 m behind a
  /// surface at 4 m, 0.19 m at 2 m).
  double edge_jump_px = 1.0;
  /// Probability that a pixel drops out (invalid, 0) at range 0; it grows linearly in depth to
  /// dropout_probability_at_max_range at the camera's max_range_m (the projector's dots fade
  /// with distance, DESIGN §12).
  double dropout_probability = 0.01;
  double dropout_probability_at_max_range = 0.05;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("enabled", &enabled);
    a->VisitEnum(
        "model", &model,
        EnumNames<DepthModelKind>{{DepthModelKind::kFast, "fast"}, {DepthModelKind::kSgm, "sgm"}});
    a->Visit("baseline_m", &baseline_m);
    a->Visit("subpixel_rms_px", &subpixel_rms_px);
    a->Visit("disparity_step_px", &disparity_step_px);
    a->Visit("max_disparity_px", &max_disparity_px);
    a->Visit("occlusion", &occlusion);
    a->Visit("flying_pixel_probability", &flying_pixel_probability);
    a->Visit("edge_jump_px", &edge_jump_px);
    a->Visit("dropout_probability", &dropout_probability);
    a->Visit("dropout_probability_at_max_range", &dropout_probability_at_max_range);
  }
  /// Throws InputError naming the key.
  void Validate(const std::string& path = "sensing.depth") const;
};

/// What replaces a lost thin structure.
enum class ThinReplacement {
  kBackground,  ///< the matcher matches the background through it (the dangerous case)
  kInvalid,     ///< the matcher reports nothing there
};

/// Thin structure: block and semi-global matchers aggregate costs over a window, so an object
/// narrower than about the window at its range is lost (DESIGN §12: a 2 cm branch is ≈ 2 px
/// wide at 2 m and 1 px at 4 m with f ≈ 212 px). Modelled as a morphological opening of the
/// disparity image along rows and along columns with a flat window of min_width_px: a nearer
/// structure narrower than min_width_px (in either direction) is replaced by the background
/// around it; wider ones, ramps (the ground) and steps are kept exactly.
struct ThinStructureOptions {
  /// Apply this part (with sensing.mode: realistic).
  bool enabled = true;
  /// Foreground narrower than this many pixels is lost; 1 = nothing is lost. 4 px: the
  /// narrowest window at which the fast model is no kinder than OpenCV's semi-global matcher
  /// on the same frames (the projector on untextured scenes; docs/sensing.md, "The fast model
  /// against SGM"); 3 px kept more thin structure than SGM does.
  int min_width_px = 4;
  /// What the lost pixels become.
  ThinReplacement replacement = ThinReplacement::kBackground;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("enabled", &enabled);
    a->Visit("min_width_px", &min_width_px);
    a->VisitEnum("replacement", &replacement,
                 EnumNames<ThinReplacement>{{ThinReplacement::kBackground, "background"},
                                            {ThinReplacement::kInvalid, "invalid"}});
  }
  void Validate(const std::string& path = "sensing.thin_structure") const;
};

/// The IR projector of the high-fidelity mode (SgmOptions): a fixed, seeded pattern of dots
/// projected from the left (depth) camera's centre. The dots sit on a jittered grid in the
/// projector's image plane, which has the depth image's intrinsics, so a dot's angular size
/// and the pattern's density are fixed in the left image whatever the range; a surface point's
/// dot intensity is that of its projection into the projector, which makes the pattern the
/// same on the surface in both views (and absent where the projector is shadowed).
struct ProjectorOptions {
  /// Project the pattern (false: the scene's ambient texture alone).
  bool enabled = true;
  /// Grid pitch [px of the depth image]: one cell per dot_pitch_px² pixels.
  double dot_pitch_px = 3.0;
  /// Probability that a cell holds a dot (at a uniform position in the inner 70 % of the cell).
  double dot_probability = 0.7;
  /// Gaussian radius σ of a dot [px of the depth image].
  double dot_sigma_px = 0.6;
  /// Grey level [0–255] of a dot's centre on the surface at 1 m from the projector; it falls
  /// off as 1 / r² (no surface orientation: every surface is lit as if facing the projector).
  double power_grey_at_1m = 160.0;
  /// The pattern's seed (a fixed pattern: the same for every trial and frame).
  std::uint64_t seed = 455;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("enabled", &enabled);
    a->Visit("dot_pitch_px", &dot_pitch_px);
    a->Visit("dot_probability", &dot_probability);
    a->Visit("dot_sigma_px", &dot_sigma_px);
    a->Visit("power_grey_at_1m", &power_grey_at_1m);
    a->Visit("seed", &seed);
  }
  void Validate(const std::string& path = "sensing.sgm.projector") const;
};

/// cv::StereoSGBM's modes: sgbm (5 paths in one pass, OpenCV's default), hh (Hirschmüller's
/// 8 paths, two passes), sgbm_3way (5 paths, parallel), hh4 (4 paths, parallel).
enum class SgbmMode { kSgbm, kHh, kSgbm3Way, kHh4 };

/// cv::StereoSGBM's parameters (OpenCV 4.6, calib3d): the semi-global matcher of Hirschmüller
/// (2008) with Birchfield–Tomasi costs over a block, a left–right check, a uniqueness test and
/// a speckle filter.
struct MatcherOptions {
  /// Matching block [px], odd, 1–11 (OpenCV's blockSize).
  int block_size_px = 7;
  /// Disparities searched, a multiple of 16 (OpenCV's numDisparities): 128 ≈ the D4xx' 126,
  /// nearest z = f·B / 128 = 0.16 m at 424×240.
  int num_disparities = 128;
  /// Smoothness penalties P1 = p1_per_pixel · block², P2 = p2_per_pixel · block² (the values
  /// OpenCV's documentation suggests for one channel: 8 and 32).
  int p1_per_pixel = 8;
  int p2_per_pixel = 32;
  /// Left–right check: the largest disagreement [px] (OpenCV's disp12MaxDiff; < 0: off).
  int disp12_max_diff_px = 1;
  /// The best cost must beat the second best by this percentage (uniquenessRatio).
  int uniqueness_ratio = 10;
  /// Speckle filter: regions of at most this many pixels whose disparity varies within
  /// speckle_range_px are removed (0: off).
  int speckle_window_px = 100;
  int speckle_range_px = 2;
  /// Clip of the x-derivative prefilter (preFilterCap).
  int pre_filter_cap = 63;
  /// sgbm | hh | sgbm_3way | hh4 (SgbmMode).
  SgbmMode mode = SgbmMode::kSgbm;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("block_size_px", &block_size_px);
    a->Visit("num_disparities", &num_disparities);
    a->Visit("p1_per_pixel", &p1_per_pixel);
    a->Visit("p2_per_pixel", &p2_per_pixel);
    a->Visit("disp12_max_diff_px", &disp12_max_diff_px);
    a->Visit("uniqueness_ratio", &uniqueness_ratio);
    a->Visit("speckle_window_px", &speckle_window_px);
    a->Visit("speckle_range_px", &speckle_range_px);
    a->Visit("pre_filter_cap", &pre_filter_cap);
    a->VisitEnum("mode", &mode,
                 EnumNames<SgbmMode>{{SgbmMode::kSgbm, "sgbm"},
                                     {SgbmMode::kHh, "hh"},
                                     {SgbmMode::kSgbm3Way, "sgbm_3way"},
                                     {SgbmMode::kHh4, "hh4"}});
  }
  void Validate(const std::string& path = "sensing.sgm.matcher") const;
};

/// The high-fidelity stereo mode (sensing.depth.model: sgm; sim/sgm_depth.h): the IR images of
/// the left and right imagers (B = sensing.depth.baseline_m apart, the depth image's
/// intrinsics, both rendered with the simulator's ray caster) lit by the projector and the
/// ambient light, with sensor noise, matched by cv::StereoSGBM; z = f·B / d, 0 where the
/// matcher gives no disparity or z lies outside the camera's range.
struct SgmOptions {
  ProjectorOptions projector;
  /// Grey level [0–255] of the ambient light on a surface (before texture).
  double ambient_grey = 40.0;
  /// The scenes carry no texture of their own: a stand-in, a two-octave value noise on the
  /// surface (in W, so the same on both views) of this relative contrast (0: plain surfaces,
  /// the projector alone gives texture) ...
  double texture_contrast = 0.0;
  /// ... and feature size [m].
  double texture_scale_m = 0.05;
  /// Sensor noise: RMS [grey levels] of a Gaussian added to every pixel of both images.
  double noise_rms_grey = 2.0;
  /// Samples per pixel and axis: the images are rendered at supersample × the resolution and
  /// box-filtered (a sensor pixel integrates light over its area; dots are sub-pixel).
  int supersample = 2;
  MatcherOptions matcher;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("projector", &projector);
    a->Visit("ambient_grey", &ambient_grey);
    a->Visit("texture_contrast", &texture_contrast);
    a->Visit("texture_scale_m", &texture_scale_m);
    a->Visit("noise_rms_grey", &noise_rms_grey);
    a->Visit("supersample", &supersample);
    a->Visit("matcher", &matcher);
  }
  void Validate(const std::string& path = "sensing.sgm") const;
};

/// VIO-like odometry error (DESIGN §12: 0.5–2 % of the distance flown, yaw drift of a few
/// degrees per minute, steps when features fail). The estimate is the truth seen through an
/// error state (position error e_W, yaw error ψ) that evolves at every control tick with the
/// true motion Δp over the tick (|Δp| = ds) and the time step dt:
///   e ← e + (R_z(ψ) − I)·Δp + scale_error · Δp + w,  w ~ N(0, σ_m² ds + σ_s² dt) per axis
///       (vertical: times vertical_factor);
///   ψ ← ψ + N(0, σ_ψm² ds + σ_ψs² dt);
///   while the true speed is below stop_speed_mps, an altitude step N(0, altitude_step_m²) is
///   added to e_z at rate altitude_step_rate_hz (the paper's cave crash).
/// The estimate of a true state: p̂ = p + e + jitter, R̂ = R_z(ψ + yaw jitter)·R,
/// v̂ = R_z(ψ)·v + velocity jitter, body rates exact (the gyro); jitter is white, drawn anew at
/// every control tick. The defaults give ≈ 0.85 m RMS after a straight 70 m flight at 3 m/s
/// (1.2 % of the distance, most of it across the track from the yaw walk; sensing_test checks
/// the statistics over many seeds).
struct OdometryErrorOptions {
  /// Apply this part (with sensing.mode: realistic).
  bool enabled = true;
  /// RMS of the per-flight scale error (a fraction of every displacement, along it).
  double scale_error_rms = 0.005;
  /// Position random walk per √m flown [m/√m] and per √s [m/√s], each horizontal axis.
  double position_random_walk_m_per_sqrt_m = 0.03;
  double position_random_walk_m_per_sqrt_s = 0.002;
  /// The vertical axis' random walk is the horizontal one's times this.
  double vertical_factor = 0.5;
  /// Yaw random walk per √m flown and per √s [rad/√m, rad/√s] (0.003 rad/√s: 1.3° RMS after
  /// a minute of hovering).
  double yaw_random_walk_rad_per_sqrt_m = 0.001;
  double yaw_random_walk_rad_per_sqrt_s = 0.003;
  /// Altitude steps while stopped: the true speed below stop_speed_mps [m/s], steps at
  /// altitude_step_rate_hz [1/s] of RMS altitude_step_m [m].
  double stop_speed_mps = 0.2;
  double altitude_step_rate_hz = 0.1;
  double altitude_step_m = 0.15;
  /// White noise on every estimate: position [m, per axis], yaw [rad], velocity [m/s, per
  /// axis].
  double jitter_position_m = 0.003;
  double jitter_yaw_rad = 0.001;
  double jitter_velocity_mps = 0.02;
  /// Age of the odometry the planner (and the ROS bridge's odometry topic) gets [s]: at t it
  /// receives the estimate of t − latency_s, stamped t − latency_s. The controller's estimate
  /// is current (a flight controller propagates the estimate with its IMU); depth frames are
  /// registered with the estimate at their own stamp.
  double latency_s = 0.02;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("enabled", &enabled);
    a->Visit("scale_error_rms", &scale_error_rms);
    a->Visit("position_random_walk_m_per_sqrt_m", &position_random_walk_m_per_sqrt_m);
    a->Visit("position_random_walk_m_per_sqrt_s", &position_random_walk_m_per_sqrt_s);
    a->Visit("vertical_factor", &vertical_factor);
    a->Visit("yaw_random_walk_rad_per_sqrt_m", &yaw_random_walk_rad_per_sqrt_m);
    a->Visit("yaw_random_walk_rad_per_sqrt_s", &yaw_random_walk_rad_per_sqrt_s);
    a->Visit("stop_speed_mps", &stop_speed_mps);
    a->Visit("altitude_step_rate_hz", &altitude_step_rate_hz);
    a->Visit("altitude_step_m", &altitude_step_m);
    a->Visit("jitter_position_m", &jitter_position_m);
    a->Visit("jitter_yaw_rad", &jitter_yaw_rad);
    a->Visit("jitter_velocity_mps", &jitter_velocity_mps);
    a->Visit("latency_s", &latency_s);
  }
  void Validate(const std::string& path = "sensing.odometry") const;
};

/// The `sensing:` section of a flight's configuration.
struct SensingOptions {
  /// ideal | realistic. `arcnav fly --sensing` (and a campaign's `sensing` axis) write this
  /// key; a configuration that sets it to another value is an error naming both.
  SensingMode mode = SensingMode::kIdeal;
  StereoDepthOptions depth;
  ThinStructureOptions thin_structure;
  SgmOptions sgm;
  OdometryErrorOptions odometry;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->VisitEnum("mode", &mode,
                 EnumNames<SensingMode>{{SensingMode::kIdeal, "ideal"},
                                        {SensingMode::kRealistic, "realistic"}});
    a->Visit("depth", &depth);
    a->Visit("thin_structure", &thin_structure);
    a->Visit("sgm", &sgm);
    a->Visit("odometry", &odometry);
  }
  void Validate(const std::string& path = "sensing") const;

  bool realistic() const { return mode == SensingMode::kRealistic; }
  bool depth_model() const { return fast_depth_model() || sgm_depth_model(); }
  /// The fast model (StereoDepthModel) makes the sensed frames.
  bool fast_depth_model() const {
    return realistic() && depth.model == DepthModelKind::kFast &&
           (depth.enabled || thin_structure.enabled);
  }
  /// The high-fidelity mode (SgmDepthModel, sim/sgm_depth.h) makes them.
  bool sgm_depth_model() const {
    return realistic() && depth.model == DepthModelKind::kSgm && depth.enabled;
  }
  bool odometry_model() const { return realistic() && odometry.enabled; }
};

/// The seed of a trial's sensing streams, from the flight's seed, pair and run (distinct from
/// the start perturbation's stream of the same three).
std::uint64_t SensingSeed(std::uint64_t seed, int pair, int run);

/// The fast stereo model (StereoDepthOptions, ThinStructureOptions) applied to rendered frames.
/// Costs ≈ 0.28 ms per 424×240 frame on one core with AVX-512, 0.45 ms with AVX2 only
/// (docs/sensing.md, "Cost"; the passes stream row by row and vectorise, with AVX2 and AVX-512
/// variants). Not thread-safe (scratch buffers): one per simulator.
class StereoDepthModel {
 public:
  /// Validates the options. `seed`: the trial's SensingSeed.
  StereoDepthModel(const StereoDepthOptions& depth, const ThinStructureOptions& thin,
                   std::uint64_t seed);

  /// Replaces the ideal depth of `frame` (rendered, 0 = no return) with what the stereo camera
  /// reports. `frame_index` selects the frame's random numbers (the k-th frame of a trial), so
  /// frames do not depend on each other. The frame's intrinsics give f, cx and the range.
  /// A pixel flagged beyond_range is matched as a surface at 1.5 × max_range_m (it casts
  /// occlusion bands and is lost in them, and in thin-structure losses); it keeps its flag
  /// only where it stays valid and survives a dropout at dropout_probability_at_max_range.
  void Apply(long long frame_index, DepthFrame* frame);

  /// The three compiled variants of the model's passes: the baseline x86-64, AVX2 and AVX-512
  /// (F, BW, DQ, VL). Apply runs DispatchedIsa() (the widest the CPU has, decided once per
  /// process); all give the same bits (tested), so results do not depend on the machine.
  enum class Isa { kDefault, kAvx2, kAvx512 };
  static Isa DispatchedIsa();
  static bool Supports(Isa isa);
  /// Apply with the given variant; throws InputError if the CPU does not support it.
  void ApplyWith(Isa isa, long long frame_index, DepthFrame* frame);

  const StereoDepthOptions& depth() const { return depth_; }
  const ThinStructureOptions& thin() const { return thin_; }

 private:
  StereoDepthOptions depth_;
  ThinStructureOptions thin_;
  std::uint64_t seed_;
  std::vector<float> disparity_, opened_, scratch_;
  std::vector<float> invalid_;  // 1 = invalid (a float mask: the passes vectorise over floats)
  std::vector<std::uint8_t> beyond_in_;  // the frame's beyond_range flags before the model
};

/// "x86-64", "avx2" or "avx512".
const char* ToString(StereoDepthModel::Isa isa);

/// Statistics of ‖p̂ − p‖ over a flight, sampled at every control tick.
struct OdometryErrorStats {
  double max_m = 0.0;
  double mean_m = 0.0;
  double final_m = 0.0;
  long long samples = 0;
};

/// The VIO-like estimator of OdometryErrorOptions. Call Update at every control tick (strictly
/// increasing times) with the true state; the estimate of any true state uses the error as of
/// the latest update.
class OdometryErrorModel {
 public:
  /// Validates the options; `seed`: the trial's SensingSeed; `start`: the true state at t = 0
  /// (the estimate starts exact).
  OdometryErrorModel(const OdometryErrorOptions& options, std::uint64_t seed,
                     const QuadrotorState& start);

  /// Advances the error state to `t_ns` along the true motion since the last update.
  void Update(TimeNs t_ns, const QuadrotorState& truth);

  /// The estimate of the true state `truth` (position, attitude, velocity; rates and rotor
  /// thrusts exact).
  QuadrotorState Estimate(const QuadrotorState& truth) const;
  /// The estimated body pose of a true one.
  Eigen::Isometry3d EstimatePose(const Eigen::Isometry3d& X_WB) const;
  /// The odometry the planner gets at `now_ns`, the true state then being `truth`: the
  /// estimate of latency_s ago, stamped then (before the first latency_s have passed, the
  /// first update's); with no latency, the estimate of `truth` stamped now.
  Odometry Observe(TimeNs now_ns, const QuadrotorState& truth) const;

  const OdometryErrorStats& stats() const { return stats_; }
  /// The current position error e_W [m] (without jitter) and yaw error ψ [rad].
  const Eigen::Vector3d& position_error_W() const { return e_W_; }
  double yaw_error_rad() const { return yaw_error_rad_; }
  /// This flight's scale error (drawn at construction).
  double scale_error() const { return scale_error_; }

 private:
  double Gaussian();

  OdometryErrorOptions options_;
  std::uint64_t rng_state_[4];  // xoshiro256** (portable, fast)
  double scale_error_ = 0.0;
  Eigen::Vector3d e_W_ = Eigen::Vector3d::Zero();
  double yaw_error_rad_ = 0.0;
  Eigen::Vector3d jitter_p_W_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d jitter_v_W_ = Eigen::Vector3d::Zero();
  double jitter_yaw_rad_ = 0.0;
  Eigen::Vector3d last_p_W_;
  TimeNs last_t_ns_ = 0;
  TimeNs latency_ns_ = 0;
  std::deque<Odometry> history_;  // estimates at control ticks, for the latency
  OdometryErrorStats stats_;
  double error_sum_m_ = 0.0;
};

}  // namespace arcnav
