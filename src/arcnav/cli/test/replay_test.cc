// The replay writer on real flights: the page's header and payload decoded (base64, gzip,
// sections) and checked against the flight (trajectory, rounds, candidates, depth images,
// scene, closest approach, collision); and `arcnav fly` with and without the page script.
#include "arcnav/cli/replay.h"

#include <sys/wait.h>
#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <assimp/Importer.hpp>
#include <nlohmann/json.hpp>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string Between(const std::string& s, const std::string& open, const std::string& close) {
  const std::size_t a = s.find(open);
  EXPECT_NE(a, std::string::npos) << open;
  if (a == std::string::npos) return "";
  const std::size_t b = s.find(close, a + open.size());
  EXPECT_NE(b, std::string::npos) << close;
  return s.substr(a + open.size(), b - a - open.size());
}

std::string FromBase64(const std::string& in) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::string out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (char c : in) {
    if (c == '=') break;
    const int v = value(c);
    EXPECT_GE(v, 0) << "not base64: " << int{c};
    acc = acc << 6 | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((acc >> bits) & 0xFF));
    }
  }
  return out;
}

std::string Gunzip(const std::string& in) {
  z_stream z{};
  EXPECT_EQ(inflateInit2(&z, 15 + 16), Z_OK);
  std::string out;
  char buf[1 << 16];
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  z.avail_in = static_cast<uInt>(in.size());
  int rc = Z_OK;
  while (rc == Z_OK) {
    z.next_out = reinterpret_cast<Bytef*>(buf);
    z.avail_out = sizeof(buf);
    rc = inflate(&z, Z_NO_FLUSH);
    out.append(buf, sizeof(buf) - z.avail_out);
  }
  EXPECT_EQ(rc, Z_STREAM_END);
  inflateEnd(&z);
  return out;
}

// A page taken apart.
struct Page {
  json meta;
  std::string payload;
  std::string script;

  template <typename T>
  std::vector<T> Section(const std::string& name) const {
    const json& s = meta["sections"][name];
    const std::size_t offset = s["offset"], bytes = s["bytes"];
    EXPECT_EQ(offset % 4, 0u) << name;
    EXPECT_EQ(bytes % sizeof(T), 0u) << name;
    EXPECT_LE(offset + bytes, payload.size()) << name;
    std::vector<T> v(bytes / sizeof(T));
    if (!v.empty()) std::memcpy(v.data(), payload.data() + offset, bytes);
    return v;
  }
};

Page Parse(const std::string& html) {
  Page p;
  p.meta = json::parse(
      Between(html, "<script id=\"arcnav-replay-meta\" type=\"application/json\">", "</script>"));
  p.payload = Gunzip(
      FromBase64(Between(html,
                         "<script id=\"arcnav-replay-data\" type=\"application/octet-stream\" "
                         "data-encoding=\"gzip+base64\">",
                         "</script>")));
  p.script = Between(html, "</script>\n<script>", "</script>");
  EXPECT_EQ(p.payload.size(), p.meta["payload_bytes"].get<std::size_t>());
  return p;
}

struct Flight {
  FlightRequest request;
  FlightOutput output;
  std::unique_ptr<ReplayRecorder> recorder;
};

Flight FlyRecorded(FlightRequest request, const std::vector<std::string>& sets = {}) {
  Flight f;
  YAML::Node config(YAML::NodeType::Map);
  for (const auto& s : sets) ApplyOverride(&config, s);
  request.config = config;
  f.request = request;
  f.recorder = std::make_unique<ReplayRecorder>();
  TrialObservers observers;
  f.recorder->Attach(&observers);
  f.output = Fly(request, observers, /*keep_round_details=*/true);
  return f;
}

Eigen::Vector3d Row3(const std::vector<float>& v, std::size_t row, int columns, int first) {
  return {v[row * columns + first], v[row * columns + first + 1], v[row * columns + first + 2]};
}

// Width and height from a PNG's IHDR.
std::pair<int, int> PngSize(const std::string& png) {
  EXPECT_EQ(png.substr(1, 3), "PNG");
  EXPECT_EQ(png.substr(12, 4), "IHDR");
  auto be32 = [&](std::size_t at) {
    return int(std::uint8_t(png[at])) << 24 | int(std::uint8_t(png[at + 1])) << 16 |
           int(std::uint8_t(png[at + 2])) << 8 | int(std::uint8_t(png[at + 3]));
  };
  return {be32(16), be32(20)};
}

