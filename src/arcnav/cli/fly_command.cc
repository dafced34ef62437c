// arcnav fly: one simulated flight, with its metrics, trajectory and a top-down picture.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "arcnav/cli/commands.h"
#include "arcnav/cli/python_plot.h"
#include "arcnav/cli/replay.h"
#include "arcnav/cli/scene_files.h"
#include "arcnav/cli/snapshot.h"
#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/sim/flight.h"

namespace arcnav::cli {
namespace {

struct FlyArgs {
  FlightRequest request;
  CLI::Option* speed = nullptr;
  CLI::Option* density = nullptr;
  CLI::Option* sensing = nullptr;
  CLI::Option* branches = nullptr;
  double branches_per_trunk = 0.0;
  std::string config_file;
  std::vector<std::string> sets;
  std::string out = "out/fly";
  bool plot = true;
  bool replay = true;
  int snapshot_every = 0;
};

void WriteRoundLine(const RoundView& r, std::ostream* out) {
  const PlanDiagnostics& d = r.diagnostics;
  char line[320];
  std::snprintf(line, sizeof(line), "%.4f,%s,%s,%.3f,%.3f,%d,%d,%d,%d,%d,%lld,%.4f,%.4f,",
                ToSeconds(r.t_ns), ToString(d.status), r.pass.c_str(), r.speed_mps,
                r.takeover.v_W.norm(), d.candidates_evaluated, d.feasible_count, r.count_collision,
                r.count_unknown, r.count_limits, d.queries, d.cost, d.compute_ms);
  std::string reason = d.reason;  // free text: no commas in a CSV field
  std::replace(reason.begin(), reason.end(), ',', ';');
  *out << line << reason << "\n";
}

void Run(const FlyArgs& args) {
  FlightRequest request = args.request;
  YAML::Node config =
      args.config_file.empty() ? YAML::Node(YAML::NodeType::Map) : LoadYamlFile(args.config_file);
  for (const auto& s : args.sets) ApplyOverride(&config, s);
  const bool snapshots = args.snapshot_every > 0;
  request.config = config;
  if (args.branches->count() > 0) request.branches_per_trunk = args.branches_per_trunk;
  request = AdoptConfiguredValues(request, args.speed->count() > 0, args.density->count() > 0,
                                  args.sensing->count() > 0);
  std::filesystem::create_directories(args.out);
  const std::string snapshot_dir = args.out + "/snapshots";
  if (snapshots) std::filesystem::create_directories(snapshot_dir);
  std::vector<std::string> snapshot_paths;
  DepthFrame newest;
  int round = 0;

  const bool tty = isatty(STDERR_FILENO) != 0;
  auto last_print = std::chrono::steady_clock::now();
  // One line per planning round (rounds.csv): what each round decided and why.
  std::ofstream rounds_csv(args.out + "/rounds.csv");
  rounds_csv << "t_s,status,pass,speed_mps,takeover_speed_mps,candidates,feasible,collision,"
                "unknown,limits,queries,cost,compute_ms,reason\n";
  TrialObservers observers;
  observers.on_round = [&](const Planner& planner) {
    const RoundView& r = planner.last_round();
    WriteRoundLine(r, &rounds_csv);
    if (snapshots && !r.candidates.empty() && round++ % args.snapshot_every == 0) {
      snapshot_paths.push_back(WriteSnapshot(snapshot_dir, round - 1, r, newest));
    }
    if (!tty) return;
    const PlanDiagnostics& d = r.diagnostics;
    const double t = ToSeconds(r.t_ns);
    const auto now = std::chrono::steady_clock::now();
    if (now - last_print < std::chrono::milliseconds(250)) return;
    last_print = now;
    std::fprintf(stderr, "\r  t = %6.1f s  %-18s feasible %2d/%2d", t, ToString(d.status),
                 d.feasible_count, d.candidates_evaluated);
    std::fflush(stderr);
  };
  if (snapshots) observers.on_frame = [&](const DepthFrame& f) { newest = f; };
  ReplayRecorder replay;
  if (args.replay) replay.Attach(&observers);
  const FlightOutput out = Fly(request, observers, /*keep_round_details=*/snapshots || args.replay);
  if (tty) std::fprintf(stderr, "\r%60s\r", "");

  const nlohmann::json result = ResultJson(request, out);
  {
    std::ofstream f(args.out + "/result.json");
    f << result.dump(2) << "\n";
    ARCNAV_THROW_UNLESS(f.good(), "cannot write " << args.out << "/result.json");
  }
  {
    std::ofstream f(args.out + "/config.yaml");
    f << CanonicalYaml(out.resolved.document) << "\n";
  }
  WriteTrajectoryCsv(args.out + "/trajectory.csv", out.trial);
  rounds_csv.close();
  ARCNAV_THROW_UNLESS(!rounds_csv.fail(), "cannot write " << args.out << "/rounds.csv");
  if (args.plot) {
    std::vector<std::string> plot = WriteSceneFiles(out.scene, args.out);
    char title[256];
    std::snprintf(title, sizeof(title), "%s %s pair %d, %.3g m/s: %s in %.1f s",
                  request.planner.c_str(), request.scene.c_str(), request.pair, request.speed_mps,
                  result["outcome"].get<std::string>().c_str(), out.trial.metrics.flight_time_s);
    plot.insert(plot.end(), {"--trajectory", args.out + "/trajectory.csv", "--title", title,
                             "--out", args.out + "/topdown.png"});
    RunPythonScript("plot_scene.py", plot);
    for (const auto& base : snapshot_paths) {
      std::vector<std::string> snap{"--round", base, "--out", base + ".png"};
      if (!out.scene.obstacles.empty())
        snap.insert(snap.end(), {"--obstacles", args.out + "/obstacles.csv"});
      RunPythonScript("plot_snapshot.py", snap);
    }
  }
  if (args.replay) {
    const ReplayWriteResult r = WriteReplay(args.out + "/replay.html", request, out, replay);
    std::fprintf(r.written ? stdout : stderr, "%s\n", r.message.c_str());
  }
  const TrialMetrics& m = out.trial.metrics;
  std::printf(
      "%s: %s in %.2f s, path %.1f m, mean %.2f m/s, max %.2f m/s, effort %.1f, clearance %.2f m, "
      "plan p50 %.3f ms, %.1fx real time -> %s\n",
      request.planner.c_str(), ToString(m.outcome), m.flight_time_s, m.path_length_m,
      m.mean_speed_mps, m.max_speed_mps, m.control_effort, m.min_clearance_m, m.planner_ms_p50,
      result["realtime_factor"].get<double>(), args.out.c_str());
}

}  // namespace

void AddFlyCommand(CLI::App* app) {
  auto args = std::make_shared<FlyArgs>();
  auto* cmd =
      app->add_subcommand("fly", "Fly one simulated trial and write its metrics and picture");
  cmd->add_option("--scene", args->request.scene, "Scene name (forest, empty, ...)")
      ->capture_default_str();
  args->density =
      cmd->add_option("--density", args->request.density_per_m2, "Forest density [trunks/m^2]")
          ->capture_default_str();
  args->branches = cmd->add_option("--branches", args->branches_per_trunk,
                                   "Forest branches per trunk (thin obstacles; default: the "
                                   "configuration's scene.forest.branches.per_trunk, 0)");
  args->sensing = cmd->add_option("--sensing", args->request.sensing,
                                  "ideal (perfect depth and odometry) or realistic (the D455 "
                                  "stereo and VIO drift models, section sensing: docs/sensing.md)")
                      ->capture_default_str();
  cmd->add_option("--pair", args->request.pair, "Start-goal pair index")->capture_default_str();
  cmd->add_option("--run", args->request.run, "Repetition (> 0 perturbs the start)")
      ->capture_default_str();
  args->speed = cmd->add_option("--speed", args->request.speed_mps, "Cruise speed [m/s]")
                    ->capture_default_str();
  cmd->add_option("--planner", args->request.planner, "forward_arc, rappids or florence")
      ->capture_default_str();
  cmd->add_option("--seed", args->request.seed, "Scene and planner seed")->capture_default_str();
  cmd->add_option("--config", args->config_file,
                  "YAML configuration (sections: trial, vehicle, camera, scene, sensing, "
                  "<planner>)");
  cmd->add_option("--set", args->sets, "Override: section.key=value (repeatable)");
  cmd->add_option("--out", args->out, "Output directory")->capture_default_str();
  cmd->add_flag("!--no-plot", args->plot, "Skip the picture");
  cmd->add_flag("!--no-replay", args->replay, "Skip replay.html, the 3-D replay page");
  cmd->add_option(
      "--snapshots", args->snapshot_every,
      "Picture every K-th planning round: its candidates (Forward-Arc: the library) over the "
      "depth image and from above");
  cmd->callback([args] { Run(*args); });
}

}  // namespace arcnav::cli
