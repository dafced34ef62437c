#include "arcnav/cli/replay.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "arcnav/common/check.h"
#include "arcnav/common/png.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/planning/forward_arc_planner.h"
#include "arcnav/scene/depth_png.h"
#include "arcnav/scene/scene_gltf.h"

namespace arcnav::cli {

using nlohmann::json;

void ReplayOptions::Validate() const {
  ARCNAV_THROW_UNLESS(candidate_samples >= 2,
                      "replay.candidate_samples: " << candidate_samples << " must be >= 2");
  ARCNAV_THROW_UNLESS(depth_downsample >= 1,
                      "replay.depth_downsample: " << depth_downsample << " must be >= 1");
  ARCNAV_THROW_UNLESS(depth_levels >= 2 && depth_levels <= 255,
                      "replay.depth_levels: " << depth_levels << " must be in [2, 255]");
  ARCNAV_THROW_UNLESS(std::isfinite(trajectory_rate_hz) && trajectory_rate_hz > 0.0,
                      "replay.trajectory_rate_hz: " << trajectory_rate_hz << " must be > 0");
  ARCNAV_THROW_UNLESS(std::isfinite(mesh_cluster_m) && mesh_cluster_m >= 0.0,
                      "replay.mesh_cluster_m: " << mesh_cluster_m << " must be >= 0 [m]");
  ARCNAV_THROW_UNLESS(cylinder_sides >= 3,
                      "replay.cylinder_sides: " << cylinder_sides << " must be >= 3");
  ARCNAV_THROW_UNLESS(path_points >= 2, "replay.path_points: " << path_points << " must be >= 2");
}

namespace {

std::vector<Eigen::Vector3d> Sample(const Trajectory& trajectory, int samples) {
  std::vector<Eigen::Vector3d> p;
  const double T = trajectory.duration_s();
  for (int i = 0; i < samples; ++i) p.push_back(trajectory.Evaluate(T * i / (samples - 1)).p_W);
  return p;
}

// At most n points of a polyline, the first and last kept.
std::vector<Eigen::Vector3d> Thin(const std::vector<Eigen::Vector3d>& p, int n) {
  if (static_cast<int>(p.size()) <= n) return p;
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < n; ++i) {
    out.push_back(p[static_cast<std::size_t>(std::lround(double(i) * (p.size() - 1) / (n - 1)))]);
  }
  return out;
}

}  // namespace

ReplayRound RoundFromPlanner(const Planner& planner, const ReplayOptions& options) {
  ReplayRound round;
  const RoundView& r = planner.last_round();
  round.takeover_p_W = r.takeover.p_W;
  const int n = options.candidate_samples;
  for (std::size_t i = 0; i < r.candidates.size(); ++i) {
    const CandidateView& c = r.candidates[i];
    if (!c.trajectory) continue;
    CandidateKind kind = CandidateKind::kInfeasible;
    if (static_cast<int>(i) == r.chosen) {
      kind = CandidateKind::kChosen;
    } else if (c.verdict == CandidateVerdict::kFeasible) {
      kind = CandidateKind::kFeasible;
    } else if (c.verdict == CandidateVerdict::kNotChecked) {
      kind = CandidateKind::kUnchecked;
    }
    round.candidates.push_back({kind, Sample(*c.trajectory, n)});
  }
  if (r.chosen >= 0 && r.chosen < static_cast<int>(r.candidates.size()) &&
      r.candidates[r.chosen].stop) {
    round.candidates.push_back({CandidateKind::kStop, Sample(*r.candidates[r.chosen].stop, n)});
  }
  if (r.guidance_path.size() >= 2) {
    round.candidates.push_back({CandidateKind::kPath, Thin(r.guidance_path, options.path_points)});
  }
  if (r.pass == "narrow") round.note = "narrow pass";
  if (!r.diagnostics.reason.empty() && r.diagnostics.reason != "narrow pass") {
    round.note += (round.note.empty() ? "" : ", ") + r.diagnostics.reason;
  }
  return round;
}

// ---------------------------------------------------------------------------- recorder

ReplayRecorder::ReplayRecorder(const ReplayOptions& options) : options_(options) {
  options_.Validate();
}

