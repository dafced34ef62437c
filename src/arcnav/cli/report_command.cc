// `arcnav report DIR [DIR ...] --out RDIR`: the campaign report (docs/report.md). The figures,
// index.html, summary.md and summary.json are built by python/report.py from the
// trials.jsonl lines alone; this command finds the script, passes it this binary (to rebuild
// forest obstacles with `arcnav scene`), and turns its failures into clear errors: the
// script's exit status 2 (bad input) becomes an InputError carrying the script's message.
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "arcnav/cli/commands.h"
#include "arcnav/cli/python_plot.h"
#include "arcnav/common/check.h"

namespace arcnav::cli {
namespace {

struct ReportArgs {
  std::vector<std::string> dirs;
  std::string out;
  bool no_obstacles = false;
  double cell_density_per_m2 = -1.0;  ///< < 0: let the script choose
  double cell_speed_mps = -1.0;
};

struct ScriptResult {
  int exit_code = -1;  ///< -1 when killed by a signal
  std::string stderr_text;
};

// Runs /usr/bin/python3 with `args`; the script's stderr is captured (and echoed) so a failure
// can carry its message.
ScriptResult RunCapturingStderr(const std::vector<std::string>& args) {
  std::vector<std::string> argv_s{"/usr/bin/python3"};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : argv_s) argv.push_back(s.data());
  argv.push_back(nullptr);
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("report: pipe failed");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("report: fork failed");
  if (pid == 0) {
    dup2(fds[1], STDERR_FILENO);
    close(fds[0]);
    close(fds[1]);
    setenv("MPLBACKEND", "Agg", 1);
    execv(argv[0], argv.data());
    std::fprintf(stderr, "cannot execute /usr/bin/python3\n");
    _exit(127);
  }
  close(fds[1]);
  ScriptResult result;
  char buf[4096];
  for (;;) {
    const ssize_t n = read(fds[0], buf, sizeof(buf));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    result.stderr_text.append(buf, static_cast<std::size_t>(n));
  }
  close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

std::string Exact(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

std::string Trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

// The lines of the script's stderr that start with `prefix`, prefix removed.
std::string LinesStartingWith(const std::string& text, const std::string& prefix) {
  std::string out;
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(begin, end - begin);
    if (line.rfind(prefix, 0) == 0) out += (out.empty() ? "" : "; ") + line.substr(prefix.size());
    begin = end + 1;
  }
  return out;
}

void Run(const ReportArgs& args) {
  namespace fs = std::filesystem;
  for (const auto& d : args.dirs) {
    ARCNAV_THROW_UNLESS(fs::is_directory(d), "report: " << d << " is not a directory");
    ARCNAV_THROW_UNLESS(fs::is_regular_file(fs::path(d) / "trials.jsonl"),
                        "report: " << d << " has no trials.jsonl (is it a campaign directory?)");
  }
  ARCNAV_THROW_UNLESS(!args.out.empty(), "report: --out is empty");
  ARCNAV_THROW_UNLESS(fs::exists("/usr/bin/python3"),
                      "report: /usr/bin/python3 not found (install python3-matplotlib)");
  std::vector<std::string> script_args{PythonDir() + "/report.py"};
  script_args.insert(script_args.end(), args.dirs.begin(), args.dirs.end());
  script_args.insert(script_args.end(), {"--out", args.out});
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (args.no_obstacles) {
    script_args.push_back("--no-obstacles");
  } else if (!ec) {
    script_args.insert(script_args.end(), {"--arcnav", self.string()});
  }
  if (args.cell_density_per_m2 >= 0.0) {
    script_args.insert(script_args.end(), {"--cell-density", Exact(args.cell_density_per_m2)});
  }
  if (args.cell_speed_mps >= 0.0) {
    script_args.insert(script_args.end(), {"--cell-speed", Exact(args.cell_speed_mps)});
  }
  const ScriptResult r = RunCapturingStderr(script_args);
  const std::string error_prefix = "report: error: ";
  const std::string msg = LinesStartingWith(r.stderr_text, error_prefix);
  if (r.exit_code == 2 && !msg.empty()) {
    // Warnings are passed on; the error itself becomes the InputError's message.
    std::istringstream lines(r.stderr_text);
    for (std::string line; std::getline(lines, line);) {
      if (line.rfind(error_prefix, 0) != 0) std::fprintf(stderr, "%s\n", line.c_str());
    }
    throw InputError(msg);
  }
  if (!r.stderr_text.empty()) std::fputs(r.stderr_text.c_str(), stderr);
  if (r.exit_code == 0) return;
  if (r.exit_code == 2) throw InputError(Trimmed(r.stderr_text));
  std::string tail = Trimmed(r.stderr_text);
  if (tail.size() > 600) tail = "..." + tail.substr(tail.size() - 600);
  throw std::runtime_error("report.py failed (exit " + std::to_string(r.exit_code) + ")" +
                           (tail.empty() ? "" : ": " + tail));
}

}  // namespace

void AddReportCommand(CLI::App* app) {
  auto args = std::make_shared<ReportArgs>();
  auto* cmd = app->add_subcommand(
      "report", "Build the campaign report (figures, index.html, summary) from trials.jsonl");
  cmd->add_option("dirs", args->dirs, "Campaign directories (each with trials.jsonl)")->required();
  cmd->add_option("--out", args->out, "Report directory")->required();
  cmd->add_flag("--no-obstacles", args->no_obstacles,
                "Do not rebuild forest obstacles for the trajectory overlay");
  cmd->add_option("--cell-density", args->cell_density_per_m2,
                  "Trajectory overlay cell: forest density [trunks/m^2] (default 0.075 if "
                  "present, else the fullest cell)");
  cmd->add_option("--cell-speed", args->cell_speed_mps, "Trajectory overlay cell: speed [m/s]");
  cmd->callback([args] { Run(*args); });
}

}  // namespace arcnav::cli
