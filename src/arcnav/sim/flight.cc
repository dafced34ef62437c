#include "arcnav/sim/flight.h"

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <random>
#include <set>
#include <sstream>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/planners/planner_factory.h"
#include "arcnav/sim/pair_check.h"

namespace arcnav {
namespace {

// Start perturbation for repeated runs (DESIGN §8: each run perturbs the start by its seed).
constexpr double kStartPerturbationRadiusM = 0.5;
constexpr double kStartPerturbationYawRad = 0.2;

YAML::Node Section(const YAML::Node& document, const std::string& key) {
  return SectionOf(document, key);
}

PlannerInputs PlannerInputsOf(const FlightRequest& request, const ResolvedFlight& resolved) {
  PlannerInputs in;
  in.speed_mps = request.speed_mps;
  in.speed_source = request.sources.speed;
  in.seed = request.seed;
  in.seed_source = request.sources.seed;
  in.vehicle_radius_m = resolved.vehicle.radius_m;
  return in;
}

}  // namespace

void CheckConfigDocument(const YAML::Node& document) {
  std::set<std::string> known{"trial", "vehicle", "camera", "scene", "sensing"};
  for (const auto& p : PlannerNames()) known.insert(p);
  CheckSections(document, known);
}

FlightRequest AdoptConfiguredValues(FlightRequest request, bool speed_given, bool density_given,
                                    bool sensing_given) {
  if (!request.config.IsDefined() || !request.config.IsMap()) return request;
  const YAML::Node planner = Section(request.config, request.planner);
  if (!speed_given) {
    try {
      if (auto v = ReadDottedKey<double>(planner, SpeedKey(request.planner))) {
        request.speed_mps = *v;
      }
    } catch (const InputError&) {  // an unknown planner: ResolveFlight reports it
    }
  }
  if (!density_given && request.scene == "forest") {
    if (auto v = ReadDottedKey<double>(Section(request.config, "scene"), "forest.density_per_m2")) {
      request.density_per_m2 = *v;
    }
  }
  if (!sensing_given) {
    if (auto v = ReadDottedKey<std::string>(Section(request.config, "sensing"), "mode")) {
      request.sensing = *v;
    }
  }
  return request;
}

ResolvedFlight ResolveFlight(const FlightRequest& request) {
  CheckConfigDocument(request.config);
  CheckPlannerName(request.planner);
  CheckInRange(request.sources.speed, request.speed_mps, 0.1, 20.0);
  ARCNAV_THROW_UNLESS(request.pair >= 0, "pair: must be >= 0, got " << request.pair);
  ARCNAV_THROW_UNLESS(request.run >= 0, "run: must be >= 0, got " << request.run);
  ResolvedFlight r;
  r.trial = LoadOptions<TrialOptions>(Section(request.config, "trial"), "trial");
  CheckTrialTimeOptions(r.trial);
  r.vehicle = LoadOptions<VehicleParams>(Section(request.config, "vehicle"), "vehicle");
  r.camera = LoadOptions<DepthCameraOptions>(Section(request.config, "camera"), "camera");
  YAML::Node scene_node = Section(request.config, "scene");
  if (request.scene == "forest") {
    scene_node = WithFlagValue(scene_node, "scene", "forest.density_per_m2", request.density_per_m2,
                               request.sources.density);
  }
  if (request.branches_per_trunk) {
    ARCNAV_THROW_UNLESS(request.scene == "forest", request.sources.branches
                                                       << ": only a forest has branches (scene '"
                                                       << request.scene << "')");
    scene_node = WithFlagValue(scene_node, "scene", "forest.branches.per_trunk",
                               *request.branches_per_trunk, request.sources.branches);
  }
  r.scene = LoadOptions<SceneOptions>(scene_node, "scene");
  ParseSensingMode(request.sensing, request.sources.sensing);
  r.sensing =
      LoadOptions<SensingOptions>(WithFlagValue(Section(request.config, "sensing"), "sensing",
                                                "mode", request.sensing, request.sources.sensing),
                                  "sensing");
  r.planner_options = ResolvePlannerSection(
      request.planner, Section(request.config, request.planner), PlannerInputsOf(request, r));
  YAML::Node document(YAML::NodeType::Map);
  document["trial"] = SaveOptions(r.trial);
  document["vehicle"] = SaveOptions(r.vehicle);
  document["camera"] = SaveOptions(r.camera);
  document["scene"] = SaveOptions(r.scene);
  if (r.sensing.realistic()) document["sensing"] = SaveOptions(r.sensing);
  document[request.planner] = r.planner_options;
  r.document.reset(document);  // rebind the handle (operator= would write through)
  r.config_hash = HashHex(CanonicalYaml(r.document));
  return r;
}

std::unique_ptr<PreparedFlight> PrepareFlight(const FlightRequest& request) {
  auto out = std::make_unique<PreparedFlight>();
  out->resolved = ResolveFlight(request);
  out->scene = MakeScene(request.scene, out->resolved.scene, request.seed);
  ARCNAV_THROW_UNLESS(request.pair < static_cast<int>(out->scene.pairs.size()),
                      "pair: scene '" << request.scene << "' has " << out->scene.pairs.size()
                                      << " pairs (0.." << out->scene.pairs.size() - 1 << "), got "
                                      << request.pair);
  out->pair = out->scene.pairs[request.pair];
  if (request.run > 0) {
    std::seed_seq seq{
        static_cast<std::uint32_t>(request.seed), static_cast<std::uint32_t>(request.seed >> 32),
        static_cast<std::uint32_t>(request.pair), static_cast<std::uint32_t>(request.run)};
    std::mt19937_64 rng(seq);
    const double r = kStartPerturbationRadiusM * std::sqrt(UniformFromBits(rng()));
    const double a = 2.0 * M_PI * UniformFromBits(rng());
    out->pair.start_W += Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.0);
    out->pair.start_yaw_rad += kStartPerturbationYawRad * (2.0 * UniformFromBits(rng()) - 1.0);
  }
  CheckPair(
      out->scene, out->pair, out->resolved.trial, out->resolved.vehicle.radius_m, request.speed_mps,
      "scene '" + request.scene + "' pair " + std::to_string(request.pair) +
          (request.run > 0 ? " run " + std::to_string(request.run) + " (start perturbed)" : ""));
  SimulatorSetup& setup = out->setup;
  setup.scene = &out->scene.scene;
  setup.camera = out->resolved.camera;
  setup.vehicle = out->resolved.vehicle;
  setup.start_W = out->pair.start_W;
  setup.start_yaw_rad = out->pair.start_yaw_rad;
  setup.goal_W = out->pair.goal_W;
  setup.speed_mps = request.speed_mps;
  setup.trial = out->resolved.trial;
  setup.sensing = out->resolved.sensing;
  setup.sensing_seed = SensingSeed(request.seed, request.pair, request.run);
  std::ostringstream d;
  d << request.scene;
  if (request.scene == "forest") {
    d << " (density " << request.density_per_m2;
    const double branches = out->resolved.scene.forest.branches.per_trunk;
    if (branches > 0.0) d << ", " << branches << " branches per trunk";
    d << ")";
  }
  if (out->resolved.sensing.realistic()) d << ", realistic sensing";
  d << " seed " << request.seed << " pair " << request.pair;
  if (request.run > 0) d << " run " << request.run;
  d << ": (" << out->pair.start_W.x() << ", " << out->pair.start_W.y() << ") -> ("
    << out->pair.goal_W.x() << ", " << out->pair.goal_W.y() << "), "
    << (out->pair.goal_W - out->pair.start_W).norm() << " m";
  out->description = d.str();
  return out;
}

