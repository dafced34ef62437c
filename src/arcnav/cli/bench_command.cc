// arcnav bench: the numbers a user needs to know whether arcnav fits their computer, measured
// on frames of a forest flight at 424x240 (ρ = 0.1, 3 m/s), and the Forward-Arc round's cost
// over whole flights in a forest and a disaster scene (sewer5), with the paper's fixed-speed
// library and with adaptive speed. Single-threaded; pin it to one core with
// `taskset -c 0 arcnav bench` for the per-core figures.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>

#include <nlohmann/json.hpp>

#include "arcnav/cli/commands.h"
#include "arcnav/common/check.h"
#include "arcnav/perception/depth_history.h"
#include "arcnav/primitives/library.h"
#include "arcnav/sim/flight.h"
#include "arcnav/sim/metrics.h"

namespace arcnav::cli {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The planning rounds' compute time over one flight (rounds that committed or found nothing).
struct RoundCost {
  std::vector<double> plan_ms;
  std::string outcome;
  /// The same rounds run again on a fresh planner from the flight's inputs, each round's
  /// fastest of kReplays runs (see FlyForRoundCost).
  std::vector<double> replay_ms;
};

bool CountsAsRound(const PlanDiagnostics& d) {
  return d.status == PlanStatus::kCommitted || FoundNothingFeasible(d.status);
}

TrialObservers CountRounds(std::vector<double>* plan_ms) {
  TrialObservers observers;
  observers.on_round = [plan_ms](const Planner& planner) {
    const PlanDiagnostics& d = planner.last_round().diagnostics;
    if (CountsAsRound(d)) plan_ms->push_back(d.compute_ms);
  };
  return observers;
}

// A flight's planner inputs in order (each round's time and the frames added before it) and
// what each round planned from, so that its rounds can be run again on a fresh planner with
// nothing else running beside them: the planner is deterministic, so they are the same rounds
// (checked: the same takeover state and status, round by round).
struct PlannerInputs {
  std::vector<DepthFrame> frames;
  struct Round {
    std::size_t frames_before;
    TimeNs t_ns;
    FlatState takeover;
    PlanStatus status;
  };
  std::vector<Round> rounds;
};

constexpr int kReplays = 5;

// Runs the flight's rounds again on a fresh planner, kReplays times; per counted round, the
// fastest run [ms]. Odometry is not replayed: the bench's planner ignores it (no odometry
// jumps under ideal sensing), and a replay that plans differently throws.
std::vector<double> ReplayRounds(const FlightRequest& request, const PlannerInputs& inputs) {
  const std::unique_ptr<PreparedFlight> prepared = PrepareFlight(request);
  std::vector<double> best;
  for (int run = 0; run < kReplays; ++run) {
    const std::unique_ptr<Planner> planner = MakeFlightPlanner(request, prepared->resolved);
    planner->Reset(FlatState::Hover(prepared->setup.start_W, prepared->setup.start_yaw_rad), 0);
    planner->SetGoal(prepared->setup.goal_W);
    std::size_t added = 0, counted = 0;
    for (std::size_t k = 0; k < inputs.rounds.size(); ++k) {
      const PlannerInputs::Round& round = inputs.rounds[k];
      for (; added < round.frames_before; ++added) planner->AddDepthFrame(inputs.frames[added]);
      const PlanDiagnostics d = planner->Plan(round.t_ns);
      const RoundView& view = planner->last_round();
      ARCNAV_THROW_UNLESS(d.status == round.status && view.takeover.p_W == round.takeover.p_W &&
                              view.takeover.v_W == round.takeover.v_W,
                          "bench: the replay of " << request.scene << " planned round " << k
                                                  << " differently from the flight");
      if (!CountsAsRound(d)) continue;
      if (run == 0) {
        best.push_back(d.compute_ms);
      } else {
        best[counted] = std::min(best[counted], d.compute_ms);
      }
      ++counted;
    }
  }
  return best;
}

RoundCost FlyForRoundCost(FlightRequest request, bool adaptive) {
  request.config = YAML::Node();
  request.config["forward_arc"]["adaptive_speed"]["enabled"] = adaptive;
  RoundCost cost;
  PlannerInputs inputs;
  TrialObservers observers = CountRounds(&cost.plan_ms);
  const auto count = observers.on_round;
  observers.on_frame = [&inputs](const DepthFrame& f) { inputs.frames.push_back(f); };
  observers.on_round = [&inputs, count](const Planner& planner) {
    count(planner);
    const RoundView& view = planner.last_round();
    inputs.rounds.push_back(
        {inputs.frames.size(), view.t_ns, view.takeover, view.diagnostics.status});
  };
  const FlightOutput out = Fly(request, observers);
  cost.outcome = ToString(out.trial.metrics.outcome);
  cost.replay_ms = ReplayRounds(request, inputs);
  return cost;
}

// Forward-Arc's round in both scene kinds, fixed-speed and adaptive: p50 / p99 [ms].
nlohmann::json RoundCosts(std::uint64_t seed) {
  FlightRequest forest;
  forest.scene = "forest";
  forest.density_per_m2 = 0.1;
  forest.speed_mps = 3.0;
  forest.seed = seed;
  forest.pair = 4;
  FlightRequest disaster;
  disaster.scene = "sewer5";
  disaster.pair = 6;
  disaster.speed_mps = 3.0;
  disaster.seed = seed;
  nlohmann::json j;
  for (const auto& [kind, request] :
       {std::pair{"forest", forest}, std::pair{"disaster", disaster}}) {
    for (const bool adaptive : {false, true}) {
      const RoundCost c = FlyForRoundCost(request, adaptive);
      nlohmann::json& e = j[kind][adaptive ? "adaptive_speed" : "fixed_speed"];
      e["scene"] = request.scene;
      e["plan_ms_p50"] = Percentile(c.plan_ms, 0.5);
      e["plan_ms_p99"] = Percentile(c.plan_ms, 0.99);
      e["rounds"] = c.plan_ms.size();
      e["flight_outcome"] = c.outcome;
      // The same rounds replayed on a quiet planner, each its fastest of kReplays runs: the
      // round's own cost, without the simulator's rendering beside it or the machine's noise.
      e["replay_plan_ms_p50"] = Percentile(c.replay_ms, 0.5);
      e["replay_plan_ms_p99"] = Percentile(c.replay_ms, 0.99);
      e["replays"] = kReplays;
    }
  }
  return j;
}

nlohmann::json Bench(std::uint64_t seed) {
  FlightRequest request;
  request.scene = "forest";
  request.density_per_m2 = 0.1;
  request.speed_mps = 3.0;
  request.seed = seed;
  request.pair = 4;
  std::vector<DepthFrame> frames;
  std::vector<double> plan_ms;
  TrialObservers observers = CountRounds(&plan_ms);
  double recording_s = 0.0;  // the bench's own frame copies, not part of the simulation
  observers.on_frame = [&](const DepthFrame& f) {
    const auto t = Clock::now();
    frames.push_back(f);
    recording_s += Since(t);
  };
  const auto t0 = Clock::now();
  const FlightOutput out = Fly(request, observers);
  const double flight_wall_s = Since(t0) - recording_s;
  ARCNAV_THROW_UNLESS(frames.size() > 40, "bench: the flight produced too few frames");

  // Frame insertion into a 1 s history, in flight order; every 15th frame, the collision
  // queries of the default library from that pose against the history as it stands.
  std::vector<double> insert_ms;
  std::vector<double> query_us;
  int free_queries = 0;
  DepthHistory history;
  LibraryOptions library;
  std::vector<Eigen::Vector3d> samples;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto t_insert = Clock::now();
    history.Insert(frames[i]);
    insert_ms.push_back(Since(t_insert) * 1e3);
    if (i % 15 != 14) continue;
    const Eigen::Isometry3d X_WC = frames[i].X_WC;
    const Eigen::Vector3d z_W = X_WC.linear().col(2);
    FlatState s = FlatState::Hover(X_WC.translation(), std::atan2(z_W.y(), z_W.x()));
    s.v_W = 3.0 * Eigen::Vector3d(std::cos(s.yaw), std::sin(s.yaw), 0.0);
    for (const auto& p : BuildLibrary(s, library)) {
      samples.clear();
      SamplePositions(p.trajectory, library.sample_spacing_m, &samples);
      for (const auto& q : samples) {
        const auto t = Clock::now();
        free_queries += history.IsFree(q, 0.6) == QueryStatus::kFree ? 1 : 0;
        query_us.push_back(Since(t) * 1e6);
      }
    }
  }
  // Rendering at the flight's poses.
  DepthCamera camera(out.resolved.camera);
  std::vector<double> render_ms;
  const Eigen::Isometry3d X_BC = camera.X_BC();
  for (std::size_t i = 0; i < frames.size(); i += 3) {
    const Eigen::Isometry3d X_WB = frames[i].X_WC * X_BC.inverse();
    const auto t = Clock::now();
    const DepthFrame f = camera.Render(out.scene.scene, X_WB, frames[i].stamp_ns);
    render_ms.push_back(Since(t) * 1e3);
  }
  nlohmann::json j;
  j["depth_insert_ms_p50"] = Percentile(insert_ms, 0.5);
  j["query_us_p50"] = Percentile(query_us, 0.5);
  j["query_us_p99"] = Percentile(query_us, 0.99);
  j["plan_ms_p50"] = Percentile(plan_ms, 0.5);
  j["plan_ms_p99"] = Percentile(plan_ms, 0.99);
  j["render_ms_p50"] = Percentile(render_ms, 0.5);
  j["sim_realtime_factor"] = out.trial.sim_time_s / flight_wall_s;
  j["flight_outcome"] = ToString(out.trial.metrics.outcome);
  j["flight_sim_s"] = out.trial.sim_time_s;
  j["frames"] = frames.size();
  j["queries"] = query_us.size();
  j["query_free_fraction"] =
      query_us.empty() ? 0.0 : static_cast<double>(free_queries) / query_us.size();
  j["rounds"] = plan_ms.size();
  j["image"] = std::to_string(out.resolved.camera.intrinsics.width_px) + "x" +
               std::to_string(out.resolved.camera.intrinsics.height_px);
  j["forward_arc_round"] = RoundCosts(seed);
  return j;
}

}  // namespace

void AddBenchCommand(CLI::App* app) {
  struct Args {
    std::string out;
    std::uint64_t seed = 1;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = app->add_subcommand(
      "bench", "Measure insertion, query, planning, rendering and simulation speed");
  cmd->add_option("--out", args->out, "Also write the JSON to this file");
  cmd->add_option("--seed", args->seed, "Forest seed")->capture_default_str();
  cmd->callback([args] {
    const nlohmann::json j = Bench(args->seed);
    std::printf("%s\n", j.dump(2).c_str());
    if (!args->out.empty()) {
      std::ofstream f(args->out);
      f << j.dump(2) << "\n";
      ARCNAV_THROW_UNLESS(f.good(), "cannot write " << args->out);
    }
  });
}

}  // namespace arcnav::cli