void ReplayRecorder::Attach(TrialObservers* observers) {
  auto frame = observers->on_frame;
  observers->on_frame = [this, frame](const DepthFrame& f) {
    if (frame) frame(f);
    OnFrame(f);
  };
  auto round = observers->on_round;
  observers->on_round = [this, round](const Planner& p) {
    if (round) round(p);
    OnRound(p);
  };
}

void ReplayRecorder::OnFrame(const DepthFrame& frame) {
  const int k = options_.depth_downsample;
  const CameraIntrinsics& K = frame.intrinsics;
  thumb_width_ = K.width_px / k;
  thumb_height_ = K.height_px / k;
  max_range_m_ = static_cast<float>(K.max_range_m);
  thumb_m_.assign(static_cast<std::size_t>(thumb_width_) * thumb_height_, 0.0f);
  // The nearest return of each block, so that thin obstacles survive the downsampling.
  for (int v = 0; v < thumb_height_ * k; ++v) {
    for (int u = 0; u < thumb_width_ * k; ++u) {
      const float d = frame.Depth(u, v);
      float& t = thumb_m_[static_cast<std::size_t>(v / k) * thumb_width_ + u / k];
      if (d > 0.0f && (t == 0.0f || d < t)) t = d;
    }
  }
  has_frame_ = true;
  frame_used_ = false;
  frame_t_s_ = ToSeconds(frame.stamp_ns);
  frame_X_WC_ = frame.X_WC;
}

void ReplayRecorder::OnRound(const Planner& planner) {
  ReplayRound round = RoundFromPlanner(planner, options_);
  const PlanDiagnostics& d = planner.last_round().diagnostics;
  round.t_s = ToSeconds(planner.last_round().t_ns);
  round.status = d.status;
  round.feasible = d.feasible_count;
  round.evaluated = d.candidates_evaluated;
  if (has_frame_ && !frame_used_) {
    // Palette: 0 black (no return), 1..levels the preview's colours from near to far.
    const int levels = options_.depth_levels;
    std::vector<std::array<std::uint8_t, 3>> palette{{0, 0, 0}};
    for (int i = 0; i < levels; ++i) {
      palette.push_back(DepthFalseColour((i + 0.5f) / levels * max_range_m_, max_range_m_));
    }
    std::vector<std::uint8_t> index(thumb_m_.size());
    for (std::size_t i = 0; i < thumb_m_.size(); ++i) {
      const float d = thumb_m_[i];
      index[i] =
          d <= 0.0f
              ? 0
              : static_cast<std::uint8_t>(
                    1 + std::clamp(static_cast<int>(d / max_range_m_ * levels), 0, levels - 1));
    }
    depth_images_.push_back(
        {frame_t_s_, frame_X_WC_, EncodePngPalette8(thumb_width_, thumb_height_, index, palette)});
    frame_used_ = true;
  }
  if (has_frame_) round.depth = static_cast<int>(depth_images_.size()) - 1;
  rounds_.push_back(std::move(round));
}

// ---------------------------------------------------------------------------- the page

namespace {

// Sections of the binary payload, each 4-byte aligned, described in the JSON header.
class Payload {
 public:
  template <typename T>
  void Add(const std::string& name, const std::vector<T>& values, const char* type, int columns) {
    while (bytes_.size() % 4 != 0) bytes_.push_back('\0');
    const std::size_t n = values.size() * sizeof(T);
    sections_[name] = {
        {"offset", bytes_.size()}, {"bytes", n}, {"type", type}, {"columns", columns}};
    bytes_.append(reinterpret_cast<const char*>(values.data()), n);
  }
  void AddBytes(const std::string& name, const std::string& data) {
    std::vector<char> v(data.begin(), data.end());
    Add(name, v, "uint8", 1);
  }
  const std::string& bytes() const { return bytes_; }
  const json& sections() const { return sections_; }

