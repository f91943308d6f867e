#pragma once
// The tilam subcommands. Each add* function registers its options on `app` and a callback that runs the
// command and stores its exit code in `exit_code`.

#include <CLI/CLI.hpp>

namespace tilam::cli {

void addSimulateCommand(CLI::App& app, int& exit_code);
void addInfoCommand(CLI::App& app, int& exit_code);
void addBenchCommand(CLI::App& app, int& exit_code);
void addMergeCommand(CLI::App& app, int& exit_code);
void addGroundCommand(CLI::App& app, int& exit_code);
void addProcessCommand(CLI::App& app, int& exit_code);
void addCompareCommand(CLI::App& app, int& exit_code);
void addStudyCommand(CLI::App& app, int& exit_code);
void addExportCommand(CLI::App& app, int& exit_code);
void addLms200Command(CLI::App& app, int& exit_code);
void addEmulateCommand(CLI::App& app, int& exit_code);
void addCaptureCommand(CLI::App& app, int& exit_code);

}  // namespace tilam::cli
