#include "arcnav/cli/python_plot.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

namespace arcnav::cli {

std::string PythonDir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("ARCNAV_PYTHON_DIR"); env != nullptr && fs::is_directory(env)) {
    return env;
  }
  for (const char* dir : {ARCNAV_SOURCE_PYTHON_DIR, ARCNAV_INSTALL_PYTHON_DIR}) {
    if (fs::is_directory(dir)) return dir;
  }
  throw std::runtime_error("plotting scripts not found (set ARCNAV_PYTHON_DIR)");
}

void RunPythonScript(const std::string& script, const std::vector<std::string>& args) {
  const std::string path = PythonDir() + "/" + script;
  std::vector<std::string> argv_s{"/usr/bin/python3", path};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : argv_s) argv.push_back(s.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed for " + script);
  if (pid == 0) {
    setenv("MPLBACKEND", "Agg", 1);
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw std::runtime_error("plot script " + script + " failed (exit " +
                             std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + ")");
  }
}

}  // namespace arcnav::cli
