#pragma once
// What the command-line tests share: a per-case scratch directory and running a binary with its stdout and
// stderr captured.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace tilam::test {

/// How a command ended and what it printed.
struct CommandRun {
  int exit_code = -1;
  std::string out, err;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

/// ctest runs each case as its own process, in parallel: every case works in a directory of its own, below
/// the test executable's output directory (TILAM_TEST_OUTPUT_DIR).
inline std::filesystem::path caseDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return std::filesystem::path(TILAM_TEST_OUTPUT_DIR) / (std::string(info->test_suite_name()) + "." + info->name());
}

/// An empty directory `name` in the case's directory.
inline std::filesystem::path scratch(const std::string& name) {
  const std::filesystem::path dir = caseDir() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// Runs `env_prefix 'BINARY' ARGS` with stdout and stderr captured in files of the case's directory.
inline CommandRun runCommand(const std::string& binary, const std::string& args, const std::string& env_prefix = "") {
  const std::filesystem::path dir = caseDir();
  std::filesystem::create_directories(dir);
  const std::filesystem::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd =
      env_prefix + test::quoted(binary) + " " + args + " >" + test::quoted(out) + " 2>" + test::quoted(err);
  const int status = std::system(cmd.c_str());
  CommandRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

}  // namespace tilam::test