 private:
  std::string bytes_;
  json sections_ = json::object();
};

std::string Gzip(const std::string& in) {
  z_stream z{};
  // windowBits 15 + 16: a gzip wrapper (mtime 0, so the same input gives the same bytes).
  // Level 6: level 9 takes 6x as long for 0.6 % less.
  ARCNAV_THROW_UNLESS(deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) == Z_OK,
                      "replay: zlib deflateInit2 failed");
  std::string out(deflateBound(&z, in.size()), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  z.avail_in = static_cast<uInt>(in.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  const int rc = deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  ARCNAV_THROW_UNLESS(rc == Z_STREAM_END, "replay: zlib deflate failed (" << rc << ")");
  return out;
}

std::string Base64(const std::string& in) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const std::uint32_t v =
        std::uint8_t(in[i]) << 16 | std::uint8_t(in[i + 1]) << 8 | std::uint8_t(in[i + 2]);
    for (int s : {18, 12, 6, 0}) out.push_back(kAlphabet[(v >> s) & 63]);
  }
  if (i < in.size()) {
    std::uint32_t v = std::uint8_t(in[i]) << 16;
    if (i + 1 < in.size()) v |= std::uint8_t(in[i + 1]) << 8;
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(i + 1 < in.size() ? kAlphabet[(v >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// JSON that can sit inside <script>: "</" never appears ("<\/" is the same JSON string).
std::string ScriptSafeJson(const json& j) {
  std::string s = j.dump();
  for (std::size_t at = 0; (at = s.find("</", at)) != std::string::npos; at += 3) {
    s.replace(at, 2, "<\\/");
  }
  return s;
}

bool ContainsNoCase(const std::string& text, const std::string& needle) {
  auto it = std::search(text.begin(), text.end(), needle.begin(), needle.end(),
                        [](char a, char b) { return std::tolower(a) == std::tolower(b); });
  return it != text.end();
}

std::string HtmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// The closest surface point to p_W, from the distance field's gradient.
Eigen::Vector3d SurfacePoint(const Scene& scene, const Eigen::Vector3d& p_W, double distance_m) {
  constexpr double h = 1e-3;
  Eigen::Vector3d g;
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    e[i] = h;
    g[i] = scene.DistanceToSurface(p_W + e) - scene.DistanceToSurface(p_W - e);
  }
  if (g.norm() < 1e-12) return p_W;
  return p_W - distance_m * g.normalized();
}

}  // namespace

std::string ReplayPageHtml(const std::string& bundle_js, const FlightRequest& request,
                           const FlightOutput& output, const ReplayRecorder& recorder) {
  const ReplayOptions& options = recorder.options();
  ARCNAV_THROW_UNLESS(
      !ContainsNoCase(bundle_js, "</script") && bundle_js.find("<!--") == std::string::npos,
      "replay: the page script contains '</script' or '<!--' and cannot be "
      "inlined (rebuild the bundle with esbuild, which escapes them)");
  const Scene& scene = output.scene.scene;
  const TrialResult& trial = output.trial;
  const double radius_m = output.resolved.vehicle.radius_m;
  Payload payload;

  // The scene.
  GltfExportOptions gltf;
  gltf.mesh_cluster_m = options.mesh_cluster_m;
  gltf.cylinder_sides = options.cylinder_sides;
  if (!output.scene.region.isEmpty()) {
    gltf.ground_extent = output.scene.region;
    gltf.ground_extent.min().head<2>().array() -= 5.0;
    gltf.ground_extent.max().head<2>().array() += 5.0;
  }
  payload.AddBytes("glb", SceneToGlb(scene, gltf));

  // The trajectory at ~trajectory_rate_hz, and the closest approach over every sample.
  constexpr int kColumns = 17;
  std::vector<float> traj;
  double closest_clearance_m = std::numeric_limits<double>::infinity();
  std::size_t closest = 0;
  std::vector<double> clearance(trial.trajectory.size());
  for (std::size_t i = 0; i < trial.trajectory.size(); ++i) {
    clearance[i] = scene.DistanceToSurface(trial.trajectory[i].p_WB) - radius_m;
    if (clearance[i] < closest_clearance_m) {
      closest_clearance_m = clearance[i];
      closest = i;
    }
  }
  const double record_hz = output.resolved.trial.record_rate_hz;
  const auto stride =
      static_cast<std::size_t>(std::max(1L, std::lround(record_hz / options.trajectory_rate_hz)));
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < trial.trajectory.size(); i += stride) kept.push_back(i);
  // The last sample (the end of the flight: the goal, a collision) always.
  if (!trial.trajectory.empty() && kept.back() + 1 != trial.trajectory.size()) {
    kept.push_back(trial.trajectory.size() - 1);
  }
  for (std::size_t j : kept) {
    const TrialSample& s = trial.trajectory[j];
    const double row[kColumns] = {
        s.t_s,         s.p_WB.x(),    s.p_WB.y(),    s.p_WB.z(),    s.v_WB.x(),    s.v_WB.y(),
        s.v_WB.z(),    s.rpy_rad.x(), s.rpy_rad.y(), s.rpy_rad.z(), s.p_ref_W.x(), s.p_ref_W.y(),
        s.p_ref_W.z(), s.v_ref_W.x(), s.v_ref_W.y(), s.v_ref_W.z(), clearance[j]};
    for (double v : row) traj.push_back(static_cast<float>(v));
  }
  payload.Add("trajectory", traj, "float32", kColumns);
  double speed_max_mps = 0.0;
  for (const TrialSample& s : trial.trajectory) {
    speed_max_mps = std::max({speed_max_mps, s.v_WB.norm(), s.v_ref_W.norm()});
  }

  // The rounds.
  const std::vector<ReplayRound>& rounds = recorder.rounds();
  std::vector<float> round_time, round_anchor;
  std::vector<std::int32_t> round_info;
  std::vector<std::uint32_t> round_candidates{0}, candidate_points{0};
  std::vector<std::uint8_t> candidate_kind;
  std::vector<std::int16_t> points;
  std::vector<std::string> notes;
  for (const ReplayRound& r : rounds) {
    Eigen::Vector3d anchor = Eigen::Vector3d::Zero();
    if (r.takeover_p_W) {
      anchor = *r.takeover_p_W;
    } else if (!r.candidates.empty() && !r.candidates.front().p_W.empty()) {
      anchor = r.candidates.front().p_W.front();
    }
    round_time.push_back(static_cast<float>(r.t_s));
    for (int k = 0; k < 3; ++k) round_anchor.push_back(static_cast<float>(anchor[k]));
    int note = -1;
    if (!r.note.empty()) {
      auto it = std::find(notes.begin(), notes.end(), r.note);
      note = static_cast<int>(it - notes.begin());
      if (it == notes.end()) notes.push_back(r.note);
    }
    round_info.insert(round_info.end(), {static_cast<std::int32_t>(r.status), r.feasible,
                                         r.evaluated, r.depth, note, r.takeover_p_W ? 1 : 0});
    for (const ReplayCandidate& c : r.candidates) {
      candidate_kind.push_back(static_cast<std::uint8_t>(c.kind));
      for (const Eigen::Vector3d& p : c.p_W) {
        // Centimetres from the anchor; a route's far points are clamped (±327 m).
        for (int k = 0; k < 3; ++k) {
          points.push_back(static_cast<std::int16_t>(
              std::clamp(std::lround((p[k] - anchor[k]) * 100.0), -32767L, 32767L)));
        }
      }
      candidate_points.push_back(static_cast<std::uint32_t>(points.size() / 3));
    }
    round_candidates.push_back(static_cast<std::uint32_t>(candidate_kind.size()));
  }
  payload.Add("round_time", round_time, "float32", 1);
  payload.Add("round_anchor", round_anchor, "float32", 3);
  payload.Add("round_info", round_info, "int32", 6);
  payload.Add("round_candidates", round_candidates, "uint32", 1);
  payload.Add("candidate_kind", candidate_kind, "uint8", 1);
  payload.Add("candidate_points", candidate_points, "uint32", 1);
  payload.Add("points", points, "int16", 3);

  // The depth thumbnails.
  std::vector<float> depth_time, depth_X_WC;
  std::vector<std::uint32_t> png_offsets{0};
  std::string pngs;
  for (const ReplayDepthImage& d : recorder.depth_images()) {
    depth_time.push_back(static_cast<float>(d.t_s));
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) depth_X_WC.push_back(static_cast<float>(d.X_WC.linear()(r, c)));
    }
    for (int k = 0; k < 3; ++k) depth_X_WC.push_back(static_cast<float>(d.X_WC.translation()[k]));
    pngs += d.png;
    png_offsets.push_back(static_cast<std::uint32_t>(pngs.size()));
  }
  payload.Add("depth_time", depth_time, "float32", 1);
  payload.Add("depth_X_WC", depth_X_WC, "float32", 12);
  payload.Add("depth_png_offsets", png_offsets, "uint32", 1);
  payload.AddBytes("depth_png", pngs);

