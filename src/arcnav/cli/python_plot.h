#pragma once
// Figures are drawn by matplotlib scripts in python/ (Debian's python3-matplotlib, run with
// /usr/bin/python3). The CLI writes data files, then calls a script on them.

#include <string>
#include <vector>

namespace arcnav::cli {

/// Directory holding the plotting scripts: $ARCNAV_PYTHON_DIR, else the source tree's
/// python/, else the installed share/arcnav/python. Throws if none exists.
std::string PythonDir();

/// Runs `/usr/bin/python3 PythonDir()/script args...`; throws std::runtime_error naming the
/// script on a non-zero exit.
void RunPythonScript(const std::string& script, const std::vector<std::string>& args);

}  // namespace arcnav::cli
