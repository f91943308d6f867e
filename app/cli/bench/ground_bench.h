#pragma once
// `tilam bench ground`: the ground filter's speed and quality on a KITTI frame and a simulated scan.

#include <CLI/CLI.hpp>

namespace tilam::cli::bench {

/// Registers the `ground` subcommand under `bench`.
void addGroundBench(CLI::App& bench, int& exit_code);

}  // namespace tilam::cli::bench