  // The header.
  const json result = ResultJson(request, output);
  const CameraIntrinsics& K = output.resolved.camera.intrinsics;
  const Eigen::Matrix4d X_BC = output.resolved.camera.X_BC().matrix();
  json meta;
  meta["format"] = 1;
  char title[256];
  std::snprintf(title, sizeof(title), "%s, %s pair %d, %.3g m/s: %s in %.1f s",
                request.planner.c_str(), request.scene.c_str(), request.pair, request.speed_mps,
                ToString(trial.metrics.outcome), trial.metrics.flight_time_s);
  meta["title"] = title;
  meta["result"] = result;
  meta["start_W"] = Vec(output.pair.start_W);
  meta["goal_W"] = Vec(output.pair.goal_W);
  meta["goal_tolerance_m"] = output.resolved.trial.goal_tolerance_m;
  meta["vehicle_radius_m"] = radius_m;
  meta["region"] = output.scene.region.isEmpty() ? json(nullptr)
                                                 : json{{"min", Vec(output.scene.region.min())},
                                                        {"max", Vec(output.scene.region.max())}};
  json X = json::array();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) X.push_back(X_BC(r, c));
  }
  meta["camera"] = {{"width_px", K.width_px},
                    {"height_px", K.height_px},
                    {"fx_px", K.fx_px},
                    {"fy_px", K.fy_px},
                    {"cx_px", K.cx_px},
                    {"cy_px", K.cy_px},
                    {"min_range_m", K.min_range_m},
                    {"max_range_m", K.max_range_m},
                    {"X_BC_row_major", X},
                    {"thumb_downsample", options.depth_downsample},
                    {"depth_levels", options.depth_levels}};
  meta["trajectory_columns"] = {"t_s",   "x",      "y",      "z",      "vx",         "vy",
                                "vz",    "roll",   "pitch",  "yaw",    "x_ref",      "y_ref",
                                "z_ref", "vx_ref", "vy_ref", "vz_ref", "clearance_m"};
  meta["speed_max_mps"] = speed_max_mps;
  if (trial.metrics.outcome == TrialOutcome::kCollision && !trial.trajectory.empty()) {
    const TrialSample& s = trial.trajectory.back();
    meta["collision"] = {{"t_s", s.t_s}, {"p_W", Vec(s.p_WB)}};
  } else {
    meta["collision"] = nullptr;
  }
  if (!trial.trajectory.empty() && std::isfinite(closest_clearance_m)) {
    const TrialSample& s = trial.trajectory[closest];
    meta["closest"] = {
        {"t_s", s.t_s},
        {"p_W", Vec(s.p_WB)},
        {"clearance_m", closest_clearance_m},
        {"surface_W", Vec(SurfacePoint(scene, s.p_WB, closest_clearance_m + radius_m))}};
  } else {
    meta["closest"] = nullptr;
  }
  // The scene is drawn cut just above the vehicle's sphere at the flight's altitude, so one
  // sees into caves and between trunks from above (the page can lift or drop the cut).
  const bool cut = !scene.Bounds().isEmpty();
  meta["cut_z_m"] = cut ? json(std::max(output.pair.start_W.z(), output.pair.goal_W.z()) + radius_m)
                        : json(nullptr);
  meta["kinds"] = {"infeasible", "feasible", "chosen", "stop", "unchecked", "path"};
  json statuses = json::array();
  for (PlanStatus s :
       {PlanStatus::kCommitted, PlanStatus::kRecoveryTurn, PlanStatus::kNoFeasiblePlan,
        PlanStatus::kGoalReached, PlanStatus::kEmergencyStop, PlanStatus::kWaitingForData}) {
    ARCNAV_THROW_UNLESS(static_cast<int>(s) == static_cast<int>(statuses.size()),
                        "replay: PlanStatus values are no longer 0, 1, 2, ...");
    statuses.push_back(ToString(s));
  }
  meta["statuses"] = statuses;
  meta["notes"] = notes;
  meta["round_info_columns"] = {"status", "feasible", "evaluated", "depth", "note", "takeover"};
  meta["sections"] = payload.sections();
  meta["payload_bytes"] = payload.bytes().size();

  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
       << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
       << "<title>arcnav replay: " << HtmlEscape(title) << "</title>\n"
       << "<meta name=\"generator\" content=\"arcnav (docs/replay.md)\">\n</head><body>\n"
       << "<noscript>This replay needs JavaScript and WebGL.</noscript>\n"
       << "<script id=\"arcnav-replay-meta\" type=\"application/json\">" << ScriptSafeJson(meta)
       << "</script>\n"
       << "<script id=\"arcnav-replay-data\" type=\"application/octet-stream\" "
          "data-encoding=\"gzip+base64\">"
       << Base64(Gzip(payload.bytes())) << "</script>\n<script>" << bundle_js
       << "</script>\n</body></html>\n";
  return html.str();
}

