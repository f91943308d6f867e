// tilam info: what a session holds. Every file is read, so a damaged file anywhere is reported.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/console.h"
#include "tilam/core/format.h"
#include "tilam/io/session_store.h"

namespace tilam::cli {
namespace {

struct InfoOptions {
  std::string dir;
  bool json = false;
};

std::string present(bool has, std::string_view file, std::size_t count, std::string_view what) {
  if (!has) return std::string(file) + " absent";
  return std::string(file) + " (" + std::to_string(count) + " " + std::string(what) + ")";
}

void printText(const std::string& dir, const SessionSummary& s) {
  const SessionManifest& m = s.manifest;
  const Eigen::Vector3d t_B_L = m.robot.T_B_L.translation();
  std::cout << "session       " << dir << (m.name.empty() ? "" : "  \"" + m.name + "\"") << "\n"
            << "format        tilam-session v" << m.format_version << "\n";
  if (!m.source.generator.empty() || !m.source.scenario.empty()) {
    std::cout << "source        " << m.source.generator;
    if (!m.source.scenario.empty()) std::cout << ", scenario " << m.source.scenario << ", seed " << m.source.seed;
    std::cout << "\n";
  }
  if (m.source.conditions)
    std::cout << "conditions    relief " << formatFixed(m.source.conditions->relief, 2) << " x the scenario's hills, "
              << m.source.conditions->slip_model << " wheel slip\n";
  std::cout << "scans         " << s.num_scans << ", " << s.total_points << " points in all\n";
  for (const SessionScanSummary& scan : s.scans) {
    std::cout << "  " << std::setw(3) << std::setfill('0') << scan.index << std::setfill(' ') << "  t " << std::setw(7)
              << formatFixed(scan.t_s, 1) << " s  sweep " << formatFixed(scan.duration_s, 1) << " s  " << std::setw(7)
              << scan.num_points << " points" << (scan.has_raw ? "  raw" : "")
              << (scan.has_labels ? "  true labels" : "") << "\n";
  }
  std::cout << "duration      " << formatFixed(s.duration_s, 1) << " s (" << formatFixed(s.start_s, 1) << " to "
            << formatFixed(s.end_s, 1) << " s)\n";
  std::cout << "path length   ";
  if (s.ground_truth_path_length_m)
    std::cout << formatFixed(*s.ground_truth_path_length_m, 2) << " m driven (ground truth), ";
  std::cout << formatFixed(s.planned_path_length_m, 2) << " m planned\n"
            << "logs          " << present(m.has_imu, kImuLogFileName, s.num_imu_samples, "samples") << ", "
            << present(m.has_odometry, kOdometryLogFileName, s.num_odometry_samples, "samples") << "\n"
            << "ground truth  " << present(m.has_ground_truth, kGroundTruthFileName, s.num_ground_truth_poses, "poses")
            << ", " << present(m.has_markers, kMarkersFileName, s.num_markers, "markers") << "\n"
            << "robot         footprint " << formatFixed(m.robot.footprint_length_m, 3) << " m x "
            << formatFixed(m.robot.footprint_width_m, 3) << " m, laser at (" << formatFixed(t_B_L.x(), 3) << ", "
            << formatFixed(t_B_L.y(), 3) << ", " << formatFixed(t_B_L.z(), 3) << ") m in B\n"
            << "laser         " << m.laser.model << ", " << toString(m.laser.convention) << ", beams "
            << m.laser.beam_min_deg << ".." << m.laser.beam_max_deg << " deg step " << m.laser.beam_step_deg
            << ", turntable " << m.laser.turntable_min_deg << ".." << m.laser.turntable_max_deg << " deg step "
            << m.laser.turntable_step_deg << ", range " << m.laser.range_min_m << ".." << m.laser.range_max_m << " m\n"
            << "imu           " << m.imu.model << " at " << m.imu.rate_hz << " Hz\n"
            << "odometry      " << m.odometry.model << " at " << m.odometry.rate_hz << " Hz, slip "
            << formatFixed(100.0 * m.odometry.slip_fraction, 1) << " % (1 sigma), speed noise "
            << formatFixed(m.odometry.speed_noise_m_s, 4) << " m/s\n";
}

void printJson(const std::string& dir, const SessionSummary& s) {
  nlohmann::ordered_json j;
  j["session"] = dir;
  j["name"] = s.manifest.name;
  j["format_version"] = s.manifest.format_version;
  j["source"] = {{"generator", s.manifest.source.generator},
                 {"scenario", s.manifest.source.scenario},
                 {"seed", s.manifest.source.seed}};
  if (s.manifest.source.conditions)
    j["source"]["conditions"] = {{"relief", s.manifest.source.conditions->relief},
                                 {"slip_model", s.manifest.source.conditions->slip_model}};
  j["odometry"] = {{"model", s.manifest.odometry.model},
                   {"rate_hz", s.manifest.odometry.rate_hz},
                   {"slip_fraction", s.manifest.odometry.slip_fraction},
                   {"speed_noise_m_s", s.manifest.odometry.speed_noise_m_s}};
  j["num_scans"] = s.num_scans;
  j["total_points"] = s.total_points;
  j["scans"] = nlohmann::json::array();
  for (const SessionScanSummary& scan : s.scans) {
    j["scans"].push_back({{"index", scan.index},
                          {"time_s", scan.t_s},
                          {"duration_s", scan.duration_s},
                          {"points", scan.num_points},
                          {"raw", scan.has_raw},
                          {"true_labels", scan.has_labels}});
  }
  j["start_s"] = s.start_s;
  j["end_s"] = s.end_s;
  j["duration_s"] = s.duration_s;
  j["planned_path_length_m"] = s.planned_path_length_m;
  j["ground_truth_path_length_m"] =
      s.ground_truth_path_length_m ? nlohmann::json(*s.ground_truth_path_length_m) : nlohmann::json(nullptr);
  j["imu_samples"] = s.num_imu_samples;
  j["odometry_samples"] = s.num_odometry_samples;
  j["ground_truth_poses"] = s.num_ground_truth_poses;
  j["markers"] = s.num_markers;
  std::cout << j.dump(2) << "\n";
}

int runInfo(const InfoOptions& options) {
  Result<SessionSummary> summary = [&] {
    ProgressBar bar("read");
    return summarizeSession(options.dir, bar.callback());
  }();
  if (!summary) return fail(summary.message());
  if (options.json)
    printJson(options.dir, *summary);
  else
    printText(options.dir, *summary);
  return kExitOk;
}

}  // namespace

void addInfoCommand(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<InfoOptions>();
  CLI::App* cmd = app.add_subcommand(
      "info",
      "Describe a session: scans, points, duration, path length, which logs and ground truth it has.\n"
      "Reads every file, so a truncated or corrupt file is reported by name.");
  cmd->add_option("SESSION", options->dir, "Session directory")->required();
  cmd->add_flag("--json", options->json, "Print the summary as JSON");
  cmd->callback([options, &exit_code] { exit_code = runInfo(*options); });
}

}  // namespace tilam::cli
