#include "tilam/core/pipeline/report.h"

#include <cmath>
#include <string>

#include "tilam/core/format.h"

namespace tilam {

std::string runVariantName(const PipelineSettings& s) {
  std::string name = toString(s.method);
  if (s.method == LocalizationMethod::Tilam) {
    if (!s.terrain_update) {
      name += "-no-terrain-update";
    } else if (s.terrain == TerrainModelKind::Paper) {
      name += "-paper-terrain";
    }
    if (!s.initial_position_error_m.isZero())
      name += "-init-" + formatCompact(s.initial_position_error_m.x()) + "-" +
              formatCompact(s.initial_position_error_m.y()) + "-" + formatCompact(s.initial_position_error_m.z());
    if (s.init_search.enabled()) name += "-search-" + formatCompact(s.init_search.radius_m);
  }
  // The estimator upgrades apply to every method.
  if (s.ekf.estimate_odometry_scale) name += "-scale";
  if (s.ekf.estimate_model_tilt) name += "-tilt";
  if (s.smooth) name += "-smooth";
  return name;
}

ProcessReport makeReport(const Session& session, const PipelineResult& result) {
  ProcessReport r;
  r.session_name = session.manifest.name;
  r.method = toString(result.settings.method);
  r.variant = runVariantName(result.settings);
  r.settings = result.settings;
  r.num_scans = session.scans.size();
  r.scans = result.scans;
  r.intervals = result.intervals;
  r.map_points = result.map_W.size();
  for (const TerrainSnapshot& terrain : result.terrain_models)
    r.terrain_models.push_back({terrain.scan_index, std::string(terrain.model().kind()), terrain.build_s});
  if (!session.markers.empty()) r.markers = markerErrors(result.trajectory, session.markers);
  if (session.ground_truth.size() >= 2) r.trajectory_errors = trajectoryErrors(result.trajectory, session.ground_truth);
  r.observability = runObservability(result, session.ground_truth);
  r.initial_search = result.initial_search;

  TimingTable& t = r.timing;
  for (const IntervalOutcome& interval : result.intervals) {
    double seconds = interval.ekf_s;
    for (const TerrainSnapshot& terrain : result.terrain_models)
      if (terrain.scan_index == interval.terrain_scan_index) seconds += terrain.build_s;
    t.localization_s.push_back(seconds);
    t.localization_total_s += seconds;
  }
  double other_ground_s = 0.0;
  for (const ScanOutcome& scan : result.scans) {
    if (!scan.used) continue;
    ++r.num_scans_used;
    if (scan.registration) {
      ++r.num_icp_matches;
      if (scan.registration->accepted) ++r.num_icp_accepted;
      const double seconds = scan.ground_s + scan.registration_s + scan.map_s;
      t.matching_s.push_back(seconds);
      t.matching_total_s += seconds;
    } else {
      other_ground_s += scan.ground_s + scan.map_s;
    }
  }
  t.total_s = t.localization_total_s + t.matching_total_s + other_ground_s;
  t.wall_clock_s = result.total_s;
  return r;
}

Result<std::vector<ConvergenceRow>> convergenceStudy(const Session& session, const PipelineSettings& settings,
                                                     const PipelineResult& nominal,
                                                     const std::vector<Eigen::Vector3d>& initial_errors_m,
                                                     double threshold_m, const ProgressCallback& progress) {
  // The motion starts with the first non-zero encoder speed.
  double start_s = session.odometry.empty() ? 0.0 : session.odometry.back().t_s;
  for (const OdometrySample& o : session.odometry) {
    if (o.speed_m_s != 0.0) {
      start_s = o.t_s;
      break;
    }
  }
  double next_scan_s = nominal.trajectory.empty() ? 0.0 : nominal.trajectory.back().t_s;
  for (const ScanOutcome& scan : nominal.scans) {
    if (scan.used && scan.t_s > start_s) {
      next_scan_s = scan.t_s;
      break;
    }
  }
  std::vector<ConvergenceRow> rows;
  for (std::size_t i = 0; i < initial_errors_m.size(); ++i) {
    const std::string step =
        "initial error " + std::to_string(i + 1) + " of " + std::to_string(initial_errors_m.size());
    if (!reportProgress(progress, static_cast<double>(i) / static_cast<double>(initial_errors_m.size()), step))
      return Error("convergence study cancelled at " + step);
    PipelineSettings perturbed = settings;
    perturbed.initial_position_error_m = initial_errors_m[i];
    Result<PipelineResult> run = runPipeline(session, perturbed);
    if (!run) return run.error().withContext(step);
    ConvergenceRow row;
    row.initial_error_m = initial_errors_m[i];
    row.threshold_m = threshold_m;
    row.start_s = start_s;
    row.period_s = convergencePeriod(run->trajectory, nominal.trajectory, start_s, threshold_m);
    const std::optional<Eigen::Isometry3d> a = interpolatePose(run->trajectory, next_scan_s);
    const std::optional<Eigen::Isometry3d> b = interpolatePose(nominal.trajectory, next_scan_s);
    if (a && b) row.distance_at_next_scan_m = (a->translation() - b->translation()).norm();
    if (!session.markers.empty()) row.marker_error_mean_m = markerErrors(run->trajectory, session.markers).d.mean_m;
    row.initial_search = run->initial_search;
    if (run->initial_search && session.ground_truth.size() >= 2) {
      const std::optional<Eigen::Isometry3d> truth = interpolatePose(session.ground_truth, run->initial_search->t_s);
      if (truth) {
        const Eigen::Vector2d t = truth->translation().head<2>();
        row.search_error_before_m = (run->initial_search->position_before_W.head<2>() - t).norm();
        row.search_error_after_m = (run->initial_search->position_after_W.head<2>() - t).norm();
      }
    }
    rows.push_back(row);
  }
  return rows;
}

}  // namespace tilam
