#pragma once
// PCL 1.13's registration, run as a peer in `tilam bench registration`. PCL stays inside pcl_peers.cpp.

#include <string>

#include <Eigen/Geometry>

#include "tilam/core/point_cloud.h"
#include "tilam/core/result.h"

namespace tilam::cli::bench {

/// Which PCL method.
enum class PclMethod { Icp, Gicp };

/// The settings a PCL run gets; chosen to match ours where PCL has the same knob.
struct PclRunSettings {
  PclMethod method = PclMethod::Gicp;
  double voxel_size_m = 0.0;  ///< 0: full resolution; else pcl::VoxelGrid before registration (timed)
  double max_correspondence_m = 1.0;
  int max_iterations = 64;
};

/// What one PCL run gave.
struct PclRunResult {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  bool converged = false;
  double seconds = 0.0;  ///< wall time from full-resolution clouds to the transform (voxel grid included)
  std::size_t num_source_points = 0, num_target_points = 0;  ///< after the voxel grid
  double rotation_defect = 0.0;  ///< max |singular value - 1| of PCL's rotation before it was re-orthonormalised
};

/// Runs PCL's IterativeClosestPoint or GeneralizedIterativeClosestPoint from `T_init`.
PclRunResult runPcl(const PointCloud& target, const PointCloud& source, const Eigen::Isometry3d& T_init,
                    const PclRunSettings& settings);

/// PCL's GICP as a whole tool, the peer of `tilam merge` in `tilam bench startup`: reads two PCD files with
/// pcl::io::loadPCDFile, registers `source_pcd` to `target_pcd` at full resolution from the identity and
/// writes T_target_source (4x4 text) to `out`. Returns an Error naming the file that could not be read.
Status pclMergeFiles(const std::string& target_pcd, const std::string& source_pcd, const std::string& out,
                     const PclRunSettings& settings);

/// "pcl-icp" / "pcl-gicp".
std::string toString(PclMethod method);

}  // namespace tilam::cli::bench
