// The fixed-interval smoother against its oracle: on a linear-Gaussian system the Rauch-Tung-Striebel smoother
// equals the batch maximum a posteriori estimate over the whole run (the normal equations of every prior,
// transition and measurement at once), mean and covariance.
#include "tilam/core/localization/smoother.h"

#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

namespace tilam {
namespace {

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;

struct LinearRun {
  std::vector<FilterStep> steps;
  Matrix batch_information;  // N n x N n
  Vector batch_vector;       // information vector: the batch mean solves information * x = vector
};

// x_{k+1} = F_k x_k + w (Q), z_k = H x_k + v (R) for k = 1..N-1, x_0 ~ (m0, P0); a textbook Kalman filter gives
// the steps, and the same terms give the batch normal equations. States at and above `inactive_from` are held
// fixed (zero variance, no noise), as the EKF's odometry scale when it is not estimated.
LinearRun linearRun(int num_steps, int inactive_from, unsigned seed) {
  constexpr int n = kEkfStateSize;
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  const int active = inactive_from;
  EkfCovariance P0 = EkfCovariance::Zero(), Q = EkfCovariance::Zero();
  for (int i = 0; i < active; ++i) {
    P0(i, i) = 0.5 + 0.1 * i;
    Q(i, i) = 0.01 * (1 + i % 3);
  }
  Q(0, 1) = Q(1, 0) = 0.004;
  const int m = 4;  // measurement rows
  Matrix H = Matrix::Zero(m, n);
  for (int r = 0; r < m; ++r)
    for (int c = 0; c < active; ++c) H(r, c) = g(rng);
  const Matrix R = Matrix::Identity(m, m) * 0.05;

  LinearRun run;
  run.batch_information = Matrix::Zero(num_steps * n, num_steps * n);
  run.batch_vector = Vector::Zero(num_steps * n);
  EkfState x = EkfState::Zero();
  EkfCovariance P = P0;
  const EkfState m0 = x;
  // Prior on x_0 (active block).
  const Matrix P0_inv = P0.topLeftCorner(active, active).inverse();
  run.batch_information.block(0, 0, active, active) += P0_inv;
  run.batch_vector.segment(0, active) += P0_inv * m0.head(active);
  const Matrix Q_inv = Q.topLeftCorner(active, active).inverse();
  const Matrix R_inv = R.inverse();
  for (int k = 0; k < num_steps; ++k) {
    FilterStep step;
    step.t_s = 0.1 * k;
    if (k > 0) {
      EkfCovariance F = EkfCovariance::Identity();
      for (int i = 0; i < active; ++i)
        for (int j = 0; j < active; ++j) F(i, j) += 0.05 * g(rng);
      step.jacobian = F;
      x = F * x;
      P = F * P * F.transpose() + Q;
      // Batch: (x_k - F x_{k-1})^T Q^-1 (x_k - F x_{k-1}) over the active block.
      Matrix A = Matrix::Zero(active, 2 * n);  // [ -F | I ] acting on (x_{k-1}, x_k)
      A.block(0, 0, active, active) = -F.topLeftCorner(active, active);
      A.block(0, n, active, active) = Matrix::Identity(active, active);
      run.batch_information.block((k - 1) * n, (k - 1) * n, 2 * n, 2 * n) += A.transpose() * Q_inv * A;
    }
    step.predicted = x;
    step.predicted_covariance = P;
    Vector z(m);
    for (int r = 0; r < m; ++r) z[r] = g(rng);
    const Matrix S = H * P * H.transpose() + R;
    const Matrix K = P * H.transpose() * S.inverse();
    x += K * (z - H * x);
    P = (EkfCovariance::Identity() - K * H) * P;
    P = 0.5 * (P + P.transpose());
    step.filtered = x;
    step.filtered_covariance = P;
    run.steps.push_back(step);
    run.batch_information.block(k * n, k * n, n, n) += H.transpose() * R_inv * H;
    run.batch_vector.segment(k * n, n) += H.transpose() * R_inv * z;
  }
  return run;
}

// The yaw and roll states wrap in the smoother; the linear run keeps them well inside (-pi, pi].
void expectSmootherEqualsBatch(int inactive_from) {
  constexpr int n = kEkfStateSize;
  const int N = 30;
  const LinearRun run = linearRun(N, inactive_from, 17);
  // Restrict the batch system to the active states of every step.
  std::vector<int> index;
  for (int k = 0; k < N; ++k)
    for (int i = 0; i < inactive_from; ++i) index.push_back(k * n + i);
  const int size = static_cast<int>(index.size());
  Matrix A(size, size);
  Vector b(size);
  for (int r = 0; r < size; ++r) {
    b[r] = run.batch_vector[index[r]];
    for (int c = 0; c < size; ++c) A(r, c) = run.batch_information(index[r], index[c]);
  }
  const Matrix cov = A.inverse();
  const Vector mean = A.ldlt().solve(b);

  const std::vector<SmoothedStep> smoothed = smoothFixedInterval(run.steps);
  ASSERT_EQ(smoothed.size(), run.steps.size());
  for (int k = 0; k < N; ++k) {
    for (int i = 0; i < inactive_from; ++i) {
      EXPECT_NEAR(smoothed[k].state[i], mean[k * inactive_from + i], 1e-8) << "step " << k << " state " << i;
      for (int j = 0; j < inactive_from; ++j)
        EXPECT_NEAR(smoothed[k].covariance(i, j), cov(k * inactive_from + i, k * inactive_from + j), 1e-8)
            << "step " << k << " (" << i << ", " << j << ")";
    }
    for (int i = inactive_from; i < n; ++i) {
      EXPECT_EQ(smoothed[k].state[i], run.steps[k].filtered[i]);
      EXPECT_EQ(smoothed[k].covariance(i, i), 0.0);
    }
    EXPECT_EQ(smoothed[k].t_s, run.steps[k].t_s);
  }
  // The last smoothed state is the last filtered one.
  EXPECT_EQ(smoothed.back().state, run.steps.back().filtered);
}

TEST(Smoother, EqualsTheBatchEstimateOfTheWholeRun) { expectSmootherEqualsBatch(kEkfStateSize); }

TEST(Smoother, InactiveStatesKeepTheirFilteredValues) { expectSmootherEqualsBatch(kStateScale); }

TEST(Smoother, EmptyAndSingleStepRunsAreTheFilter) {
  EXPECT_TRUE(smoothFixedInterval({}).empty());
  FilterStep only;
  only.filtered[kStateX] = 1.5;
  only.filtered_covariance = EkfCovariance::Identity();
  const std::vector<SmoothedStep> one = smoothFixedInterval({only});
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].state, only.filtered);
}

}  // namespace
}  // namespace tilam