TEST(ReplayPageTest, ForestFlightDataMatchesTheFlight) {
  FlightRequest request;  // forest, ρ = 0.075, pair 0, 3 m/s, Forward-Arc, seed 1
  const Flight f = FlyRecorded(request);
  const TrialResult& trial = f.output.trial;
  ASSERT_EQ(trial.metrics.outcome, TrialOutcome::kSuccess);
  const std::string html = ReplayPageHtml("/* the bundle */", f.request, f.output, *f.recorder);
  const Page page = Parse(html);
  EXPECT_EQ(page.script, "/* the bundle */");
  const json& meta = page.meta;
  EXPECT_EQ(meta["format"], 1);
  EXPECT_EQ(meta["result"]["outcome"], "success");
  EXPECT_TRUE(meta["collision"].is_null());
  EXPECT_DOUBLE_EQ(meta["cut_z_m"].get<double>(), 1.5 + 0.3);  // just above the vehicle
  EXPECT_NE(html.find("<title>arcnav replay: forward_arc, forest pair 0"), std::string::npos);

  // The scene: ground and every trunk.
  const std::vector<char> glb = page.Section<char>("glb");
  Assimp::Importer importer;
  const aiScene* s = importer.ReadFileFromMemory(glb.data(), glb.size(), 0, "glb");
  ASSERT_NE(s, nullptr) << importer.GetErrorString();
  std::size_t trunk_vertices = 0;
  for (unsigned i = 0; i < s->mNumMeshes; ++i) {
    if (std::string(s->mMeshes[i]->mName.C_Str()) == "cylinders") {
      trunk_vertices = s->mMeshes[i]->mNumVertices;
    }
  }
  EXPECT_EQ(trunk_vertices, f.output.scene.scene.cylinders().size() * (2 * 12 + 2));

  // The trajectory: 20 Hz from the 100 Hz record, ending at the flight's last sample.
  const int columns = meta["sections"]["trajectory"]["columns"];
  ASSERT_EQ(columns, 17);
  const std::vector<float> traj = page.Section<float>("trajectory");
  const std::size_t rows = traj.size() / columns;
  EXPECT_EQ(rows, (trial.trajectory.size() + 4) / 5 + ((trial.trajectory.size() - 1) % 5 != 0));
  EXPECT_FLOAT_EQ(traj[0], 0.0f);
  EXPECT_FLOAT_EQ(traj[(rows - 1) * columns], static_cast<float>(trial.trajectory.back().t_s));
  for (std::size_t r = 1; r + 1 < rows; ++r) {
    EXPECT_NEAR(traj[r * columns] - traj[(r - 1) * columns], 0.05, 1e-4);
    EXPECT_LT((Row3(traj, r, columns, 1) - trial.trajectory[5 * r].p_WB).norm(), 1e-4);
    EXPECT_LT((Row3(traj, r, columns, 10) - trial.trajectory[5 * r].p_ref_W).norm(), 1e-4);
  }

  // The closest approach: over the 100 Hz record, so no nearer than the metrics (physics
  // rate) and at most a few centimetres farther; its surface point is on the surface.
  const double closest = meta["closest"]["clearance_m"];
  EXPECT_GE(closest, trial.metrics.min_clearance_m - 1e-9);
  EXPECT_LT(closest, trial.metrics.min_clearance_m + 0.03);
  for (std::size_t r = 0; r < rows; ++r) EXPECT_GE(traj[r * columns + 16], closest - 1e-5);
  const Eigen::Vector3d p(meta["closest"]["p_W"][0], meta["closest"]["p_W"][1],
                          meta["closest"]["p_W"][2]);
  const Eigen::Vector3d q(meta["closest"]["surface_W"][0], meta["closest"]["surface_W"][1],
                          meta["closest"]["surface_W"][2]);
  EXPECT_LT(f.output.scene.scene.DistanceToSurface(q), 0.01);
  EXPECT_NEAR((p - q).norm(), closest + f.output.resolved.vehicle.radius_m, 0.01);

  // The rounds: one per planning round, 12 Hz, with their candidates.
  const std::vector<float> t = page.Section<float>("round_time");
  const std::vector<float> anchor = page.Section<float>("round_anchor");
  const std::vector<std::int32_t> info = page.Section<std::int32_t>("round_info");
  const std::vector<std::uint32_t> rc = page.Section<std::uint32_t>("round_candidates");
  const std::vector<std::uint8_t> kind = page.Section<std::uint8_t>("candidate_kind");
  const std::vector<std::uint32_t> cp = page.Section<std::uint32_t>("candidate_points");
  const std::vector<std::int16_t> points = page.Section<std::int16_t>("points");
  ASSERT_EQ(t.size(), static_cast<std::size_t>(trial.metrics.rounds));
  ASSERT_EQ(info.size(), 6 * t.size());
  ASSERT_EQ(rc.size(), t.size() + 1);
  ASSERT_EQ(cp.size(), kind.size() + 1);
  EXPECT_EQ(rc.back(), kind.size());
  EXPECT_EQ(cp.back() * 3, points.size());
  const int committed = static_cast<int>(PlanStatus::kCommitted);
  int rounds_committed = 0;
  for (std::size_t r = 0; r < t.size(); ++r) {
    if (r > 0) {
      EXPECT_NEAR(t[r] - t[r - 1], 1.0 / 12.0, 2e-3);
    }
    const int status = info[6 * r], feasible = info[6 * r + 1];
    int chosen = 0, stops = 0, good = 0, library = 0;
    for (std::uint32_t c = rc[r]; c < rc[r + 1]; ++c) {
      const auto k = static_cast<CandidateKind>(kind[c]);
      chosen += k == CandidateKind::kChosen;
      stops += k == CandidateKind::kStop;
      good += k == CandidateKind::kChosen || k == CandidateKind::kFeasible;
      if (k != CandidateKind::kStop && k != CandidateKind::kPath) {
        ++library;
        EXPECT_EQ(cp[c + 1] - cp[c], 8u);
        // Every primitive starts at the takeover state.
        const Eigen::Vector3d first(points[3 * cp[c]], points[3 * cp[c] + 1],
                                    points[3 * cp[c] + 2]);
        EXPECT_LT(first.norm(), 1.0) << "round " << r;  // centimetres
      }
    }
    if (status == committed) {
      ++rounds_committed;
      EXPECT_EQ(chosen, 1) << "round " << r;
      EXPECT_EQ(stops, 1) << "round " << r;
      EXPECT_EQ(library, 15) << "round " << r;
      EXPECT_EQ(info[6 * r + 5], 1);  // a takeover point
      EXPECT_EQ(good, feasible) << "round " << r;
    } else {
      EXPECT_EQ(chosen, 0) << "round " << r;
    }
    // The takeover lies on the reference one period ahead: near the vehicle then.
    if (info[6 * r + 5] == 1) {
      const Eigen::Vector3d a(anchor[3 * r], anchor[3 * r + 1], anchor[3 * r + 2]);
      const std::size_t k = std::min(trial.trajectory.size() - 1,
                                     static_cast<std::size_t>(std::lround(t[r] * 100.0 + 8)));
      EXPECT_LT((a - trial.trajectory[k].p_ref_W).norm(), 0.1) << "round " << r;
    }
    EXPECT_GE(info[6 * r + 3], 0) << "round " << r;  // a depth image (frames come first)
  }
  EXPECT_GT(rounds_committed, 0.9 * t.size());

  // Depth thumbnails: one per round (30 Hz frames, 12 Hz rounds), 106 x 60 PNGs.
  const std::vector<std::uint32_t> offsets = page.Section<std::uint32_t>("depth_png_offsets");
  const std::vector<char> pngs = page.Section<char>("depth_png");
  const std::vector<float> depth_t = page.Section<float>("depth_time");
  EXPECT_EQ(depth_t.size(), t.size());
  ASSERT_EQ(offsets.size(), depth_t.size() + 1);
  EXPECT_EQ(offsets.back(), pngs.size());
  for (std::size_t d = 0; d < depth_t.size(); ++d) {
    const auto [w, h] = PngSize(std::string(pngs.data() + offsets[d], offsets[d + 1] - offsets[d]));
    EXPECT_EQ(w, 106);
    EXPECT_EQ(h, 60);
    EXPECT_LE(depth_t[d], t[d] + 1e-6);
    EXPECT_GT(depth_t[d], t[d] - 1.0 / 30.0 - 1e-3);
  }
  // The header names the camera the frustum is drawn from.
  EXPECT_EQ(meta["camera"]["width_px"], 424);
  EXPECT_EQ(meta["camera"]["X_BC_row_major"].size(), 16u);
}

