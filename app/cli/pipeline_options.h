#pragma once
// The pipeline's settings from the command line, shared by tilam process, tilam compare and tilam study.

#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "tilam/core/pipeline/pipeline.h"
#include "tilam/core/result.h"

namespace tilam::cli {

/// The options that shape a pipeline run (process and compare take them all; study uses the defaults).
struct PipelineOptions {
  std::string terrain = "surface";
  bool no_terrain_update = false;
  bool estimate_scale = false;
  bool estimate_tilt = false;
  bool smooth = false;
  std::vector<double> init_error;  // X Y Z metres
  double init_search = 0.0;        // radius, metres; 0: off
  double init_search_window = InitialSearchSettings{}.window_m;
  std::optional<int> threads;
  std::vector<double> convergence_errors = {0.1, 0.2, 0.3, 0.4};
  double convergence_threshold_m = 0.02;
  bool no_convergence = false;
};

/// The settings of one run of `method` ("tilam", "icp-slam", "odometry") under `o`; the Error names the option.
Result<PipelineSettings> pipelineSettings(const PipelineOptions& o, const std::string& method);

/// Registers --terrain, --no-terrain-update, --estimate-scale, --estimate-tilt, --smooth, --init-error,
/// --init-search, --threads and the convergence options on `cmd`.
void addPipelineOptions(CLI::App* cmd, PipelineOptions& o);

}  // namespace tilam::cli
