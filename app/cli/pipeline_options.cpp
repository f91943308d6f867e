#include "cli/pipeline_options.h"

#include <cmath>

#include "tilam/core/format.h"

namespace tilam::cli {

Result<PipelineSettings> pipelineSettings(const PipelineOptions& o, const std::string& method) {
  PipelineSettings s;
  if (Status st = fromString(method, s.method); !st) return Error("--method: " + st.message());
  if (Status st = fromString(o.terrain, s.terrain); !st) return Error("--terrain: " + st.message());
  s.terrain_update = !o.no_terrain_update;
  s.ekf.estimate_odometry_scale = o.estimate_scale;
  s.ekf.estimate_model_tilt = o.estimate_tilt;
  s.smooth = o.smooth;
  if (!o.init_error.empty()) {
    if (o.init_error.size() != 3) return Error("--init-error needs X,Y,Z (metres)");
    s.initial_position_error_m = Eigen::Vector3d(o.init_error[0], o.init_error[1], o.init_error[2]);
  }
  if (!(std::isfinite(o.init_search) && o.init_search >= 0.0 && o.init_search <= InitialSearchSettings::kMaxRadiusM))
    return Error("--init-search: the search radius must be a number of metres in [0, " +
                 formatCompact(InitialSearchSettings::kMaxRadiusM) + "] (0: off), is " + std::to_string(o.init_search));
  s.init_search.radius_m = o.init_search;
  if (!(std::isfinite(o.init_search_window) && o.init_search_window > 0.0 && o.init_search_window <= 100.0))
    return Error("--init-search-window: the travel the search uses must be a number of metres in (0, 100], is " +
                 std::to_string(o.init_search_window));
  s.init_search.window_m = o.init_search_window;
  if (o.threads) s.registration.num_threads = *o.threads;
  if (Status st = s.validate(); !st) return st.error();
  return s;
}

void addPipelineOptions(CLI::App* cmd, PipelineOptions& o) {
  cmd->add_option("--terrain", o.terrain,
                  "Robot-terrain inclination model: surface (height grid of robust local fits) or paper (the\n"
                  "paper's triangle patches along the path with linear fits h1, h2, h3)")
      ->check(CLI::IsMember({"surface", "paper"}))
      ->capture_default_str();
  cmd->add_flag("--no-terrain-update", o.no_terrain_update,
                "TILAM without the terrain constraint (ablation: dead reckoning + IMU between scans)");
  cmd->add_flag("--estimate-scale", o.estimate_scale,
                "Estimate the odometry scale (wheel slip) as an EKF state, learned from ICP merges and, for\n"
                "TILAM, the terrain (any method; the run's name gets -scale)");
  cmd->add_flag("--estimate-tilt", o.estimate_tilt,
                "Estimate each terrain model's tilt (the pitch and roll error of the scan pose it was fitted\n"
                "at) as EKF states, so that it does not bias the interval's terrain constraints (TILAM; the\n"
                "run's name gets -tilt)");
  cmd->add_flag("--smooth", o.smooth,
                "Smooth the trajectory offline over the whole run (Rauch-Tung-Striebel: every pose uses every\n"
                "measurement; for review); the filter's own goes to filter_trajectory.tum (the run's name gets\n"
                "-smooth)");
  cmd->add_option("--init-error", o.init_error, "Add X,Y,Z metres to the EKF's initial position (Table 3)")
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--init-search", o.init_search,
                  "Search the first metres of the first interval's dead-reckoned path against the first scan's\n"
                  "terrain model for the initial horizontal position within R metres (TILAM; 0: off). Accepted only\n"
                  "on one clear likelihood peak; it declines on flat or ambiguous terrain (the run gets -search-R)")
      ->capture_default_str();
  cmd->add_option("--init-search-window", o.init_search_window,
                  "Travel of the first interval the initial search uses, metres (it ends at the next used scan\n"
                  "at the latest)")
      ->capture_default_str();
  cmd->add_option("--threads", o.threads, "Threads of the registration (0: all cores)")->check(CLI::Range(0, 1024));
  cmd->add_option("--convergence-errors", o.convergence_errors,
                  "Initial errors per axis for Table 3, metres (TILAM runs)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--convergence-threshold", o.convergence_threshold_m,
                  "Table 3: converged once the run stays this close to the run without the error, metres")
      ->check(CLI::Range(1e-6, 10.0))
      ->capture_default_str();
  cmd->add_flag("--no-convergence", o.no_convergence, "Skip Table 3 (saves one pipeline run per initial error)");
}

}  // namespace tilam::cli
