#pragma once
// Per-point local surface geometry from the k nearest neighbours: normals (point-to-plane ICP) and regularised
// covariances (GICP).

#include <vector>

#include <Eigen/Core>

#include "tilam/core/registration/kdtree.h"

namespace tilam {

/// Default GICP regularisation: the covariance of a point on a plane, eigenvalues (1, 1, epsilon) in the
/// directions of the local principal axes (Segal, Haehnel, Thrun, "Generalized-ICP", RSS 2009, sec. III-B).
constexpr double kDefaultPlaneEpsilon = 1e-3;

/// Normals and/or covariances, indexed like the points the tree was built from. Either vector may be empty
/// when it was not asked for.
struct LocalGeometry {
  std::vector<Eigen::Vector3d> normals;      ///< unit; oriented towards the frame origin (the sensor)
  std::vector<Eigen::Matrix3d> covariances;  ///< R diag(1, 1, epsilon) R^T, unitless (see above)
};

/// Estimates, for every point of `tree`, the sample covariance of its k nearest neighbours (the point itself
/// included; all points when the tree has fewer than k) and from its eigen decomposition the normal (the
/// eigenvector of the smallest eigenvalue) and the plane-regularised covariance. A neighbourhood with no extent
/// (all points identical) gives an arbitrary but valid frame. Parallel over points on the calling TBB arena
/// (num_threads = 0) or on num_threads threads; the result does not depend on the thread count.
/// Throws std::invalid_argument when k < 3 or epsilon is not in (0, 1].
LocalGeometry estimateLocalGeometry(const KdTree& tree, int k, bool normals, bool covariances,
                                    double epsilon = kDefaultPlaneEpsilon, int num_threads = 0);

}  // namespace tilam