TEST(ReplayPageTest, DisasterSceneIsCutAndDecimated) {
  FlightRequest request;
  request.scene = "sewer1";
  const Flight f = FlyRecorded(request);
  const Page page = Parse(ReplayPageHtml("", f.request, f.output, *f.recorder));
  ASSERT_FALSE(page.meta["cut_z_m"].is_null());
  EXPECT_DOUBLE_EQ(page.meta["cut_z_m"].get<double>(),
                   std::max(f.output.pair.start_W.z(), f.output.pair.goal_W.z()) + 0.3);
  const std::vector<char> glb = page.Section<char>("glb");
  Assimp::Importer importer;
  const aiScene* s = importer.ReadFileFromMemory(glb.data(), glb.size(), 0, "glb");
  ASSERT_NE(s, nullptr) << importer.GetErrorString();
  std::size_t mesh_triangles = 0;
  for (unsigned i = 0; i < s->mNumMeshes; ++i) {
    if (std::string(s->mMeshes[i]->mName.C_Str()).rfind("mesh_", 0) == 0) {
      mesh_triangles += s->mMeshes[i]->mNumFaces;
    }
  }
  std::size_t scene_triangles = 0;
  for (const TriangleMesh& m : f.output.scene.scene.meshes_W())
    scene_triangles += m.triangles.size();
  EXPECT_GT(mesh_triangles, scene_triangles / 10);
  EXPECT_LT(mesh_triangles, scene_triangles / 2);
}

