#pragma once
// tilam-bench-peers, the executable that carries the benchmarks' PCL and Open3D peers (app/bench_peers): where
// `tilam` finds it, and the `tilam bench` subcommands that hand over to it.

#include <filesystem>
#include <optional>

#include <CLI/CLI.hpp>

namespace tilam::cli::bench {

/// tilam-bench-peers beside this executable (the build tree) or in <prefix>/libexec/tilam (installed), if there.
std::optional<std::filesystem::path> findBenchPeers();

/// Registers `registration` under `bench`: every argument, --help included, goes to
/// `tilam-bench-peers registration`, which replaces this process.
void addRegistrationBench(CLI::App& bench, int& exit_code);

/// Registers `startup` under `bench`: whole-process times of `tilam --help`, `tilam merge` and PCL's GICP as a
/// process (tilam-bench-peers pcl-merge) on the koide3 pair, alternating.
void addStartupBench(CLI::App& bench, int& exit_code);

}  // namespace tilam::cli::bench
