#include <cstdio>

#include "arcnav/cli/commands.h"
#include "arcnav_git_revision.h"

namespace arcnav::cli {

void AddVersionCommand(CLI::App* app) {
  auto* cmd = app->add_subcommand(
      "version", "Print the arcnav version and the git revision it was built from");
  cmd->callback([] { std::printf("arcnav 0.1.0 (%s)\n", ARCNAV_GIT_REVISION); });
}

}  // namespace arcnav::cli
