#pragma once
// The cases of `tilam bench registration`: real pairs of the real test data with their reference transforms,
// and a simulated LMS200 turntable pair with an EKF-like initial guess.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "cli/registration_json.h"
#include "tilam/core/point_cloud.h"
#include "tilam/core/result.h"

namespace tilam::cli::bench {

/// One registration problem.
struct RegistrationCase {
  std::string name;         ///< e.g. "koide3", "car", "kitti-0-1", "sim-paper"
  std::string description;  ///< where the clouds and the reference come from
  PointCloud target, source;
  Eigen::Isometry3d T_init = Eigen::Isometry3d::Identity();       ///< initial guess of T_target_source
  Eigen::Isometry3d T_reference = Eigen::Isometry3d::Identity();  ///< what a correct result is
  /// Other published results for the same pair, compared for information (name, T_target_source).
  std::vector<std::pair<std::string, Eigen::Isometry3d>> other_references;
};

/// Names loadRegistrationCases accepts: koide3, car, kitti-0-1 ... kitti-4-5, sim-paper; "kitti" means all
/// five KITTI pairs.
std::vector<std::string> registrationCaseNames();

/// Loads the named cases; `data_dir` holds the real data's folders (README "Test data"). An Error names the
/// missing or bad file.
Result<std::vector<RegistrationCase>> loadRegistrationCases(const std::filesystem::path& data_dir,
                                                            const std::vector<std::string>& names);

}  // namespace tilam::cli::bench
