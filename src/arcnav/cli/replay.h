#pragma once
// The replay page (docs/replay.md): one self-contained HTML file that shows a flight in 3-D
// in any browser, offline, from file:// — the scene (binary glTF), the flown trajectory and
// the reference coloured by speed, the vehicle with its camera frustum, and per planning round
// the candidates (infeasible red, feasible blue, chosen yellow, its stop cyan) and the depth
// image, on a timeline with a follow camera; collisions and the closest approach are marked.
//
// The page's script (web/src, three.js) is bundled at build time into one file (the
// "bundle"); the writer inlines it with the flight's data: a JSON header and one gzip'ed,
// base64'ed binary payload (the .glb, the trajectory at ~20 Hz, the rounds' candidates and
// depth thumbnails as PNGs). The format is documented in web/src/data.js.
//
// This file holds a planner-agnostic data model (a round is a list of candidate polylines
// with a kind, a takeover point and a depth image), the recorder that fills it from a
// trial's observers, and the writer. The one function that knows planner types is
// RoundFromPlanner.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "arcnav/planning/planner.h"
#include "arcnav/sim/flight.h"
#include "arcnav/sim/trial.h"

namespace arcnav::cli {

/// How the page draws a candidate of a round (the values are the data format's).
enum class CandidateKind : std::uint8_t {
  kInfeasible = 0,  ///< rejected (collision, unknown space, limits): red
  kFeasible = 1,    ///< feasible, not chosen: blue
  kChosen = 2,      ///< committed: yellow
  kStop = 3,        ///< the committed stop: cyan
  kUnchecked = 4,   ///< not examined this round: grey
  kPath = 5,        ///< a planner's route (Forward-Arc's guidance path): magenta
};

/// A candidate: its kind and samples of its path in W.
struct ReplayCandidate {
  CandidateKind kind = CandidateKind::kUnchecked;
  std::vector<Eigen::Vector3d> p_W;
};

/// What the page shows of one planning round.
struct ReplayRound {
  double t_s = 0.0;  ///< round time t_k
  PlanStatus status = PlanStatus::kWaitingForData;
  int feasible = 0, evaluated = 0;              ///< from the round's diagnostics
  std::optional<Eigen::Vector3d> takeover_p_W;  ///< where the new plan takes over
  std::vector<ReplayCandidate> candidates;
  std::string note;  ///< planner's remark ("narrow pass", "recovery turn", ...), may be empty
  int depth = -1;    ///< index into ReplayRecorder::depth_images(), -1 if none yet
};

/// A downsampled depth frame as the page shows it.
struct ReplayDepthImage {
  double t_s = 0.0;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  std::string png;  ///< palette PNG, width/downsample x height/downsample, black = no return
};

/// Decimation of the page's data (the size of a replay is about linear in each).
struct ReplayOptions {
  int candidate_samples = 8;         ///< points per candidate polyline (>= 2)
  int depth_downsample = 4;          ///< depth thumbnail: one pixel per k x k block (>= 1)
  int depth_levels = 48;             ///< depth quantisation levels of the thumbnail (2..255)
  double trajectory_rate_hz = 20.0;  ///< trajectory samples per second (> 0)
  double mesh_cluster_m = 0.4;       ///< mesh decimation cell (0: every triangle)
  int cylinder_sides = 12;           ///< facets of a cylinder (>= 3)
  int path_points = 40;              ///< at most this many points of a kPath candidate (>= 2)

  /// Throws InputError naming the field.
  void Validate() const;
};

/// The candidates of `planner`'s last round (its generic view, Planner::last_round()), its
/// takeover point and a note; t_s, status, counts and depth are left for the caller. Every
/// candidate by verdict (Forward-Arc: the library; Florence: its motions; RAPPIDS: the chosen
/// trajectory), the chosen one's stop, the guidance path. Needs the planner to keep its round
/// details (Fly's keep_round_details), which changes no decision.
ReplayRound RoundFromPlanner(const Planner& planner, const ReplayOptions& options);

// ---- Recording and writing (planner-agnostic). ----

/// Fills the data model from a trial's observers: a round per planning round, a depth
/// thumbnail of the newest frame at each round.
class ReplayRecorder {
 public:
  explicit ReplayRecorder(const ReplayOptions& options = {});

  /// Adds this recorder's observers to `observers`, after the ones already there. The
  /// recorder must outlive the trial.
  void Attach(TrialObservers* observers);

  const std::vector<ReplayRound>& rounds() const { return rounds_; }
  const std::vector<ReplayDepthImage>& depth_images() const { return depth_images_; }
  const ReplayOptions& options() const { return options_; }

 private:
  void OnFrame(const DepthFrame& frame);
  void OnRound(const Planner& planner);

  ReplayOptions options_;
  std::vector<ReplayRound> rounds_;
  std::vector<ReplayDepthImage> depth_images_;
  // The newest frame, downsampled (min over each block's returns; 0 = none).
  bool has_frame_ = false;
  bool frame_used_ = false;
  double frame_t_s_ = 0.0;
  Eigen::Isometry3d frame_X_WC_ = Eigen::Isometry3d::Identity();
  int thumb_width_ = 0, thumb_height_ = 0;
  float max_range_m_ = 10.0f;
  std::vector<float> thumb_m_;
};

/// The page of a flight: `bundle_js` (the page's script) with the flight's data. Returns the
/// HTML. Throws InputError on bad options or a bundle that cannot be inlined.
std::string ReplayPageHtml(const std::string& bundle_js, const FlightRequest& request,
                           const FlightOutput& output, const ReplayRecorder& recorder);

/// The bundled page script: $ARCNAV_REPLAY_BUNDLE if set, else the build tree's
/// web/replay.js, else the installed share/arcnav/web/replay.js. Returns its path, or ""
/// with *why saying what is missing (and why the build left it out, when it said so).
std::string FindReplayBundle(std::string* why);

/// What WriteReplay did.
struct ReplayWriteResult {
  bool written = false;
  std::string message;  ///< "replay: PATH (1.20 MB, written in 0.21 s)" or "replay skipped: <why>"
  std::size_t bytes = 0;
  double write_s = 0.0;
};

/// Writes the page to `path` when the bundle is found. Never throws: a missing bundle or a
/// failure to write is reported in the result, so a flight never fails for its replay.
ReplayWriteResult WriteReplay(const std::string& path, const FlightRequest& request,
                              const FlightOutput& output, const ReplayRecorder& recorder);

/// Replays of a campaign's trials (`arcnav campaign --replays`): DIR/replays/<trial>.html,
/// named in the trial's record as "replay" (relative to DIR). When the page script is missing
/// the campaign runs without them and says so once.
class CampaignReplays {
 public:
  /// Enabled when `enabled` and the page script is found (prints why not otherwise); the
  /// first Write makes DIR/replays.
  CampaignReplays(bool enabled, const std::string& campaign_dir);
  bool enabled() const { return enabled_; }
  /// Writes the trial's page (when enabled) and records its path in *record. Thread-safe; a
  /// page that cannot be written is reported on stderr and left out of the record.
  void Write(const std::string& trial_id, const FlightRequest& request, const FlightOutput& output,
             const ReplayRecorder& recorder, nlohmann::json* record) const;
  /// The page's file name for a trial id ('/' and other characters unfit for a file name
  /// become '_').
  static std::string FileName(const std::string& trial_id);

 private:
  bool enabled_ = false;
  std::string dir_;
};

}  // namespace arcnav::cli