TEST(ReplayPageTest, CollisionIsMarkedWhereTheFlightEnds) {
  // Florence, the baseline, runs into a wall of sewer6 (pair 0, 35.7 s): its collision is the
  // paper's (every planner is judged with the same vehicle radius, vehicle.radius_m).
  FlightRequest request;
  request.scene = "sewer6";
  request.planner = "florence";
  const Flight f = FlyRecorded(request);
  ASSERT_EQ(f.output.trial.metrics.outcome, TrialOutcome::kCollision);
  const Page page = Parse(ReplayPageHtml("", f.request, f.output, *f.recorder));
  const json& c = page.meta["collision"];
  ASSERT_FALSE(c.is_null());
  EXPECT_DOUBLE_EQ(c["t_s"].get<double>(), f.output.trial.trajectory.back().t_s);
  const Eigen::Vector3d p(c["p_W"][0], c["p_W"][1], c["p_W"][2]);
  EXPECT_LT((p - f.output.trial.trajectory.back().p_WB).norm(), 1e-9);
  // The record is at 100 Hz, the collision check at the physics rate: the last sample is at
  // most one record period of flight from the contact.
  const double period_s = 1.0 / f.output.resolved.trial.record_rate_hz;
  EXPECT_LE(page.meta["closest"]["clearance_m"].get<double>(),
            f.output.trial.metrics.max_speed_mps * period_s);
}

// The baselines' rounds come from the same generic view: RAPPIDS shows the trajectory it
// committed (it stops at the first feasible candidate), Florence every motion it weighed.
TEST(ReplayPageTest, OtherPlannersGiveTheirOwnCandidates) {
  for (const char* planner : {"rappids", "florence"}) {
    FlightRequest request;
    request.planner = planner;
    request.config = ParseYaml(
        "scene: {forest: {goal_distance_m: 20, length_m: 30, width_m: 30, pair_spread_m: 20}}",
        "test");
    const Flight f = FlyRecorded(request);
    ASSERT_EQ(f.recorder->rounds().size(), static_cast<std::size_t>(f.output.trial.metrics.rounds));
    int with_candidates = 0, chosen = 0;
    for (const ReplayRound& r : f.recorder->rounds()) {
      EXPECT_GE(r.depth, 0);
      with_candidates += r.candidates.empty() ? 0 : 1;
      for (const ReplayCandidate& c : r.candidates) chosen += c.kind == CandidateKind::kChosen;
      if (std::string(planner) == "rappids") {
        EXPECT_LE(r.candidates.size(), 1u);
      }
    }
    EXPECT_GT(with_candidates, f.output.trial.metrics.rounds / 2) << planner;
    EXPECT_GT(chosen, 0) << planner;
  }
}

