#include "arcnav/cli/snapshot.h"

#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

#include "arcnav/common/check.h"
#include "arcnav/scene/depth_png.h"

namespace arcnav::cli {
namespace {

void WriteSamples(std::FILE* f, const char* kind, int index, const char* verdict, int selected,
                  const Trajectory& trajectory) {
  const double T = trajectory.duration_s();
  for (double t = 0.0; t <= T + 1e-9; t += 0.05) {
    const Eigen::Vector3d p = trajectory.Evaluate(t).p_W;
    std::fprintf(f, "%s,%d,%s,%d,%.3f,%.4f,%.4f,%.4f\n", kind, index, verdict, selected, t, p.x(),
                 p.y(), p.z());
  }
}

}  // namespace

std::string WriteSnapshot(const std::string& dir, int index, const RoundView& r,
                          const DepthFrame& newest) {
  char base[64];
  std::snprintf(base, sizeof(base), "round_%04d", index);
  const std::string path = dir + "/" + base;
  std::FILE* f = std::fopen((path + ".csv").c_str(), "w");
  ARCNAV_THROW_UNLESS(f != nullptr, path << ".csv: cannot write");
  std::fprintf(f, "kind,index,verdict,selected,t_s,x,y,z\n");
  for (std::size_t i = 0; i < r.candidates.size(); ++i) {
    const CandidateView& rec = r.candidates[i];
    const int selected = static_cast<int>(i) == r.chosen ? 1 : 0;
    if (rec.trajectory) {
      WriteSamples(f, "primitive", static_cast<int>(i), ToString(rec.verdict), selected,
                   *rec.trajectory);
    }
    if (selected == 1 && rec.stop) {
      WriteSamples(f, "stop", static_cast<int>(i), ToString(rec.verdict), 1, *rec.stop);
    }
  }
  std::fclose(f);

  nlohmann::json j;
  const CameraIntrinsics& k = newest.intrinsics;
  j["intrinsics"] = {{"width_px", k.width_px},
                     {"height_px", k.height_px},
                     {"fx_px", k.fx_px},
                     {"fy_px", k.fy_px},
                     {"cx_px", k.cx_px},
                     {"cy_px", k.cy_px},
                     {"max_range_m", k.max_range_m}};
  nlohmann::json X = nlohmann::json::array();
  for (int row = 0; row < 4; ++row) {
    nlohmann::json line = nlohmann::json::array();
    for (int col = 0; col < 4; ++col) line.push_back(newest.X_WC.matrix()(row, col));
    X.push_back(line);
  }
  j["X_WC"] = X;
  j["t_k_s"] = ToSeconds(r.t_ns);
  j["takeover_p_W"] = {r.takeover.p_W.x(), r.takeover.p_W.y(), r.takeover.p_W.z()};
  j["chosen"] = r.chosen;
  j["status"] = ToString(r.diagnostics.status);
  j["reason"] = r.diagnostics.reason;
  j["pass"] = r.pass;
  j["narrow"] = r.pass == "narrow";
  j["counts"] = {
      {"collision", r.count_collision}, {"unknown", r.count_unknown}, {"limits", r.count_limits}};
  if (r.guidance_cell_m > 0.0) {
    nlohmann::json gp = nlohmann::json::array(), gb = nlohmann::json::array();
    for (const Eigen::Vector3d& q : r.guidance_path) gp.push_back({q.x(), q.y()});
    for (const Eigen::Vector2d& q : r.guidance_blocked) gb.push_back({q.x(), q.y()});
    j["guidance"] = {{"path", gp}, {"blocked", gb}, {"cell_m", r.guidance_cell_m}};
  }
  std::ofstream(path + ".json") << j.dump(2) << "\n";

  WriteDepthPngMillimetres(path + "_depth.png", newest);
  return path;
}

}  // namespace arcnav::cli
