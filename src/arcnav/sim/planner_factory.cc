#include "arcnav/sim/planner_factory.h"

#include <sstream>

#include "arcnav/baselines/florence_planner.h"
#include "arcnav/baselines/rappids_planner.h"
#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/planning/forward_arc_planner.h"

namespace arcnav {
namespace {

// Sets a.b = value in a copy of `section`, creating maps as needed.
YAML::Node WithValue(const YAML::Node& section, const std::string& assignment) {
  YAML::Node copy = section.IsDefined() && !section.IsNull() ? YAML::Clone(section)
                                                             : YAML::Node(YAML::NodeType::Map);
  ApplyOverride(&copy, assignment);
  return copy;
}

}  // namespace

std::vector<std::string> PlannerNames() { return {"forward_arc", "rappids", "florence"}; }

std::unique_ptr<Planner> MakePlanner(const std::string& name, const YAML::Node& section,
                                     double speed_mps, std::uint64_t seed, YAML::Node* resolved) {
  CheckInRange("speed_mps", speed_mps, 0.1, 20.0);
  if (name == "forward_arc") {
    const auto options = LoadOptions<ForwardArcOptions>(
        WithValue(section, "library.speed_mps=" + ExactNumber(speed_mps)), "forward_arc");
    if (resolved != nullptr) resolved->reset(SaveOptions(options));
    return std::make_unique<ForwardArcPlanner>(options);
  }
  if (name == "rappids") {
    YAML::Node node = WithValue(section, "speed_mps=" + ExactNumber(speed_mps));
    ApplyOverride(&node, "seed=" + std::to_string(seed));
    const auto options = LoadOptions<RappidsOptions>(node, "rappids");
    if (resolved != nullptr) resolved->reset(SaveOptions(options));
    return std::make_unique<RappidsPlanner>(options);
  }
  if (name == "florence") {
    // Florence is deterministic (no random stream): only the speed comes from the arguments.
    const auto options = LoadOptions<FlorenceOptions>(
        WithValue(section, "speed_mps=" + ExactNumber(speed_mps)), "florence");
    if (resolved != nullptr) resolved->reset(SaveOptions(options));
    return std::make_unique<FlorencePlanner>(options);
  }
  std::string known;
  for (const auto& n : PlannerNames()) known += (known.empty() ? "" : ", ") + n;
  throw InputError("planner '" + name + "' is unknown (known: " + known + ")");
}

}  // namespace arcnav
