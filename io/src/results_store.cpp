#include "tilam/io/results_store.h"

#include <cmath>
#include <string>
#include <system_error>

#include <nlohmann/json.hpp>

#include "file_util.h"
#include "tilam/core/format.h"
#include "tilam/core/rotation.h"
#include "tilam/io/atomic_file.h"
#include "tilam/io/cloud_readers.h"
#include "tilam/io/terrain_store.h"
#include "tilam/io/tum.h"

namespace tilam {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json statsJson(const ErrorStats& s) {
  return {{"mean_m", s.mean_m},
          {"variance_m2", s.variance_m2},
          {"std_m", s.std_m},
          {"rms_m", s.rms_m},
          {"max_abs_m", s.max_abs_m}};
}

json vectorJson(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

double mean(const std::vector<double>& v) {
  double sum = 0.0;
  for (double x : v) sum += x;
  return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
}

json scanJson(const ScanOutcome& s) {
  json j = {{"index", s.scan_index}, {"t_s", s.t_s}, {"used", s.used}, {"points", s.num_points}};
  if (!s.used) {
    j["odometry_distance_m"] = s.odometry_distance_m;
    return j;
  }
  j["odometry_distance_m"] = s.odometry_distance_m;
  j["ground_points"] = s.num_ground;
  j["non_ground_points"] = s.num_non_ground;
  if (s.ground_score) {
    j["ground_precision"] = s.ground_score->precision;
    j["ground_recall"] = s.ground_score->recall;
  }
  j["merged"] = s.merged;
  const Eigen::Isometry3d correction = s.T_W_B_prior.inverse() * s.T_W_B;
  j["position_W"] = vectorJson(s.T_W_B.translation());
  if (s.registration) {
    const RegistrationResult& r = *s.registration;
    j["icp"] = {{"accepted", r.accepted},
                {"rejection_reason", r.rejection_reason},
                {"converged", r.converged},
                {"iterations", r.iterations},
                {"source_points", r.num_source_points},
                {"target_points", r.num_target_points},
                {"inlier_ratio", r.inlier_ratio},
                {"rms_m", r.rms_m},
                {"information_ratio", r.information_ratio},
                {"correction_m", correction.translation().norm()},
                {"correction_deg", Eigen::AngleAxisd(correction.linear()).angle() * kRadToDeg}};
  }
  j["seconds"] = {{"ground", s.ground_s}, {"registration", s.registration_s}, {"map", s.map_s}};
  return j;
}

}  // namespace

fs::path runResultsDirectory(const fs::path& session_dir, const std::string& variant) {
  return session_dir / "results" / variant;
}

std::string formatReportJson(const ProcessReport& r) {
  const PipelineSettings& s = r.settings;
  json j;
  j["format"] = "tilam-report";
  j["version"] = kReportFormatVersion;
  j["session"] = r.session_name;
  j["method"] = r.method;
  j["variant"] = r.variant;
  j["settings"] = {{"terrain_model", toString(s.terrain)},
                   {"terrain_update", s.terrain_update},
                   {"tilam_spacing_m", s.tilam_spacing_m},
                   {"icp_slam_spacing_m", s.icp_slam_spacing_m},
                   {"initial_position_error_m", vectorJson(s.initial_position_error_m)},
                   {"registration_metric", toString(s.registration.metric)},
                   {"registration_voxel_m", s.registration.voxel_size_m},
                   {"map_voxel_m", s.map_voxel_m},
                   {"ground_limit_dz_m", s.ground.limit_dz_m},
                   {"ground_limit_slope", s.ground.limit_slope}};
  j["scans"] = {{"in_session", r.num_scans}, {"used", r.num_scans_used}};
  j["icp_matches"] = r.num_icp_matches;
  j["icp_accepted"] = r.num_icp_accepted;
  if (r.markers) {
    const MarkerErrors& m = *r.markers;
    json per = json::array();
    for (std::size_t i = 0; i < m.t_s.size(); ++i)
      per.push_back({{"t_s", m.t_s[i]}, {"error_m", vectorJson(m.error_m[i])}});
    j["table1_marker_errors"] = {{"markers", m.num_markers}, {"scored", m.num_scored}, {"x", statsJson(m.x)},
                                 {"y", statsJson(m.y)},      {"z", statsJson(m.z)},    {"d", statsJson(m.d)},
                                 {"per_marker", per}};
  }
  if (r.trajectory_errors) {
    const TrajectoryErrors& t = *r.trajectory_errors;
    j["trajectory_errors"] = {{"poses", t.num_poses},
                              {"ate", statsJson(t.ate)},
                              {"rpe_distance_m", t.rpe_distance_m},
                              {"rpe_segments", t.num_segments},
                              {"rpe", statsJson(t.rpe)}};
  }
  const TimingTable& t = r.timing;
  j["table2_timing"] = {{"localization_s", t.localization_s},
                        {"localization_mean_s", mean(t.localization_s)},
                        {"localization_total_s", t.localization_total_s},
                        {"matching_s", t.matching_s},
                        {"matching_mean_s", mean(t.matching_s)},
                        {"matching_total_s", t.matching_total_s},
                        {"total_s", t.total_s},
                        {"wall_clock_s", t.wall_clock_s}};
  json conv = json::array();
  for (const ConvergenceRow& c : r.convergence)
    conv.push_back({{"initial_error_m", vectorJson(c.initial_error_m)},
                    {"period_s", c.period_s},
                    {"converged", c.period_s >= 0.0},
                    {"threshold_m", c.threshold_m},
                    {"motion_start_s", c.start_s},
                    {"distance_at_next_scan_m", c.distance_at_next_scan_m},
                    {"marker_error_mean_m", c.marker_error_mean_m}});
  j["table3_convergence"] = conv;
  json scans = json::array();
  for (const ScanOutcome& s : r.scans) scans.push_back(scanJson(s));
  j["scan_outcomes"] = scans;
  json intervals = json::array();
  for (const IntervalOutcome& i : r.intervals)
    intervals.push_back({{"t0_s", i.t0_s},
                         {"t1_s", i.t1_s},
                         {"terrain_scan", i.terrain_scan_index},
                         {"imu_steps", i.steps},
                         {"terrain_applied", i.terrain_applied},
                         {"terrain_gated", i.terrain_gated},
                         {"terrain_not_covered", i.terrain_not_covered},
                         {"ekf_s", i.ekf_s}});
  j["intervals"] = intervals;
  j["map_points"] = r.map_points;
  return j.dump(2) + "\n";
}

std::string formatReportMarkdown(const ProcessReport& r) {
  std::string md;
  md += "# " + r.variant + " on " + r.session_name + "\n\n";
  md += "Method `" + r.method + "`, terrain model `" + std::string(toString(r.settings.terrain)) + "`" +
        (r.settings.terrain_update ? "" : " (terrain update off)") + "; " + std::to_string(r.num_scans_used) + " of " +
        std::to_string(r.num_scans) + " scans used, " + std::to_string(r.num_icp_matches) + " ICP matches (" +
        std::to_string(r.num_icp_accepted) + " accepted).\n\n";
  if (r.markers) {
    const MarkerErrors& m = *r.markers;
    md += "## Table 1: errors at the ground-truth markers\n\n";
    md += std::to_string(m.num_scored) +
          " markers, estimate minus truth; mean in m, variance in m² (the paper's "
          "columns say \"variance (m)\").\n\n";
    md += "| | mean x | var x | mean y | var y | mean z | var z | mean d | var d |\n";
    md += "|---|---|---|---|---|---|---|---|---|\n";
    md += "| " + r.variant + " | " + formatFixed(m.x.mean_m, 4) + " | " + formatFixed(m.x.variance_m2, 5) + " | " +
          formatFixed(m.y.mean_m, 4) + " | " + formatFixed(m.y.variance_m2, 5) + " | " + formatFixed(m.z.mean_m, 4) +
          " | " + formatFixed(m.z.variance_m2, 5) + " | " + formatFixed(m.d.mean_m, 4) + " | " +
          formatFixed(m.d.variance_m2, 5) + " |\n";
    md += "| paper TILAM | -0.0126 | 0.0898 | 0.0326 | 0.0105 | -0.0165 | 0.0018 | 0.0386 | 0.0904 |\n";
    md += "| paper ICP-based SLAM | -0.0125 | 0.1324 | -0.2016 | 0.0842 | -0.0781 | 0.0288 | 0.2166 | 0.1595 |\n\n";
  }
  if (r.trajectory_errors) {
    const TrajectoryErrors& t = *r.trajectory_errors;
    md += "Full ground-truth trajectory (" + std::to_string(t.num_poses) + " poses): ATE RMSE " +
          formatFixed(t.ate.rms_m, 4) + " m, mean " + formatFixed(t.ate.mean_m, 4) + " m, max " +
          formatFixed(t.ate.max_abs_m, 4) + " m; RPE over " + formatFixed(t.rpe_distance_m, 1) + " m: RMSE " +
          formatFixed(t.rpe.rms_m, 4) + " m.\n\n";
  }
  const TimingTable& t = r.timing;
  md += "## Table 2: computation time\n\n";
  md += "Wall clock on this machine (the paper's 2012 hardware was slower).\n\n";
  md += "| | localization | matching | total |\n|---|---|---|---|\n";
  md += "| " + r.variant + " | " + formatFixed(mean(t.localization_s), 4) + " s × " +
        std::to_string(t.localization_s.size()) + " = " + formatFixed(t.localization_total_s, 4) + " s | " +
        formatFixed(mean(t.matching_s), 4) + " s × " + std::to_string(t.matching_s.size()) + " = " +
        formatFixed(t.matching_total_s, 4) + " s | " + formatFixed(t.total_s, 4) + " s |\n";
  md += "| paper TILAM | 0.09 s × 3 = 0.27 s | 1.2 s × 2 = 2.4 s | 2.67 s |\n";
  md += "| paper ICP-based SLAM | 0.02 s × 5 = 0.1 s | 1.2 s × 5 = 6 s | 6.1 s |\n\n";
  md += "The whole run (wall clock, everything but reading the session): " + formatFixed(t.wall_clock_s, 4) + " s.\n\n";
  if (!r.convergence.empty()) {
    md += "## Table 3: convergence from an initial position error\n\n";
    md += "Period from the start of the motion until the run stays within " +
          formatFixed(r.convergence[0].threshold_m, 3) + " m of the run without the error.\n\n";
    md += "| initial error (m) | convergence period (s) | paper (s) | distance at the next scan (m) |\n";
    md += "|---|---|---|---|\n";
    const char* paper[] = {"3.5", "4", "28", "32"};
    for (std::size_t i = 0; i < r.convergence.size(); ++i) {
      const ConvergenceRow& c = r.convergence[i];
      const Eigen::Vector3d& e = c.initial_error_m;
      std::string paper_value = "-";
      for (int k = 0; k < 4; ++k)
        if (e.isApprox(Eigen::Vector3d::Constant(0.1 * (k + 1)), 1e-9)) paper_value = paper[k];
      md += "| (" + formatFixed(e.x(), 2) + ", " + formatFixed(e.y(), 2) + ", " + formatFixed(e.z(), 2) + ") | " +
            (c.period_s >= 0.0 ? formatFixed(c.period_s, 1) : std::string("not within the run")) + " | " + paper_value +
            " | " + formatFixed(c.distance_at_next_scan_m, 4) + " |\n";
    }
    md += "\n";
  }
  md += "## Scans\n\n| scan | t (s) | used | ground | non-ground | ICP | inliers | RMS (m) | correction (m) |\n";
  md += "|---|---|---|---|---|---|---|---|---|\n";
  for (const ScanOutcome& s : r.scans) {
    md += "| " + std::to_string(s.scan_index) + " | " + formatFixed(s.t_s, 1) + " | " + (s.used ? "yes" : "no") + " | ";
    if (!s.used) {
      md += "| | | | | |\n";
      continue;
    }
    md += std::to_string(s.num_ground) + " | " + std::to_string(s.num_non_ground) + " | ";
    if (s.registration) {
      const RegistrationResult& reg = *s.registration;
      md += std::string(reg.accepted ? "accepted" : "rejected: " + reg.rejection_reason) + " | " +
            formatFixed(reg.inlier_ratio, 3) + " | " + formatFixed(reg.rms_m, 3) + " | " +
            formatFixed((s.T_W_B_prior.inverse() * s.T_W_B).translation().norm(), 4) + " |\n";
    } else {
      md += "reference | | | |\n";
    }
  }
  return md;
}

Status writeRunResults(const fs::path& dir, const PipelineResult& result, const ProcessReport& report) {
  const std::string name = dir.string();
  std::error_code ec;
  if (dir.has_parent_path()) {
    fs::create_directories(dir.parent_path(), ec);
    if (ec) return Error(name + ": cannot create the parent directory: " + ec.message());
  }
  const bool exists = fs::exists(fs::symlink_status(dir, ec));
  if (exists && !fs::is_directory(fs::symlink_status(dir, ec)))
    return Error(name + " exists and is not a directory; refusing to replace it");
  auto temp = io_detail::createUniqueDirectory(name + ".tmp-");
  if (!temp) return temp.error().withContext(name);
  io_detail::TreeRemover remove_temp(*temp);

  TILAM_RETURN_IF_ERROR(writeTum(*temp / "trajectory.tum", result.trajectory));
  CloudWriteOptions map_options;
  map_options.label_field = LabelField::Ground;  // the pipeline's classification, not the truth
  TILAM_RETURN_IF_ERROR(writePointCloud(*temp / "map.pcd", result.map_W, map_options));
  if (!result.terrain_models.empty()) {
    fs::create_directory(*temp / "terrain", ec);
    if (ec) return Error(name + ": cannot create the terrain directory: " + ec.message());
    for (const TerrainSnapshot& t : result.terrain_models) {
      const fs::path path = *temp / "terrain" / (formatZeroPadded(t.scan_index, 3) + ".json");
      if (t.surface) TILAM_RETURN_IF_ERROR(writeTerrainModel(path, *t.surface));
      if (t.paper) TILAM_RETURN_IF_ERROR(writeTerrainModel(path, *t.paper));
    }
  }
  TILAM_RETURN_IF_ERROR(writeFileAtomically(*temp / "report.json", formatReportJson(report)));
  TILAM_RETURN_IF_ERROR(writeFileAtomically(*temp / "report.md", formatReportMarkdown(report)));
  TILAM_RETURN_IF_ERROR(io_detail::installDirectory(*temp, dir, exists));
  remove_temp.release();
  return Status::ok();
}

}  // namespace tilam