TEST(ReplayPageTest, ScriptThatCannotBeInlinedIsRefused) {
  FlightRequest request;
  request.scene = "empty";
  const Flight f = FlyRecorded(request);
  EXPECT_THROW(ReplayPageHtml("var s = '</SCRIPT>';", f.request, f.output, *f.recorder),
               InputError);
  EXPECT_THROW(ReplayPageHtml("var s = '<!--';", f.request, f.output, *f.recorder), InputError);
  ReplayOptions bad;
  bad.candidate_samples = 1;
  EXPECT_THROW(ReplayRecorder{bad}, InputError);
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int RunShell(const std::string& line) {
  const int status = std::system(line.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(FlyReplayTest, WrittenBesideTheFlightOrSkippedWithTheReason) {
  const fs::path dir = fs::path(ARCNAV_TEST_TMPDIR) / "fly";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string fly = std::string("'") + ARCNAV_BINARY +
                          "' fly --scene forest --no-plot --out '" + dir.string() + "/";
  // No page script: the flight succeeds, says why there is no replay, writes no page.
  ASSERT_EQ(RunShell("ARCNAV_REPLAY_BUNDLE=/nonexistent/replay.js " + fly + "a' >'" + dir.string() +
                     "/a.out' 2>'" + dir.string() + "/a.err'"),
            0);
  EXPECT_TRUE(fs::exists(dir / "a" / "result.json"));
  EXPECT_FALSE(fs::exists(dir / "a" / "replay.html"));
  EXPECT_NE(ReadText((dir / "a.err").string())
                .find("replay skipped: ARCNAV_REPLAY_BUNDLE=/nonexistent/replay.js is not a file"),
            std::string::npos)
      << ReadText((dir / "a.err").string());
  // A page script: the page holds it and the flight's data.
  { std::ofstream(dir / "bundle.js") << "window.arcnavTestBundle = 1;"; }
  ASSERT_EQ(RunShell("ARCNAV_REPLAY_BUNDLE='" + (dir / "bundle.js").string() + "' " + fly +
                     "b' >'" + dir.string() + "/b.out'"),
            0);
  const std::string html = ReadText((dir / "b" / "replay.html").string());
  EXPECT_NE(html.find("<script>window.arcnavTestBundle = 1;</script>"), std::string::npos);
  const Page page = Parse(html);
  EXPECT_EQ(page.meta["result"]["outcome"], "success");
  EXPECT_NE(ReadText((dir / "b.out").string()).find("replay: " + dir.string() + "/b/replay.html ("),
            std::string::npos);
  // --no-replay: none.
  ASSERT_EQ(RunShell(fly + "c' --no-replay >/dev/null"), 0);
  EXPECT_FALSE(fs::exists(dir / "c" / "replay.html"));
}

// rounds.csv: one line per planning round, in time order, with what it decided.
TEST(FlyRoundsTest, OneLinePerRoundWithItsDecision) {
  const fs::path dir = fs::path(ARCNAV_TEST_TMPDIR) / "fly_rounds";
  fs::remove_all(dir);
  ASSERT_EQ(RunShell(std::string("'") + ARCNAV_BINARY +
                     "' fly --scene forest --no-plot --no-replay --out '" + dir.string() +
                     "' >/dev/null"),
            0);
  const nlohmann::json result = nlohmann::json::parse(ReadText((dir / "result.json").string()));
  std::istringstream csv(ReadText((dir / "rounds.csv").string()));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line,
            "t_s,status,pass,speed_mps,takeover_speed_mps,candidates,feasible,collision,unknown,"
            "limits,queries,cost,compute_ms,reason");
  std::vector<std::vector<std::string>> rows;
  while (std::getline(csv, line)) {
    std::vector<std::string> fields;
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, ',')) fields.push_back(field);
    if (!line.empty() && line.back() == ',') fields.emplace_back();
    ASSERT_EQ(fields.size(), 14u) << line;
    rows.push_back(fields);
  }
  ASSERT_EQ(static_cast<int>(rows.size()), result.at("rounds").get<int>());
  for (std::size_t i = 1; i < rows.size(); ++i) {
    EXPECT_GT(std::stod(rows[i][0]), std::stod(rows[i - 1][0])) << "row " << i;
  }
  EXPECT_EQ(rows.front()[1], "committed");
  EXPECT_EQ(rows.front()[2], "nominal");
  EXPECT_DOUBLE_EQ(std::stod(rows.front()[3]), result.at("speed_mps").get<double>());
  ASSERT_EQ(result.at("outcome"), "success");
  EXPECT_EQ(rows.back()[1], "goal_reached");
  EXPECT_EQ(rows.back()[13], "stop at the goal");
}

