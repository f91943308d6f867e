#include "bench_peers/pcl_peers.h"

#include <pcl/filters/voxel_grid.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>

#include <chrono>

#include <Eigen/SVD>

#include "tilam/io/transform_file.h"

namespace tilam::cli::bench {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

Cloud::Ptr toPcl(const PointCloud& cloud) {
  auto out = std::make_shared<Cloud>();
  out->reserve(cloud.size());
  for (const Eigen::Vector3d& p : cloud.points)
    out->push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())));
  return out;
}

Cloud::Ptr voxelized(const Cloud::Ptr& cloud, double voxel_size_m) {
  if (voxel_size_m <= 0.0) return cloud;
  auto out = std::make_shared<Cloud>();
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  const auto leaf = static_cast<float>(voxel_size_m);
  grid.setLeafSize(leaf, leaf, leaf);
  grid.setInputCloud(cloud);
  grid.filter(*out);
  return out;
}

template <class Registration>
PclRunResult align(Registration& reg, const Cloud::Ptr& target, const Cloud::Ptr& source,
                   const Eigen::Isometry3d& T_init, const PclRunSettings& settings,
                   std::chrono::steady_clock::time_point start) {
  const Cloud::Ptr t = voxelized(target, settings.voxel_size_m);
  const Cloud::Ptr s = voxelized(source, settings.voxel_size_m);
  reg.setInputTarget(t);
  reg.setInputSource(s);
  reg.setMaxCorrespondenceDistance(settings.max_correspondence_m);
  reg.setMaximumIterations(settings.max_iterations);
  reg.setTransformationEpsilon(1e-8);
  Cloud aligned;
  reg.align(aligned, T_init.matrix().cast<float>());
  PclRunResult r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.converged = reg.hasConverged();
  // PCL accumulates its transform in float: after many iterations the rotation is off SO(3) by ~1e-5, enough
  // to hide a 0.2 deg error in trace-based comparisons. Report the nearest rotation (SVD) and the defect.
  const Eigen::Matrix4d M = reg.getFinalTransformation().template cast<double>();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M.topLeftCorner<3, 3>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  r.rotation_defect = (svd.singularValues() - Eigen::Vector3d::Ones()).cwiseAbs().maxCoeff();
  r.T_target_source.linear() = svd.matrixU() * svd.matrixV().transpose();
  r.T_target_source.translation() = M.topRightCorner<3, 1>();
  r.num_source_points = s->size();
  r.num_target_points = t->size();
  return r;
}

}  // namespace

PclRunResult runPcl(const PointCloud& target, const PointCloud& source, const Eigen::Isometry3d& T_init,
                    const PclRunSettings& settings) {
  // Conversion to PCL's types is not timed: a PCL user would already hold PCL clouds.
  const Cloud::Ptr t = toPcl(target), s = toPcl(source);
  const auto start = std::chrono::steady_clock::now();
  if (settings.method == PclMethod::Icp) {
    pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
    return align(icp, t, s, T_init, settings, start);
  }
  pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
  return align(gicp, t, s, T_init, settings, start);
}

Status pclMergeFiles(const std::string& target_pcd, const std::string& source_pcd, const std::string& out,
                     const PclRunSettings& settings) {
  auto target = std::make_shared<Cloud>(), source = std::make_shared<Cloud>();
  if (pcl::io::loadPCDFile(target_pcd, *target) != 0) return Error(target_pcd + ": PCL cannot read this PCD file");
  if (pcl::io::loadPCDFile(source_pcd, *source) != 0) return Error(source_pcd + ": PCL cannot read this PCD file");
  const auto start = std::chrono::steady_clock::now();
  PclRunResult r;
  if (settings.method == PclMethod::Icp) {
    pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
    r = align(icp, target, source, Eigen::Isometry3d::Identity(), settings, start);
  } else {
    pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
    r = align(gicp, target, source, Eigen::Isometry3d::Identity(), settings, start);
  }
  return writeTransformFile(out, r.T_target_source);
}

std::string toString(PclMethod method) { return method == PclMethod::Icp ? "pcl-icp" : "pcl-gicp"; }

}  // namespace tilam::cli::bench
