#pragma once
// Running the arcnav binary from a test, as a user's shell would.
#include <sys/wait.h>

#include <cstdlib>
#include <string>

#include "arcnav/common/test/scratch_files.h"

namespace arcnav::test {

struct Command {
  int exit_code = -1;  ///< -1 when killed by a signal
  std::string out, err;
};

/// Runs a shell command line, capturing its stdout and stderr (through files in `scratch`).
inline Command RunShell(const std::string& line, const std::string& scratch) {
  const std::string out = scratch + "/stdout.txt", err = scratch + "/stderr.txt";
  const int status = std::system((line + " >'" + out + "' 2>'" + err + "'").c_str());
  Command c;
  c.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  c.out = ReadText(out);
  c.err = ReadText(err);
  return c;
}

/// The arcnav binary under test, quoted for the shell.
inline std::string Arcnav() { return std::string("'") + ARCNAV_BINARY + "'"; }

}  // namespace arcnav::test
