#include "tilam/io/results_store.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <system_error>

#include <nlohmann/json.hpp>

#include "file_util.h"
#include "json_document.h"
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

// The top three rows of T, row-major: 12 numbers with round-trip precision (the reader rebuilds T exactly).
json poseJson(const Eigen::Isometry3d& T) {
  json a = json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) a.push_back(T.matrix()(r, c));
  return a;
}

double mean(const std::vector<double>& v) {
  double sum = 0.0;
  for (double x : v) sum += x;
  return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
}

json informationJson(const Eigen::Matrix<double, 6, 6>& m) {
  json a = json::array();
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) a.push_back(m(r, c));
  return a;
}

json scanJson(const ScanOutcome& s) {
  json j = {{"index", s.scan_index}, {"t_s", s.t_s}, {"used", s.used}, {"points", s.num_points}};
  j["odometry_distance_m"] = s.odometry_distance_m;
  // Version 2: what the inspector's views need to show a stored run (readRunResults).
  j["T_W_B_prior"] = poseJson(s.T_W_B_prior);
  j["T_W_B"] = poseJson(s.T_W_B);
  if (!s.used) {
    j["merged"] = s.merged;
    return j;
  }
  j["ground_points"] = s.num_ground;
  j["non_ground_points"] = s.num_non_ground;
  if (s.ground_score) {
    j["ground_precision"] = s.ground_score->precision;
    j["ground_recall"] = s.ground_score->recall;
    const GroundScore& g = *s.ground_score;
    j["ground_score"] = {{"true_positive", g.true_positive},
                         {"false_positive", g.false_positive},
                         {"false_negative", g.false_negative},
                         {"true_negative", g.true_negative},
                         {"scored", g.scored},
                         {"precision", g.precision},
                         {"recall", g.recall},
                         {"f1", g.f1}};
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
                {"correction_deg", Eigen::AngleAxisd(correction.linear()).angle() * kRadToDeg},
                {"inliers", r.num_inliers},
                {"final_cost", r.final_cost},
                {"T_target_source", poseJson(r.T_target_source)},
                {"information", informationJson(r.information)},
                {"preprocess_s", r.preprocess_s},
                {"optimize_s", r.optimize_s}};
  }
  j["seconds"] = {{"ground", s.ground_s}, {"registration", s.registration_s}, {"map", s.map_s}};
  return j;
}