TEST(CampaignReplaysTest, FileNamesAreSafe) {
  EXPECT_EQ(CampaignReplays::FileName("forward_arc/forest/0.075/3/1/0/0"),
            "forward_arc_forest_0.075_3_1_0_0.html");
  EXPECT_EQ(CampaignReplays::FileName("rappids/mesh:/a b/c.obj/0/3/1/0/0"),
            "rappids_mesh__a_b_c.obj_0_3_1_0_0.html");
}

TEST(CampaignReplaysTest, WrittenPerTrialAndLinkedByTheReport) {
  if (std::system("/usr/bin/python3 -c 'import matplotlib, numpy' >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "/usr/bin/python3 with matplotlib and numpy is needed for the report";
  }
  const fs::path dir = fs::path(ARCNAV_TEST_TMPDIR) / "campaign";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "bundle.js") << "window.arcnavTestBundle = 2;";
  std::ofstream(dir / "spec.yaml")
      << "name: replays\n"
         "planners: [forward_arc, rappids]\n"
         "scenes:\n"
         "  - {name: forest, densities_per_m2: [0.05], seeds: [1], pairs: [0]}\n"
         "speeds_mps: [3]\n"
         "runs: 1\n"
         "overrides: {trial: {timeout_base_s: 3.0, timeout_factor: 0.0}}\n";
  const std::string arcnav = std::string("'") + ARCNAV_BINARY + "'";
  const std::string env = "ARCNAV_REPLAY_BUNDLE='" + (dir / "bundle.js").string() + "' ";
  const std::string campaign = (dir / "c").string();
  ASSERT_EQ(RunShell(env + arcnav + " campaign '" + (dir / "spec.yaml").string() + "' --out '" +
                     campaign + "' --jobs 2 --replays >/dev/null 2>&1"),
            0);
  std::vector<json> records;
  {
    std::ifstream in(campaign + "/trials.jsonl");
    for (std::string l; std::getline(in, l);) records.push_back(json::parse(l));
  }
  ASSERT_EQ(records.size(), 2u);
  for (const json& r : records) {
    const std::string rel = r.at("replay");
    EXPECT_EQ(rel, "replays/" + CampaignReplays::FileName(r["trial_id"]));
    const Page page = Parse(ReadText(campaign + "/" + rel));
    EXPECT_EQ(page.script, "window.arcnavTestBundle = 2;");
    EXPECT_EQ(page.meta["result"]["outcome"], r["outcome"]);
    EXPECT_EQ(page.meta["result"]["planner"], r["planner"]);
  }
  const std::string report = (dir / "r").string();
  ASSERT_EQ(RunShell(arcnav + " report '" + campaign + "' --out '" + report +
                     "' --no-obstacles >/dev/null 2>&1"),
            0);
  const std::string index = ReadText(report + "/index.html");
  const json summary = json::parse(ReadText(report + "/summary.json"));
  ASSERT_EQ(summary["replays"].size(), 2u);
  for (const json& link : summary["replays"]) {
    const std::string href = link["href"];
    EXPECT_EQ(href.rfind("../c/replays/", 0), 0u) << href;
    EXPECT_TRUE(fs::is_regular_file(fs::path(report) / href)) << href;
    EXPECT_NE(index.find("href='" + href + "'"), std::string::npos) << href;
  }
  EXPECT_EQ(RunShell("/usr/bin/python3 '" + std::string(ARCNAV_SOURCE_DIR) +
                     "/python/report.py' --check '" + report + "' >/dev/null 2>&1"),
            0);
  // Without --replays: no pages, no links.
  const std::string plain = (dir / "p").string();
  ASSERT_EQ(RunShell(env + arcnav + " campaign '" + (dir / "spec.yaml").string() + "' --out '" +
                     plain + "' >/dev/null 2>&1"),
            0);
  EXPECT_FALSE(fs::exists(plain + "/replays"));
  EXPECT_EQ(ReadText(plain + "/trials.jsonl").find("\"replay\""), std::string::npos);
}

}  // namespace
}  // namespace arcnav::cli
