// `arcnav primitives`: writes the forward-arc library and a scheduled run of it as data and a
// picture (the paper's Fig. 2 and Fig. 3). See docs/primitives.md.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "arcnav/cli/commands.h"
#include "arcnav/cli/python_plot.h"
#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/primitives/forward_arc.h"
#include "arcnav/primitives/library.h"
#include "arcnav/primitives/schedule.h"
#include "arcnav/primitives/stop.h"

namespace arcnav::cli {
namespace {

struct PrimitivesArgs {
  double speed_mps = 3.0;
  int rounds = 36;
  std::uint64_t seed = 1;
  double period_s = 1.0 / 12.0;
  double sample_period_s = 0.01;
  double switch_probability = 0.3;
  std::string config;
  std::string out;
  bool plot = true;
};

class CsvFile {
 public:
  CsvFile(const std::string& path, const char* header) : path_(path) {
    file_ = std::fopen(path.c_str(), "w");
    if (file_ == nullptr) throw InputError(path + ": cannot open for writing");
    std::fprintf(file_, "%s\n", header);
  }
  ~CsvFile() {
    if (file_ != nullptr) std::fclose(file_);
  }
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;
  std::FILE* get() { return file_; }
  void Close() {
    const bool failed = std::ferror(file_) != 0;
    const bool close_failed = std::fclose(file_) != 0;
    file_ = nullptr;
    if (failed || close_failed) throw std::runtime_error(path_ + ": write failed");
  }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
};

void WriteSampledRow(std::FILE* f, int index, const ArcCommand& u, double t_s,
                     const Eigen::Vector3d& p, const char* kind) {
  std::fprintf(f, "%d,%.9g,%.9g,%.6f,%.9g,%.9g,%.9g,%s\n", index, u.omega_radps, u.v_z_mps, t_s,
               p.x(), p.y(), p.z(), kind);
}

void Run(const PrimitivesArgs& args) {
  ARCNAV_THROW_UNLESS(std::isfinite(args.speed_mps) && args.speed_mps > 0.0,
                      "--speed: must be > 0 [m/s], got " << args.speed_mps);
  ARCNAV_THROW_UNLESS(args.rounds >= 1, "--rounds: must be >= 1, got " << args.rounds);
  ARCNAV_THROW_UNLESS(std::isfinite(args.period_s) && args.period_s > 0.0,
                      "--period: must be > 0 [s], got " << args.period_s);
  LibraryOptions options = args.config.empty()
                               ? LibraryOptions{}
                               : LoadOptions<LibraryOptions>(LoadYamlFile(args.config), "library");
  options.speed_mps = args.speed_mps;
  options.Validate();
  ARCNAV_THROW_UNLESS(options.duration_s >= args.period_s,
                      "library.duration_s must be >= --period (" << args.period_s << " s)");
  std::filesystem::create_directories(args.out);

  // Fig. 2: the library from straight, level flight at v_x, with the stop branching at t_p
  // from each primitive (what the planner verifies).
  FlatState start;
  start.p_W = {0.0, 0.0, 1.0};
  start.v_W = {options.speed_mps, 0.0, 0.0};
  const std::vector<LibraryPrimitive> library = BuildLibrary(start, options);
  {
    CsvFile csv(args.out + "/library.csv", "primitive,omega_radps,vz_mps,t_s,px,py,pz,kind");
    CsvFile ends(args.out + "/arc_ends.csv", "primitive,omega_radps,vz_mps,px,py,pz");
    for (std::size_t i = 0; i < library.size(); ++i) {
      const ForwardArcPrimitive& prim = library[i].trajectory;
      const ArcCommand& u = library[i].command;
      const int n = static_cast<int>(std::ceil(prim.duration_s() / args.sample_period_s));
      for (int k = 0; k <= n; ++k) {
        const double t = prim.duration_s() * k / n;
        WriteSampledRow(csv.get(), static_cast<int>(i), u, t, prim.Position(t), "arc");
      }
      const ForwardArcPrimitive stop =
          MakeStopPrimitive(prim.Evaluate(args.period_s), options.stop);
      const int m = static_cast<int>(std::ceil(stop.duration_s() / args.sample_period_s));
      for (int k = 0; k <= m; ++k) {
        const double t = stop.duration_s() * k / m;
        WriteSampledRow(csv.get(), static_cast<int>(i), u, args.period_s + t, stop.Position(t),
                        "stop");
      }
      const ArcEnd end = prim.ClosedFormArcEnd();
      std::fprintf(ends.get(), "%zu,%.9g,%.9g,%.9g,%.9g,%.9g\n", i, u.omega_radps, u.v_z_mps,
                   end.p_W.x(), end.p_W.y(), end.p_W.z());
    }
    csv.Close();
    ends.Close();
  }

  // Fig. 3: N scheduling rounds from hover; each round keeps the previous command or, with
  // probability switch_probability, draws a new one from the library (seeded).
  Schedule schedule;
  schedule.Reset(FlatState::Hover(start.p_W, 0.0), 0.0);
  std::mt19937_64 rng(args.seed);
  std::uniform_int_distribution<std::size_t> pick(0, library.size() - 1);
  std::bernoulli_distribution change(args.switch_probability);
  std::size_t command = pick(rng);
  for (int k = 0; k < args.rounds; ++k) {
    const double t_k = args.period_s * k;
    if (k > 0 && change(rng)) command = pick(rng);
    const FlatState S = schedule.Evaluate(t_k + args.period_s);
    auto prim = std::make_shared<ForwardArcPrimitive>(S, library[command].command,
                                                      options.duration_s, options.yaw_ramp_s);
    auto stop = std::make_shared<ForwardArcPrimitive>(
        MakeStopPrimitive(prim->Evaluate(args.period_s), options.stop));
    schedule.Commit(t_k, args.period_s, prim, stop);
  }
  {
    CsvFile segs(args.out + "/segments.csv", "t_start_s,kind,duration_s,omega_radps,vz_mps");
    for (const ScheduleSegment& s : schedule.segments()) {
      const auto* arc = dynamic_cast<const ForwardArcPrimitive*>(s.trajectory.get());
      std::fprintf(segs.get(), "%.9f,%s,%.9g,%.9g,%.9g\n", s.t_start_s, ToString(s.kind),
                   s.trajectory->duration_s(), arc ? arc->command().omega_radps : 0.0,
                   arc ? arc->command().v_z_mps : 0.0);
    }
    segs.Close();
    CsvFile csv(args.out + "/schedule.csv",
                "t_s,px,py,pz,vx,vy,vz,ax,ay,az,jx,jy,jz,sx,sy,sz,yaw,yaw_rate");
    const long long samples = std::llround(schedule.end_time_s() / 1e-3);
    for (long long i = 0; i <= samples; ++i) {
      const double t = 1e-3 * static_cast<double>(i);
      const FlatState s = schedule.Evaluate(t);
      std::fprintf(csv.get(),
                   "%.3f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,"
                   "%.9g,%.9g,%.9g\n",
                   t, s.p_W.x(), s.p_W.y(), s.p_W.z(), s.v_W.x(), s.v_W.y(), s.v_W.z(), s.a_W.x(),
                   s.a_W.y(), s.a_W.z(), s.j_W.x(), s.j_W.y(), s.j_W.z(), s.s_W.x(), s.s_W.y(),
                   s.s_W.z(), s.yaw, s.yaw_rate);
    }
    csv.Close();
  }
  std::printf("library: %zu primitives at v_x = %.3g m/s, |omega| <= %.3g rad/s, T = %.3g s\n",
              library.size(), options.speed_mps, options.MaxYawRate_radps(), options.duration_s);
  std::printf("schedule: %d rounds at t_p = %.4g s, ends at rest at t = %.3f s (%s)\n", args.rounds,
              args.period_s, schedule.end_time_s(),
              schedule.EndsAtRest(1e-9) ? "ok" : "NOT AT REST");
  if (args.plot) {
    RunPythonScript("plot_library.py", {args.out, args.out + "/library.png"});
    std::printf("wrote %s/{library.csv,arc_ends.csv,schedule.csv,segments.csv,library.png}\n",
                args.out.c_str());
  } else {
    std::printf("wrote %s/{library.csv,arc_ends.csv,schedule.csv,segments.csv}\n",
                args.out.c_str());
  }
}

}  // namespace

void AddPrimitivesCommand(CLI::App* app) {
  auto args = std::make_shared<PrimitivesArgs>();
  auto* cmd = app->add_subcommand(
      "primitives", "Write the forward-arc primitive library and a scheduled run (CSV + PNG)");
  cmd->add_option("--speed", args->speed_mps, "forward speed v_x [m/s]")->capture_default_str();
  cmd->add_option("--rounds", args->rounds, "scheduling rounds")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "seed of the command draws")->capture_default_str();
  cmd->add_option("--period", args->period_s, "planning period t_p [s]")->capture_default_str();
  cmd->add_option("--config", args->config,
                  "library parameters (YAML, e.g. config/primitives.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", args->out, "output directory")->required();
  cmd->add_flag("!--no-plot", args->plot, "skip the PNG (no python)");
  cmd->callback([args] { Run(*args); });
}

}  // namespace arcnav::cli
