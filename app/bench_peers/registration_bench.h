#pragma once
// `tilam bench registration` (run by tilam-bench-peers): our engine against PCL 1.13 (ICP, GICP) and Open3D in
// the same run.

#include <CLI/CLI.hpp>

namespace tilam::cli::bench {

/// Registers the `registration` subcommand under `bench` (tilam-bench-peers' root).
void addRegistrationBench(CLI::App& bench, int& exit_code);

}  // namespace tilam::cli::bench