std::string FindReplayBundle(std::string* why) {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("ARCNAV_REPLAY_BUNDLE"); env != nullptr && *env != '\0') {
    if (fs::is_regular_file(env)) return env;
    *why = std::string("ARCNAV_REPLAY_BUNDLE=") + env + " is not a file";
    return "";
  }
  for (const char* path : {ARCNAV_REPLAY_BUNDLE_BUILD, ARCNAV_REPLAY_BUNDLE_INSTALL}) {
    if (fs::is_regular_file(path)) return path;
  }
  std::string reason;
  // The build writes why it could not bundle the page next to where the bundle goes.
  std::ifstream missing(std::string(ARCNAV_REPLAY_BUNDLE_BUILD) + ".missing");
  std::getline(missing, reason);
  *why = std::string("the page script is not built (no ") + ARCNAV_REPLAY_BUNDLE_BUILD +
         (reason.empty() ? std::string(")") : "): " + reason) +
         "; run scripts/setup.sh (Node.js, npm ci in web/) and rebuild";
  return "";
}

ReplayWriteResult WriteReplay(const std::string& path, const FlightRequest& request,
                              const FlightOutput& output, const ReplayRecorder& recorder) {
  ReplayWriteResult r;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    std::string why;
    const std::string bundle_path = FindReplayBundle(&why);
    if (bundle_path.empty()) {
      r.message = "replay skipped: " + why;
      return r;
    }
    std::ifstream in(bundle_path, std::ios::binary);
    std::stringstream bundle;
    bundle << in.rdbuf();
    ARCNAV_THROW_UNLESS(in.good() || in.eof(), bundle_path << ": cannot read");
    const std::string html = ReplayPageHtml(bundle.str(), request, output, recorder);
    {
      std::ofstream out(path, std::ios::binary);
      out << html;
      ARCNAV_THROW_UNLESS(out.good(), path << ": cannot write");
    }
    r.written = true;
    r.bytes = html.size();
    r.write_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    char msg[512];
    std::snprintf(msg, sizeof(msg), "replay: %s (%.2f MB, written in %.2f s)", path.c_str(),
                  r.bytes / 1e6, r.write_s);
    r.message = msg;
  } catch (const std::exception& e) {
    r.written = false;
    r.message = std::string("replay skipped: ") + e.what();
  }
  return r;
}