std::unique_ptr<Planner> MakeFlightPlanner(const FlightRequest& request,
                                           const ResolvedFlight& resolved) {
  return MakePlanner(request.planner, Section(request.config, request.planner),
                     PlannerInputsOf(request, resolved));
}

FlightOutput Fly(const FlightRequest& request, const TrialObservers& observers,
                 bool keep_round_details) {
  std::unique_ptr<PreparedFlight> flight = PrepareFlight(request);
  std::unique_ptr<Planner> planner = MakeFlightPlanner(request, flight->resolved);
  planner->KeepRoundDetails(keep_round_details);
  FlightOutput out;
  out.trial = RunTrial(flight->setup, planner.get(), observers);
  out.resolved = std::move(flight->resolved);
  out.pair = flight->pair;
  out.scene = std::move(flight->scene);
  return out;
}

const std::vector<std::string>& WallClockKeys() {
  static const std::vector<std::string> keys{"planner_ms_p50", "planner_ms_p99", "planner_ms_max",
                                             "wall_time_s",    "render_ms_mean", "realtime_factor"};
  return keys;
}

nlohmann::json ResultJson(const FlightRequest& request, const FlightOutput& output) {
  const TrialMetrics& m = output.trial.metrics;
  nlohmann::json j;
  j["outcome"] = ToString(m.outcome);
  j["flight_time_s"] = m.flight_time_s;
  j["path_length_m"] = m.path_length_m;
  j["control_effort"] = m.control_effort;
  j["max_speed_mps"] = m.max_speed_mps;
  j["mean_speed_mps"] = m.mean_speed_mps;
  j["min_clearance_m"] = m.min_clearance_m;
  j["final_goal_distance_m"] = m.final_goal_distance_m;
  j["max_tracking_error_m"] = m.max_tracking_error_m;
  j["rounds"] = m.rounds;
  j["rounds_no_feasible"] = m.rounds_no_feasible;
  j["emergency_stops"] = m.emergency_stops;
  j["stops"] = m.stops;
  j["mean_feasible_fraction"] = m.mean_feasible_fraction;
  // Where the flight time went (TimeBreakdown in sim/metrics.h); the parts sum to it.
  j["time_take_off_s"] = m.time.take_off_s;
  j["time_at_rest_s"] = m.time.at_rest_s;
  j["time_turning_in_place_s"] = m.time.turning_in_place_s;
  j["time_goal_approach_s"] = m.time.goal_approach_s;
  j["time_narrow_pass_s"] = m.time.narrow_pass_s;
  j["time_below_80pct_s"] = m.time.below_80pct_s;
  j["time_cruise_s"] = m.time.cruise_s;
  j["time_limit_s"] = output.trial.time_limit_s;
  j["failure_mode"] = output.trial.failure_mode;
  if (m.outcome == TrialOutcome::kCollision) {
    j["collision_reference_clearance_m"] = output.trial.collision_reference_clearance_m;
    j["collision_tracking_error_m"] = output.trial.collision_tracking_error_m;
    j["collision_odometry_error_m"] = output.trial.collision_odometry_error_m;
    j["collision_branch_diameter_m"] = output.trial.collision_branch_diameter_m;
  }
  // The sensor stage (sim/sensing.h): which, and the odometry's error ‖p̂ − p‖ (0: ideal).
  j["sensing"] = ToString(output.resolved.sensing.mode);
  j["branches_per_trunk"] =
      request.scene == "forest" ? output.resolved.scene.forest.branches.per_trunk : 0.0;
  j["max_odometry_error_m"] = output.trial.odometry_error.max_m;
  j["mean_odometry_error_m"] = output.trial.odometry_error.mean_m;
  j["final_odometry_drift_m"] = output.trial.odometry_error.final_m;
  j["frames"] = output.trial.frames;
  j["planner"] = request.planner;
  j["scene"] = request.scene;
  j["density_per_m2"] = request.scene == "forest" ? request.density_per_m2 : 0.0;
  j["speed_mps"] = request.speed_mps;
  j["seed"] = request.seed;
  j["pair"] = request.pair;
  j["run"] = request.run;
  j["start"] = {output.pair.start_W.x(), output.pair.start_W.y(), output.pair.start_W.z()};
  j["goal"] = {output.pair.goal_W.x(), output.pair.goal_W.y(), output.pair.goal_W.z()};
  j["config_hash"] = output.resolved.config_hash;
  // Wall clock (machine-dependent), listed in WallClockKeys().
  j["planner_ms_p50"] = m.planner_ms_p50;
  j["planner_ms_p99"] = m.planner_ms_p99;
  j["planner_ms_max"] = m.planner_ms_max;
  j["wall_time_s"] = output.trial.wall_time_s;
  j["render_ms_mean"] =
      output.trial.frames > 0 ? output.trial.render_wall_s * 1e3 / output.trial.frames : 0.0;
  j["realtime_factor"] =
      output.trial.wall_time_s > 0 ? output.trial.sim_time_s / output.trial.wall_time_s : 0.0;
  return j;
}

