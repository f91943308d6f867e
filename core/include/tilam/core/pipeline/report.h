#pragma once
// The report of one pipeline run: the paper's Tables 1-3 and ATE/RPE, computed from a PipelineResult and the
// session's ground truth. io/report_store.h writes it as report.json and report.md.

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tilam/core/pipeline/evaluation.h"
#include "tilam/core/pipeline/pipeline.h"
#include "tilam/core/pipeline/run_observability.h"
#include "tilam/core/progress.h"
#include "tilam/core/result.h"
#include "tilam/core/session.h"

namespace tilam {

/// Table 2: where the time went (wall clock, this machine).
struct TimingTable {
  /// Localization between two used scans (and after the last): EKF prediction and updates plus the fit of the
  /// terrain model that served the interval (TILAM's "terrain inclination aided localization"; the
  /// baselines' "odometry-based localization").
  std::vector<double> localization_s;
  /// Per ICP match: ground separation of the new scan, the map's preparation, registration and the map update.
  std::vector<double> matching_s;
  double localization_total_s = 0.0;
  double matching_total_s = 0.0;
  /// localization_total_s + matching_total_s + ground separation of scans without ICP (the first scan).
  double total_s = 0.0;
  double wall_clock_s = 0.0;  ///< the whole runPipeline call, everything included
};

/// One row of Table 3.
struct ConvergenceRow {
  Eigen::Vector3d initial_error_m = Eigen::Vector3d::Zero();
  /// From the start of the motion to the time after which the run stays within threshold_m of the run
  /// without the injected error; -1 when it never does.
  double period_s = -1.0;
  double threshold_m = 0.02;
  double start_s = 0.0;  ///< start of the motion (the first non-zero encoder speed)
  /// Distance to the unperturbed run at the first used scan after the start (where ICP would take over).
  double distance_at_next_scan_m = 0.0;
  /// Marker error of the perturbed run, for reference.
  double marker_error_mean_m = 0.0;
  /// The perturbed run's initial-position search, when the settings have it on.
  std::optional<InitialSearchRecord> initial_search;
  /// Horizontal distance of the perturbed run to the ground truth at the end of the search's window, before and
  /// after the search (NaN without a ground-truth trajectory or a search).
  double search_error_before_m = std::numeric_limits<double>::quiet_NaN();
  double search_error_after_m = std::numeric_limits<double>::quiet_NaN();
};

/// One terrain model of a run, as report.json lists it (the model itself is in terrain/NNN.json).
struct TerrainModelRecord {
  int scan_index = 0;
  std::string kind;      ///< "surface" or "paper"
  double build_s = 0.0;  ///< wall clock of the fit
};

/// Everything report.json holds.
struct ProcessReport {
  std::string session_name;
  std::string method;   ///< toString(LocalizationMethod)
  std::string variant;  ///< results directory name: method plus ablation suffixes
  PipelineSettings settings;
  std::size_t num_scans = 0;                          ///< in the session
  std::size_t num_scans_used = 0;                     ///< by this method
  std::size_t num_icp_matches = 0;                    ///< registrations run
  std::size_t num_icp_accepted = 0;                   ///< registrations that passed the quality gate
  std::optional<MarkerErrors> markers;                ///< Table 1, when the session has markers
  std::optional<TrajectoryErrors> trajectory_errors;  ///< when it has a ground-truth trajectory
  TimingTable timing;                                 ///< Table 2
  std::vector<ConvergenceRow> convergence;            ///< Table 3 (TILAM runs only, when requested)
  std::vector<ScanOutcome> scans;
  std::vector<IntervalOutcome> intervals;
  std::size_t map_points = 0;
  std::vector<TerrainModelRecord> terrain_models;  ///< in the order of PipelineResult::terrain_models
  /// The terrain's observability of position per interval and per constraint place (run_observability.h).
  RunObservability observability;
  /// What the initial-position search did (`--init-search`), when it ran.
  std::optional<InitialSearchRecord> initial_search;
};

/// The results directory name of a run: "tilam", "icp-slam", "odometry", with "-paper-terrain",
/// "-no-terrain-update", "-init-X-Y-Z" and "-search-R" (the initial-position search) appended for the TILAM
/// ablations.
std::string runVariantName(const PipelineSettings& settings);

/// Tables 1 and 2 and the scan list of a finished run.
ProcessReport makeReport(const Session& session, const PipelineResult& result);

/// Table 3: reruns the pipeline with each initial position error and measures the convergence period
/// against `nominal` (the run without injected error, same settings). Errors as runPipeline.
Result<std::vector<ConvergenceRow>> convergenceStudy(const Session& session, const PipelineSettings& settings,
                                                     const PipelineResult& nominal,
                                                     const std::vector<Eigen::Vector3d>& initial_errors_m,
                                                     double threshold_m = 0.02, const ProgressCallback& progress = {});

}  // namespace tilam
