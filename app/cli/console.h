#pragma once
// What the command line shares: exit codes, error lines, a progress bar.

#include <chrono>
#include <string>

#include <CLI/CLI.hpp>

#include "tilam/core/progress.h"

namespace tilam::cli {

/// Exit codes of every tilam command.
enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,  ///< the work failed; one line on stderr names the input
  kExitUsage = 2,    ///< the command line was wrong
};

/// Prints "tilam: <message>" to stderr and returns kExitFailure.
int fail(const std::string& message);

/// Parses the command line into `app`, whose subcommand callbacks run the work and set `exit_code`, and returns
/// the process's exit code: `exit_code`, 0 for --help and --version, kExitUsage for a wrong command line, and
/// kExitFailure with one line for an exception out of the libraries (a broken precondition: a bug).
int runCommandLine(CLI::App& app, int argc, char** argv, const int& exit_code);

/// Where the benchmarks find the real third-party data (README "Test data"): $TILAM_TEST_DATA_DIR when set, else
/// ../shared/data relative to the working directory (a TILAM checkout's source root, beside its shared/).
std::string defaultTestDataDir();

/// The help text of a benchmark's --data option.
std::string testDataOptionHelp();

/// `message` (a dataset that could not be read) with what --data names and how to get the data.
std::string missingTestData(const std::string& message);

/// A progress bar on stderr when stderr is a terminal (redrawn in place), nothing otherwise.
/// `label` names the work ("simulate"). The bar is cleared when the object is destroyed.
/// With `show_eta`, the bar also shows the time left, extrapolated from the time since it was made.
class ProgressBar {
 public:
  explicit ProgressBar(std::string label, bool show_eta = false);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// The callback to hand to library functions.
  ProgressCallback callback();

  /// Prints `line` (and a line break) on stderr above the bar, and draws the bar again. Not thread-safe: callers
  /// that report from several threads serialize their calls of this and the callback.
  void printLine(const std::string& line);

 private:
  void draw();

  std::string label_;
  bool enabled_;
  bool show_eta_;
  std::chrono::steady_clock::time_point start_;
  int last_permille_ = -1;
  std::string last_step_;
};

}  // namespace tilam::cli
