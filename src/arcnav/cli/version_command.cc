#include <cstdio>

#include "arcnav/cli/commands.h"

namespace arcnav::cli {

void AddVersionCommand(CLI::App* app) {
  auto* cmd = app->add_subcommand("version", "Print the arcnav version");
  cmd->callback([] { std::printf("arcnav 0.1.0\n"); });
}

}  // namespace arcnav::cli
