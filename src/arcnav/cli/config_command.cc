// arcnav config: prints the resolved configuration document (defaults, a --config file and
// --set overrides applied), validated. A quick way to see every parameter and its default.
#include <cstdio>
#include <memory>

#include "arcnav/cli/commands.h"
#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/sim/flight.h"

namespace arcnav::cli {

void AddConfigCommand(CLI::App* app) {
  struct Args {
    FlightRequest request;
    std::string config_file;
    std::vector<std::string> sets;
    std::string section;
    CLI::Option* speed = nullptr;
    CLI::Option* density = nullptr;
    CLI::Option* sensing = nullptr;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = app->add_subcommand("config", "Print the resolved, validated configuration");
  cmd->add_option("--planner", args->request.planner, "Planner whose section to include")
      ->capture_default_str();
  cmd->add_option("--scene", args->request.scene, "Scene")->capture_default_str();
  args->speed = cmd->add_option("--speed", args->request.speed_mps, "Cruise speed [m/s]")
                    ->capture_default_str();
  args->density =
      cmd->add_option("--density", args->request.density_per_m2, "Forest density [trunks/m^2]")
          ->capture_default_str();
  cmd->add_option("--seed", args->request.seed, "Scene and planner seed")->capture_default_str();
  args->sensing = cmd->add_option("--sensing", args->request.sensing,
                                  "ideal or realistic (only realistic sensing has a sensing "
                                  "section: ideal uses none of it)")
                      ->capture_default_str();
  cmd->add_option("--config", args->config_file, "YAML configuration");
  cmd->add_option("--set", args->sets, "Override: section.key=value (repeatable)");
  cmd->add_option("--section", args->section, "Print only this section");
  cmd->callback([args] {
    FlightRequest request = args->request;
    YAML::Node config = args->config_file.empty() ? YAML::Node(YAML::NodeType::Map)
                                                  : LoadYamlFile(args->config_file);
    for (const auto& s : args->sets) ApplyOverride(&config, s);
    request.config = config;
    request = AdoptConfiguredValues(request, args->speed->count() > 0, args->density->count() > 0,
                                    args->sensing->count() > 0);
    const ResolvedFlight r = ResolveFlight(request);
    // yaml-cpp assignment rebinds the referenced node, so never assign into r.document.
    YAML::Node only(YAML::NodeType::Map);
    if (!args->section.empty()) {
      ARCNAV_THROW_UNLESS(r.document[args->section].IsDefined(),
                          "--section " << args->section << ": no such section");
      only[args->section] = YAML::Clone(r.document[args->section]);
    }
    YAML::Emitter e;
    e << (args->section.empty() ? r.document : only);
    std::printf("# config_hash %s\n%s\n", r.config_hash.c_str(), e.c_str());
  });
}

}  // namespace arcnav::cli