void WriteTrajectoryCsv(const std::string& path, const TrialResult& result) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  ARCNAV_THROW_UNLESS(f != nullptr, path << ": cannot write");
  std::fprintf(f,
               "t_s,px,py,pz,ref_px,ref_py,ref_pz,vx,vy,vz,ref_vx,ref_vy,ref_vz,roll,pitch,yaw,"
               "ref_yaw,est_px,est_py,est_pz,est_yaw\n");
  for (const TrialSample& s : result.trajectory) {
    std::fprintf(f,
                 "%.3f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,"
                 "%.5f,%.5f,%.5f,%.5f,%.5f\n",
                 s.t_s, s.p_WB.x(), s.p_WB.y(), s.p_WB.z(), s.p_ref_W.x(), s.p_ref_W.y(),
                 s.p_ref_W.z(), s.v_WB.x(), s.v_WB.y(), s.v_WB.z(), s.v_ref_W.x(), s.v_ref_W.y(),
                 s.v_ref_W.z(), s.rpy_rad.x(), s.rpy_rad.y(), s.rpy_rad.z(), s.yaw_ref_rad,
                 s.p_est_W.x(), s.p_est_W.y(), s.p_est_W.z(), s.yaw_est_rad);
  }
  std::fclose(f);
}

}  // namespace arcnav
