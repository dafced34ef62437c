#pragma once
// Each subcommand lives in its own file and registers itself on the root app here.
// main() only parses and dispatches; every command calls into the library.

#include <CLI/CLI.hpp>

namespace arcnav::cli {

// Add one line per subcommand (and its file to CMakeLists.txt).
void AddVersionCommand(CLI::App* app);
void AddFlyCommand(CLI::App* app);
void AddBenchCommand(CLI::App* app);
void AddConfigCommand(CLI::App* app);
void AddCampaignCommand(CLI::App* app);
void AddSceneCommand(CLI::App* app);
void AddPrimitivesCommand(CLI::App* app);
void AddReportCommand(CLI::App* app);

}  // namespace arcnav::cli
