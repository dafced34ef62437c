#pragma once
// Scratch files for tests (ARCNAV_TEST_TMPDIR is the build's scratch directory).

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace arcnav::test {

/// An empty folder below the test's scratch directory (removed first if present).
inline std::string TempDir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(ARCNAV_TEST_TMPDIR) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

/// The bytes of a file ("" when it cannot be read).
inline std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace arcnav::test
