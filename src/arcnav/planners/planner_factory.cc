#include "arcnav/planners/planner_factory.h"

#include "arcnav/baselines/florence_planner.h"
#include "arcnav/baselines/rappids_planner.h"
#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/planning/forward_arc_planner.h"

namespace arcnav {
namespace {

// Loads `Options` with the flight's values and the vehicle radius, validated as a whole.
template <typename Options>
Options Load(const std::string& name, const YAML::Node& section, const std::string& speed_key,
             const PlannerInputs& inputs) {
  YAML::Node node = WithFlagValue(section, name, speed_key, inputs.speed_mps, inputs.speed_source);
  if (const std::string seed_key = SeedKey(name); !seed_key.empty()) {
    node = WithFlagValue(node, name, seed_key, inputs.seed, inputs.seed_source);
  }
  Options options = LoadOptions<Options>(node, name);
  options.vehicle_radius_m = inputs.vehicle_radius_m;
  options.Validate(name);
  return options;
}

struct Built {
  std::unique_ptr<Planner> planner;
  YAML::Node resolved;
};

Built Build(const std::string& name, const YAML::Node& section, const PlannerInputs& inputs,
            bool make) {
  CheckPlannerName(name);
  CheckInRange(inputs.speed_source, inputs.speed_mps, 0.1, 20.0);
  ARCNAV_THROW_UNLESS(section.IsNull() || !section.IsDefined() || section.IsMap(),
                      name << ": expected a map of keys, got "
                           << (section.IsScalar() ? "'" + section.Scalar() + "'" : "a list"));
  Built out;
  if (name == "forward_arc") {
    const auto o = Load<ForwardArcOptions>(name, section, SpeedKey(name), inputs);
    out.resolved = SaveOptions(o);
    if (make) out.planner = std::make_unique<ForwardArcPlanner>(o);
  } else if (name == "rappids") {
    const auto o = Load<RappidsOptions>(name, section, SpeedKey(name), inputs);
    out.resolved = SaveOptions(o);
    if (make) out.planner = std::make_unique<RappidsPlanner>(o);
  } else {  // florence: deterministic, no random stream
    const auto o = Load<FlorenceOptions>(name, section, SpeedKey(name), inputs);
    out.resolved = SaveOptions(o);
    if (make) out.planner = std::make_unique<FlorencePlanner>(o);
  }
  return out;
}

}  // namespace

std::vector<std::string> PlannerNames() { return {"forward_arc", "rappids", "florence"}; }

void CheckPlannerName(const std::string& name) {
  std::string known;
  for (const auto& n : PlannerNames()) {
    if (n == name) return;
    known += (known.empty() ? "" : ", ") + n;
  }
  throw InputError("planner '" + name + "' is unknown (known: " + known + ")");
}

std::string SpeedKey(const std::string& name) {
  CheckPlannerName(name);
  return name == "forward_arc" ? "library.speed_mps" : "speed_mps";
}

std::string SeedKey(const std::string& name) {
  CheckPlannerName(name);
  return name == "rappids" ? "seed" : "";
}

YAML::Node ResolvePlannerSection(const std::string& name, const YAML::Node& section,
                                 const PlannerInputs& inputs) {
  return Build(name, section, inputs, /*make=*/false).resolved;
}

std::unique_ptr<Planner> MakePlanner(const std::string& name, const YAML::Node& section,
                                     const PlannerInputs& inputs) {
  return std::move(Build(name, section, inputs, /*make=*/true).planner);
}

}  // namespace arcnav
