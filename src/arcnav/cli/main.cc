// arcnav: reactive depth-camera navigation for quadrotors — the command line.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "arcnav/cli/commands.h"
#include "arcnav/common/check.h"

int main(int argc, char** argv) {
  CLI::App app{"arcnav: forward-arc motion primitives on a depth-frame history"};
  app.require_subcommand(1);
  arcnav::cli::AddVersionCommand(&app);
  arcnav::cli::AddFlyCommand(&app);
  arcnav::cli::AddBenchCommand(&app);
  arcnav::cli::AddConfigCommand(&app);
  arcnav::cli::AddCampaignCommand(&app);
  arcnav::cli::AddSceneCommand(&app);
  arcnav::cli::AddPrimitivesCommand(&app);
  arcnav::cli::AddReportCommand(&app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const arcnav::InputError& e) {
    std::fprintf(stderr, "arcnav: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "arcnav: failed: %s\n", e.what());
    return 1;
  }
  return 0;
}