// JSON has no infinity: an uninformative sigma is null.
json finiteOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// The observability section (core/pipeline/run_observability.h): per interval and per constraint place, a few
// dozen rows for a 15 m run.
json observabilityJson(const RunObservability& o, const EkfSettings& ekf) {
  json intervals = json::array();
  for (const IntervalObservability& i : o.intervals) {
    json row = {
        {"interval", i.interval},
        {"t0_s", i.t0_s},
        {"t1_s", i.t1_s},
        {"terrain_scan", i.terrain_scan_index},
        {"distance_m", i.distance_m},
        {"constraints", i.constraints},
        {"terrain_information_xx_xy_yy", json::array({i.information(0, 0), i.information(0, 1), i.information(1, 1)})},
        {"terrain_along_information", i.terrain_along_information},
        {"terrain_along_sigma_m", finiteOrNull(i.terrain_along_sigma_m)},
        {"odometry_drift_sigma_m", i.odometry_drift_sigma_m},
        {"ekf_position_sigma_m", i.ekf_position_sigma_m},
        {"ekf_along_sigma_m", i.ekf_along_sigma_m}};
    if (i.along_error_m) row["along_error_m"] = *i.along_error_m;
    intervals.push_back(row);
  }
  json samples = json::array();
  for (const ObservabilitySample& s : o.samples)
    samples.push_back({{"t_s", s.t_s},
                       {"xy_W", json::array({s.xy_W.x(), s.xy_W.y()})},
                       {"yaw_rad", s.yaw_rad},
                       {"along_information", s.along_information},
                       {"along_sigma_m", finiteOrNull(s.along_sigma_m)},
                       {"across_sigma_m", finiteOrNull(s.across_sigma_m)}});
  return {{"terrain_update_spacing_m", ekf.terrain_update_spacing_m},
          {"terrain_min_angle_sigma_rad", ekf.terrain_min_angle_sigma_rad},
          {"slip_fraction", ekf.slip_fraction},
          {"slip_correlation_time_s", ekf.slip_correlation_time_s},
          {"speed_noise_m_s", ekf.speed_noise_m_s},
          {"intervals", intervals},
          {"constraints", samples}};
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
                   {"ground_limit_slope", s.ground.limit_slope},
                   {"method", toString(s.method)},
                   {"scan_spacing_tolerance", s.scan_spacing_tolerance},
                   {"terrain_radius_m", s.terrain_radius_m},
                   {"terrain_voxel_m", s.terrain_voxel_m},
                   {"registration_target_margin_m", s.registration_target_margin_m},
                   {"ground_min_run_m", s.ground.min_run_m},
                   {"ground_gradient_run_m", s.ground.gradient_run_m},
                   {"ground_pseudo_line_bin_deg", s.ground.pseudo_line_bin_deg},
                   {"ground_use_scan_lines", s.ground.use_scan_lines},
                   {"estimate_odometry_scale", s.ekf.estimate_odometry_scale},
                   {"estimate_model_tilt", s.ekf.estimate_model_tilt},
                   {"smooth", s.smooth},
                   {"init_search_radius_m", s.init_search.radius_m},
                   {"init_search_window_m", s.init_search.window_m}};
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
  for (std::size_t k = 0; k < r.convergence.size(); ++k) {
    const ConvergenceRow& c = r.convergence[k];
    if (!c.initial_search) continue;
    const InitialSearchResult& q = c.initial_search->search;
    conv[k]["initial_search"] = {{"status", toString(q.status)},
                                 {"reason", q.reason},
                                 {"offset_m", json::array({q.offset_m.x(), q.offset_m.y()})},
                                 {"sigma_m", finiteOrNull(q.sigma_m)},
                                 {"search_s", q.search_s},
                                 {"error_before_m", finiteOrNull(c.search_error_before_m)},
                                 {"error_after_m", finiteOrNull(c.search_error_after_m)}};
  }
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
  json terrain = json::array();
  for (const TerrainModelRecord& t : r.terrain_models)
    terrain.push_back({{"scan", t.scan_index}, {"kind", t.kind}, {"build_s", t.build_s}});
  j["terrain_models"] = terrain;
  j["observability"] = observabilityJson(r.observability, s.ekf);
  if (r.initial_search) {
    const InitialSearchRecord& rec = *r.initial_search;
    const InitialSearchResult& q = rec.search;
    const bool finite_cov = q.covariance_m2.allFinite();
    j["initial_search"] = {{"status", toString(q.status)},
                           {"accepted", q.accepted()},
                           {"reason", q.reason},
                           {"offset_m", json::array({q.offset_m.x(), q.offset_m.y()})},
                           {"covariance_m2", finite_cov ? json::array({q.covariance_m2(0, 0), q.covariance_m2(0, 1),
                                                                       q.covariance_m2(1, 1)})
                                                        : json(nullptr)},
                           {"sigma_m", finiteOrNull(q.sigma_m)},
                           {"log_likelihood_margin", finiteOrNull(q.log_likelihood_margin)},
                           {"exclusion_m", finiteOrNull(q.exclusion_m)},
                           {"peaks", q.peaks},
                           {"places", q.places},
                           {"hypotheses", q.hypotheses},
                           {"hypotheses_covered", q.covered},
                           {"search_s", q.search_s},
                           {"t_s", rec.t_s},
                           {"window_m", rec.window_m},
                           {"position_before_W", vectorJson(rec.position_before_W)},
                           {"position_after_W", vectorJson(rec.position_after_W)}};
  }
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
  const auto sigma = [](double s) { return std::isfinite(s) ? formatFixed(s, 3) : std::string("∞"); };
  if (std::any_of(r.observability.intervals.begin(), r.observability.intervals.end(),
                  [](const IntervalObservability& i) { return i.terrain_scan_index >= 0; })) {
    md += "## Observability: what the terrain tells of the position along the track\n\n";
    md +=
        "Per interval (docs/method.md §Observability): the along-track 1σ the terrain constraints alone would give "
        "a common offset by the interval's end, the odometry's predicted drift over it, the EKF's along-track σ "
        "at its end and, with ground truth, the error there along the track.\n\n";
    md +=
        "| interval | t (s) | distance (m) | constraints | terrain-only σ (m) | odometry drift σ (m) | EKF σ (m) | "
        "error (m) |\n|---|---|---|---|---|---|---|---|\n";
    for (const IntervalObservability& i : r.observability.intervals) {
      md += "| " + std::to_string(i.interval) + " | " + formatFixed(i.t0_s, 1) + "–" + formatFixed(i.t1_s, 1) + " | " +
            formatFixed(i.distance_m, 2) + " | " + std::to_string(i.constraints) + " | " +
            (i.terrain_scan_index >= 0 ? sigma(i.terrain_along_sigma_m) : std::string("no model")) + " | " +
            formatFixed(i.odometry_drift_sigma_m, 3) + " | " + formatFixed(i.ekf_along_sigma_m, 3) + " | " +
            (i.along_error_m ? formatFixed(*i.along_error_m, 3) : std::string()) + " |\n";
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
  if (!result.filter_trajectory.empty())
    TILAM_RETURN_IF_ERROR(writeTum(*temp / "filter_trajectory.tum", result.filter_trajectory));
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

// ---------------------------------------------------------------------------------------------------------
// Reading (readRunResults): report.json is parsed strictly where the views need a value; keys they do not need
// (the tables, the Markdown's numbers) are not checked.

namespace {

using io_detail::JsonDocument;
using io_detail::ObjectReader;

Status readPose(const ObjectReader& o, const char* key, Eigen::Isometry3d& T) {
  double v[12];
  TILAM_RETURN_IF_ERROR(o.numbers(key, 12, v));
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = v[4 * r + c];
  T.matrix() = m;
  return Status::ok();
}

Status readSize(const ObjectReader& o, const char* key, std::size_t& out) {
  std::uint64_t v = 0;
  TILAM_RETURN_IF_ERROR(o.unsignedInteger(key, v));
  out = static_cast<std::size_t>(v);
  return Status::ok();
}

// The objects of the array `key` of `parent`.
Result<std::vector<ObjectReader>> objectArray(const JsonDocument& doc, const ObjectReader& parent, const char* key) {
  auto v = parent.member(key);
  if (!v) return v.error();
  const std::string path = parent.childPath(key);
  TILAM_RETURN_IF_ERROR(doc.expectArray(**v, path));
  std::vector<ObjectReader> out;
  for (std::size_t k = 0; k < (*v)->size(); ++k) {
    const std::string element = JsonDocument::element(path, k);
    TILAM_RETURN_IF_ERROR(doc.expectObject((**v)[k], element));
    out.emplace_back(doc, (**v)[k], element);
  }
  return out;
}

Status readSettings(const ObjectReader& top, PipelineSettings& s) {
  auto o = top.object("settings");
  if (!o) return o.error();
  std::string text;
  TILAM_RETURN_IF_ERROR(o->string("method", text));
  if (Status st = fromString(text, s.method); !st) return Error(o->at() + o->childPath("method") + ": " + st.message());
  TILAM_RETURN_IF_ERROR(o->string("terrain_model", text));
  if (Status st = fromString(text, s.terrain); !st)
    return Error(o->at() + o->childPath("terrain_model") + ": " + st.message());
  TILAM_RETURN_IF_ERROR(o->string("registration_metric", text));
  if (Status st = fromString(text, s.registration.metric); !st)
    return Error(o->at() + o->childPath("registration_metric") + ": " + st.message());
  TILAM_RETURN_IF_ERROR(o->boolean("terrain_update", s.terrain_update));
  // Reports written before the estimator upgrades have none.
  if (o->member("estimate_odometry_scale"))
    TILAM_RETURN_IF_ERROR(o->boolean("estimate_odometry_scale", s.ekf.estimate_odometry_scale));
  if (o->member("estimate_model_tilt"))
    TILAM_RETURN_IF_ERROR(o->boolean("estimate_model_tilt", s.ekf.estimate_model_tilt));
  if (o->member("smooth")) TILAM_RETURN_IF_ERROR(o->boolean("smooth", s.smooth));
  // ... nor the initial-position search.
  if (o->member("init_search_radius_m"))
    TILAM_RETURN_IF_ERROR(o->number("init_search_radius_m", s.init_search.radius_m));
  if (o->member("init_search_window_m"))
    TILAM_RETURN_IF_ERROR(o->number("init_search_window_m", s.init_search.window_m));
  TILAM_RETURN_IF_ERROR(o->number("tilam_spacing_m", s.tilam_spacing_m));
  TILAM_RETURN_IF_ERROR(o->number("icp_slam_spacing_m", s.icp_slam_spacing_m));
  TILAM_RETURN_IF_ERROR(o->numbers("initial_position_error_m", 3, s.initial_position_error_m.data()));
  TILAM_RETURN_IF_ERROR(o->number("registration_voxel_m", s.registration.voxel_size_m));
  TILAM_RETURN_IF_ERROR(o->number("map_voxel_m", s.map_voxel_m));
  TILAM_RETURN_IF_ERROR(o->number("scan_spacing_tolerance", s.scan_spacing_tolerance));
  TILAM_RETURN_IF_ERROR(o->number("terrain_radius_m", s.terrain_radius_m));
  TILAM_RETURN_IF_ERROR(o->number("terrain_voxel_m", s.terrain_voxel_m));
  TILAM_RETURN_IF_ERROR(o->number("registration_target_margin_m", s.registration_target_margin_m));
  TILAM_RETURN_IF_ERROR(o->number("ground_limit_dz_m", s.ground.limit_dz_m));
  TILAM_RETURN_IF_ERROR(o->number("ground_limit_slope", s.ground.limit_slope));
  TILAM_RETURN_IF_ERROR(o->number("ground_min_run_m", s.ground.min_run_m));
  TILAM_RETURN_IF_ERROR(o->number("ground_gradient_run_m", s.ground.gradient_run_m));
  TILAM_RETURN_IF_ERROR(o->number("ground_pseudo_line_bin_deg", s.ground.pseudo_line_bin_deg));
  TILAM_RETURN_IF_ERROR(o->boolean("ground_use_scan_lines", s.ground.use_scan_lines));
  if (Status v = s.validate(); !v) return Error(o->at() + "settings: " + v.message());
  return Status::ok();
}

Status readRegistration(const ObjectReader& o, RegistrationResult& r) {
  TILAM_RETURN_IF_ERROR(o.boolean("accepted", r.accepted));
  TILAM_RETURN_IF_ERROR(o.string("rejection_reason", r.rejection_reason));
  TILAM_RETURN_IF_ERROR(o.boolean("converged", r.converged));
  TILAM_RETURN_IF_ERROR(o.integer("iterations", r.iterations));
  TILAM_RETURN_IF_ERROR(readSize(o, "source_points", r.num_source_points));
  TILAM_RETURN_IF_ERROR(readSize(o, "target_points", r.num_target_points));
  TILAM_RETURN_IF_ERROR(readSize(o, "inliers", r.num_inliers));
  TILAM_RETURN_IF_ERROR(o.number("inlier_ratio", r.inlier_ratio));
  TILAM_RETURN_IF_ERROR(o.number("rms_m", r.rms_m));
  TILAM_RETURN_IF_ERROR(o.number("final_cost", r.final_cost));
  TILAM_RETURN_IF_ERROR(o.number("information_ratio", r.information_ratio));
  TILAM_RETURN_IF_ERROR(readPose(o, "T_target_source", r.T_target_source));
  double info[36];
  TILAM_RETURN_IF_ERROR(o.numbers("information", 36, info));
  for (int k = 0; k < 36; ++k) r.information(k / 6, k % 6) = info[k];
  TILAM_RETURN_IF_ERROR(o.number("preprocess_s", r.preprocess_s));
  TILAM_RETURN_IF_ERROR(o.number("optimize_s", r.optimize_s));
  return Status::ok();
}

Status readScan(const ObjectReader& o, const nlohmann::json& value, ScanOutcome& s) {
  TILAM_RETURN_IF_ERROR(o.integer("index", s.scan_index));
  TILAM_RETURN_IF_ERROR(o.number("t_s", s.t_s));
  TILAM_RETURN_IF_ERROR(o.boolean("used", s.used));
  TILAM_RETURN_IF_ERROR(readSize(o, "points", s.num_points));
  TILAM_RETURN_IF_ERROR(o.number("odometry_distance_m", s.odometry_distance_m));
  TILAM_RETURN_IF_ERROR(readPose(o, "T_W_B_prior", s.T_W_B_prior));
  TILAM_RETURN_IF_ERROR(readPose(o, "T_W_B", s.T_W_B));
  TILAM_RETURN_IF_ERROR(o.boolean("merged", s.merged));
  if (!s.used) return Status::ok();
  TILAM_RETURN_IF_ERROR(readSize(o, "ground_points", s.num_ground));
  TILAM_RETURN_IF_ERROR(readSize(o, "non_ground_points", s.num_non_ground));
  if (value.contains("ground_score")) {
    auto g = o.object("ground_score");
    if (!g) return g.error();
    GroundScore score;
    TILAM_RETURN_IF_ERROR(readSize(*g, "true_positive", score.true_positive));
    TILAM_RETURN_IF_ERROR(readSize(*g, "false_positive", score.false_positive));
    TILAM_RETURN_IF_ERROR(readSize(*g, "false_negative", score.false_negative));
    TILAM_RETURN_IF_ERROR(readSize(*g, "true_negative", score.true_negative));
    TILAM_RETURN_IF_ERROR(readSize(*g, "scored", score.scored));
    TILAM_RETURN_IF_ERROR(g->number("precision", score.precision));
    TILAM_RETURN_IF_ERROR(g->number("recall", score.recall));
    TILAM_RETURN_IF_ERROR(g->number("f1", score.f1));
    s.ground_score = score;
  }
  if (value.contains("icp")) {
    auto icp = o.object("icp");
    if (!icp) return icp.error();
    RegistrationResult r;
    TILAM_RETURN_IF_ERROR(readRegistration(*icp, r));
    s.registration = std::move(r);
  }
  auto seconds = o.object("seconds");
  if (!seconds) return seconds.error();
  TILAM_RETURN_IF_ERROR(seconds->number("ground", s.ground_s));
  TILAM_RETURN_IF_ERROR(seconds->number("registration", s.registration_s));
  TILAM_RETURN_IF_ERROR(seconds->number("map", s.map_s));
  return Status::ok();
}

Status readInterval(const ObjectReader& o, IntervalOutcome& i) {
  TILAM_RETURN_IF_ERROR(o.number("t0_s", i.t0_s));
  TILAM_RETURN_IF_ERROR(o.number("t1_s", i.t1_s));
  TILAM_RETURN_IF_ERROR(o.integer("terrain_scan", i.terrain_scan_index));
  TILAM_RETURN_IF_ERROR(readSize(o, "imu_steps", i.steps));
  TILAM_RETURN_IF_ERROR(readSize(o, "terrain_applied", i.terrain_applied));
  TILAM_RETURN_IF_ERROR(readSize(o, "terrain_gated", i.terrain_gated));
  TILAM_RETURN_IF_ERROR(readSize(o, "terrain_not_covered", i.terrain_not_covered));
  TILAM_RETURN_IF_ERROR(o.number("ekf_s", i.ekf_s));
  return Status::ok();
}

// report.json parsed, an object of the report format (its version is the reader's to check).
Result<JsonDocument> readReportDocument(const fs::path& path) {
  auto text = readWholeFile(path);
  if (!text) return text.error();
  auto parsed = JsonDocument::parse(*text, path.string());
  if (!parsed) return parsed.error();
  TILAM_RETURN_IF_ERROR(parsed->expectObject(parsed->root(), ""));
  TILAM_RETURN_IF_ERROR(ObjectReader(*parsed, parsed->root(), "").exactString("format", "tilam-report"));
  return parsed;
}

Status readInitialSearch(const JsonDocument& doc, const ObjectReader& o, InitialSearchRecord& rec);

// report.json's part of a PipelineResult; `map_points` gets the size map.pcd must have.
Status readReport(const fs::path& path, PipelineResult& result, std::size_t& map_points,
                  std::vector<TerrainModelRecord>& terrain) {
  auto parsed = readReportDocument(path);
  if (!parsed) return parsed.error();
  const JsonDocument& doc = *parsed;
  const ObjectReader top(doc, doc.root(), "");
  std::int64_t version = 0;
  TILAM_RETURN_IF_ERROR(top.integer("version", 0, 1000000, version));
  if (version < kReportFormatVersion)
    return Error(doc.at("version") + "report format version " + std::to_string(version) +
                 " lacks what the inspector needs (this build reads version " + std::to_string(kReportFormatVersion) +
                 "); re-run tilam process");
  if (version > kReportFormatVersion)
    return Error(doc.at("version") + "report format version " + std::to_string(version) +
                 " is newer than this build (version " + std::to_string(kReportFormatVersion) + ")");
  TILAM_RETURN_IF_ERROR(readSettings(top, result.settings));
  auto timing = top.object("table2_timing");
  if (!timing) return timing.error();
  TILAM_RETURN_IF_ERROR(timing->number("wall_clock_s", result.total_s));
  TILAM_RETURN_IF_ERROR(readSize(top, "map_points", map_points));

  auto scans = objectArray(doc, top, "scan_outcomes");
  if (!scans) return scans.error();
  const nlohmann::json& scan_values = doc.root()["scan_outcomes"];
  for (std::size_t k = 0; k < scans->size(); ++k) {
    ScanOutcome s;
    TILAM_RETURN_IF_ERROR(readScan((*scans)[k], scan_values[k], s));
    result.scans.push_back(std::move(s));
  }
  auto intervals = objectArray(doc, top, "intervals");
  if (!intervals) return intervals.error();
  for (const ObjectReader& o : *intervals) {
    IntervalOutcome i;
    TILAM_RETURN_IF_ERROR(readInterval(o, i));
    result.intervals.push_back(i);
  }
  auto models = objectArray(doc, top, "terrain_models");
  if (!models) return models.error();
  for (const ObjectReader& o : *models) {
    TerrainModelRecord t;
    TILAM_RETURN_IF_ERROR(o.integer("scan", t.scan_index));
    TILAM_RETURN_IF_ERROR(o.string("kind", t.kind));
    if (t.kind != "surface" && t.kind != "paper")
      return Error(o.at() + o.childPath("kind") + ": expected \"surface\" or \"paper\", found \"" + t.kind + "\"");
    TILAM_RETURN_IF_ERROR(o.number("build_s", t.build_s));
    terrain.push_back(std::move(t));
  }
  // Runs without the initial-position search (and reports written before it) have no section.
  if (top.member("initial_search")) {
    auto section = top.object("initial_search");
    if (!section) return section.error();
    InitialSearchRecord rec;
    TILAM_RETURN_IF_ERROR(readInitialSearch(doc, *section, rec));
    result.initial_search = rec;
  }
  return Status::ok();
}

// A sigma that may be null (infinite).
Status sigmaOrInfinity(const JsonDocument& doc, const ObjectReader& o, const char* key, double& out) {
  auto v = o.member(key);
  if (!v) return v.error();
  if ((*v)->is_null()) {
    out = std::numeric_limits<double>::infinity();
    return Status::ok();
  }
  return doc.number(**v, o.childPath(key), out);
}

// report.json's "initial_search" section (written when the search ran).
Status readInitialSearch(const JsonDocument& doc, const ObjectReader& o, InitialSearchRecord& rec) {
  InitialSearchResult& q = rec.search;
  std::string status;
  TILAM_RETURN_IF_ERROR(o.string("status", status));
  if (Status st = fromString(status, q.status); !st) return Error(o.at() + o.childPath("status") + ": " + st.message());
  TILAM_RETURN_IF_ERROR(o.string("reason", q.reason));
  TILAM_RETURN_IF_ERROR(o.numbers("offset_m", 2, q.offset_m.data()));
  auto cov = o.member("covariance_m2");
  if (!cov) return cov.error();
  if ((*cov)->is_null()) {
    q.covariance_m2 = Eigen::Matrix2d::Constant(std::numeric_limits<double>::infinity());
  } else {
    double c[3];
    TILAM_RETURN_IF_ERROR(o.numbers("covariance_m2", 3, c));
    q.covariance_m2 << c[0], c[1], c[1], c[2];
  }
  TILAM_RETURN_IF_ERROR(sigmaOrInfinity(doc, o, "sigma_m", q.sigma_m));
  TILAM_RETURN_IF_ERROR(sigmaOrInfinity(doc, o, "log_likelihood_margin", q.log_likelihood_margin));
  TILAM_RETURN_IF_ERROR(sigmaOrInfinity(doc, o, "exclusion_m", q.exclusion_m));
  TILAM_RETURN_IF_ERROR(o.integer("peaks", q.peaks));
  TILAM_RETURN_IF_ERROR(readSize(o, "places", q.places));
  TILAM_RETURN_IF_ERROR(readSize(o, "hypotheses", q.hypotheses));
  TILAM_RETURN_IF_ERROR(readSize(o, "hypotheses_covered", q.covered));
  TILAM_RETURN_IF_ERROR(o.number("search_s", q.search_s));
  TILAM_RETURN_IF_ERROR(o.number("t_s", rec.t_s));
  TILAM_RETURN_IF_ERROR(o.number("window_m", rec.window_m));
  TILAM_RETURN_IF_ERROR(o.numbers("position_before_W", 3, rec.position_before_W.data()));
  TILAM_RETURN_IF_ERROR(o.numbers("position_after_W", 3, rec.position_after_W.data()));
  return Status::ok();
}

}  // namespace

Result<std::optional<RunObservability>> readReportObservability(const fs::path& path) {
  auto parsed = readReportDocument(path);
  if (!parsed) return parsed.error();
  const JsonDocument& doc = *parsed;
  const ObjectReader top(doc, doc.root(), "");
  // Reports written before the section have none; that is not an error.
  if (!top.member("observability")) return std::optional<RunObservability>();
  auto section = top.object("observability");
  if (!section) return section.error();
  RunObservability out;
  auto intervals = objectArray(doc, *section, "intervals");
  if (!intervals) return intervals.error();
  for (const ObjectReader& o : *intervals) {
    IntervalObservability i;
    TILAM_RETURN_IF_ERROR(o.integer("interval", i.interval));
    TILAM_RETURN_IF_ERROR(o.number("t0_s", i.t0_s));
    TILAM_RETURN_IF_ERROR(o.number("t1_s", i.t1_s));
    TILAM_RETURN_IF_ERROR(o.integer("terrain_scan", i.terrain_scan_index));
    TILAM_RETURN_IF_ERROR(o.number("distance_m", i.distance_m));
    TILAM_RETURN_IF_ERROR(readSize(o, "constraints", i.constraints));
    double xx_xy_yy[3];
    TILAM_RETURN_IF_ERROR(o.numbers("terrain_information_xx_xy_yy", 3, xx_xy_yy));
    i.information << xx_xy_yy[0], xx_xy_yy[1], xx_xy_yy[1], xx_xy_yy[2];
    TILAM_RETURN_IF_ERROR(o.number("terrain_along_information", i.terrain_along_information));
    TILAM_RETURN_IF_ERROR(sigmaOrInfinity(doc, o, "terrain_along_sigma_m", i.terrain_along_sigma_m));
    TILAM_RETURN_IF_ERROR(o.number("odometry_drift_sigma_m", i.odometry_drift_sigma_m));
    TILAM_RETURN_IF_ERROR(o.number("ekf_position_sigma_m", i.ekf_position_sigma_m));
    TILAM_RETURN_IF_ERROR(o.number("ekf_along_sigma_m", i.ekf_along_sigma_m));
    if (o.member("along_error_m")) {
      double e = 0.0;
      TILAM_RETURN_IF_ERROR(o.number("along_error_m", e));
      i.along_error_m = e;
    }
    out.intervals.push_back(i);
  }
  auto samples = objectArray(doc, *section, "constraints");
  if (!samples) return samples.error();
  for (const ObjectReader& o : *samples) {
    ObservabilitySample s;
    TILAM_RETURN_IF_ERROR(o.number("t_s", s.t_s));
    TILAM_RETURN_IF_ERROR(o.numbers("xy_W", 2, s.xy_W.data()));
    TILAM_RETURN_IF_ERROR(o.number("yaw_rad", s.yaw_rad));
    TILAM_RETURN_IF_ERROR(o.number("along_information", s.along_information));
    TILAM_RETURN_IF_ERROR(sigmaOrInfinity(doc, o, "along_sigma_m", s.along_sigma_m));
    TILAM_RETURN_IF_ERROR(sigmaOrInfinity(doc, o, "across_sigma_m", s.across_sigma_m));
    out.samples.push_back(s);
  }
  return std::optional<RunObservability>(std::move(out));
}

Result<PipelineResult> readRunResults(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return Error(dir.string() + ": no results directory");
  PipelineResult result;
  std::size_t map_points = 0;
  std::vector<TerrainModelRecord> terrain;
  TILAM_RETURN_IF_ERROR(readReport(dir / "report.json", result, map_points, terrain));

  auto trajectory = readTum(dir / "trajectory.tum");
  if (!trajectory) return trajectory.error();
  result.trajectory = std::move(*trajectory);

  const fs::path map_path = dir / "map.pcd";
  auto map = readPointCloud(map_path);
  if (!map) return map.error();
  result.map_W = std::move(map->cloud);
  if (result.map_W.size() != map_points)
    return Error(map_path.string() + ": " + std::to_string(result.map_W.size()) +
                 " points, but report.json's map_points is " + std::to_string(map_points));
  if (!result.map_W.empty() && (!result.map_W.hasLabel() || !result.map_W.hasLine()))
    return Error(map_path.string() + ": no ground field or no line field (the map's classes and scan indices)");

  for (const TerrainModelRecord& t : terrain) {
    const fs::path path = dir / "terrain" / (formatZeroPadded(t.scan_index, 3) + ".json");
    TerrainSnapshot snapshot;
    snapshot.scan_index = t.scan_index;
    snapshot.build_s = t.build_s;
    if (t.kind == "surface") {
      auto model = readSurfaceTerrainModel(path);
      if (!model) return model.error();
      snapshot.surface = std::make_shared<const SurfaceTerrainModel>(std::move(*model));
    } else {
      auto model = readPaperTerrainModel(path);
      if (!model) return model.error();
      snapshot.paper = std::make_shared<const PaperTerrainModel>(std::move(*model));
    }
    result.terrain_models.push_back(std::move(snapshot));
  }
  return result;
}

}  // namespace tilam
