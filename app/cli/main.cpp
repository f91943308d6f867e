// tilam: the command line of TILAM. Exit codes: 0 success, 1 failure (one line on stderr naming the input),
// 2 usage error.
#include <iostream>

#include <CLI/CLI.hpp>

#include "cli/commands.h"
#include "cli/console.h"
#include "cli/process_memory.h"
#include "tilam/app/version.h"

int main(int argc, char** argv) {
  using namespace tilam::cli;
  prepareProcessHeap();
  CLI::App app{
      "tilam: terrain-inclination-aided 3D localization and mapping for outdoor ground robots.\n"
      "Simulates, inspects and processes stop-scan-go sessions (turntable LMS200 + IMU + encoders).",
      "tilam"};
  app.set_version_flag("--version", std::string("tilam ") + TILAM_VERSION);
  app.require_subcommand(1);
  app.footer(
      "Run 'tilam COMMAND --help' for the options of a command.\n"
      "Exit codes: 0 success, 1 failure (the message names the input), 2 usage error.");

  int exit_code = kExitOk;
  addSimulateCommand(app, exit_code);
  addInfoCommand(app, exit_code);
  addMergeCommand(app, exit_code);
  addGroundCommand(app, exit_code);
  addProcessCommand(app, exit_code);
  addCompareCommand(app, exit_code);
  addStudyCommand(app, exit_code);
  addExportCommand(app, exit_code);
  addLms200Command(app, exit_code);
  addEmulateCommand(app, exit_code);
  addCaptureCommand(app, exit_code);
  addBenchCommand(app, exit_code);

  return runCommandLine(app, argc, argv, exit_code);
}