CampaignReplays::CampaignReplays(bool enabled, const std::string& campaign_dir)
    : dir_(campaign_dir + "/replays") {
  if (!enabled) return;
  std::string why;
  if (FindReplayBundle(&why).empty()) {
    std::fprintf(stderr, "campaign: replays skipped: %s\n", why.c_str());
    return;
  }
  enabled_ = true;  // DIR/replays is made by the first Write (after a --fresh start moved DIR)
}

std::string CampaignReplays::FileName(const std::string& trial_id) {
  std::string name;
  for (char c : trial_id) {
    name += std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' ? c : '_';
  }
  return name + ".html";
}

void CampaignReplays::Write(const std::string& trial_id, const FlightRequest& request,
                            const FlightOutput& output, const ReplayRecorder& recorder,
                            nlohmann::json* record) const {
  if (!enabled_) return;
  std::error_code ignored;  // WriteReplay reports a directory that cannot be made
  std::filesystem::create_directories(dir_, ignored);
  const std::string name = FileName(trial_id);
  const ReplayWriteResult r = WriteReplay(dir_ + "/" + name, request, output, recorder);
  if (r.written) {
    (*record)["replay"] = "replays/" + name;
  } else {
    std::fprintf(stderr, "campaign: %s: %s\n", trial_id.c_str(), r.message.c_str());
  }
}

}  // namespace arcnav::cli
