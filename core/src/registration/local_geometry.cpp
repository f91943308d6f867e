#include "tilam/core/registration/local_geometry.h"

#include <stdexcept>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <Eigen/Eigenvalues>

#include "parallel.h"

namespace tilam {

LocalGeometry estimateLocalGeometry(const KdTree& tree, int k, bool normals, bool covariances, double epsilon,
                                    int num_threads) {
  if (k < 3) throw std::invalid_argument("estimateLocalGeometry: k must be >= 3");
  if (!(epsilon > 0.0 && epsilon <= 1.0)) throw std::invalid_argument("estimateLocalGeometry: epsilon not in (0, 1]");
  LocalGeometry out;
  const std::size_t n = tree.size();
  if (normals) out.normals.resize(n);
  if (covariances) out.covariances.resize(n);
  if (n == 0 || (!normals && !covariances)) return out;
  const std::size_t kk = std::min(static_cast<std::size_t>(k), n);

  detail::runWithThreads(num_threads, [&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const tbb::blocked_range<std::size_t>& r) {
      std::vector<Neighbor> nn(kk);
      for (std::size_t slot = r.begin(); slot < r.end(); ++slot) {
        const std::size_t i = tree.storageOrder()[slot];
        const Eigen::Vector3d& p = tree.point(i);
        // The query is a tree point: its own leaf is the natural start of the cached search.
        KdTree::LeafId leaf = tree.leafOf(i);
        const std::size_t m = tree.knnCached(p, kk, nn.data(), leaf);
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        for (std::size_t j = 0; j < m; ++j) mean += tree.point(nn[j].index);
        mean /= static_cast<double>(m);
        Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
        for (std::size_t j = 0; j < m; ++j) {
          const Eigen::Vector3d d = tree.point(nn[j].index) - mean;
          cov.noalias() += d * d.transpose();
        }
        cov /= static_cast<double>(m);
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
        eig.computeDirect(cov);
        // Eigenvalues ascending: column 0 is the normal direction.
        const Eigen::Matrix3d& U = eig.eigenvectors();
        if (normals) {
          Eigen::Vector3d nrm = U.col(0).normalized();
          if (!nrm.allFinite()) nrm = Eigen::Vector3d::UnitZ();
          if (nrm.dot(p) > 0.0) nrm = -nrm;
          out.normals[i] = nrm;
        }
        if (covariances) {
          const Eigen::Vector3d values(epsilon, 1.0, 1.0);
          Eigen::Matrix3d C = U * values.asDiagonal() * U.transpose();
          if (!C.allFinite()) C = Eigen::Matrix3d::Identity();
          out.covariances[i] = C;
        }
      }
    });
  });
  return out;
}

}  // namespace tilam
