#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "lviq/viko/depth_consistency_factor.hpp"
#include "test_factor_numeric_jacobian.hpp"

namespace lviq {
namespace {

using Block = std::vector<double>;
using Vec2 = Eigen::Vector2d;

using testing::poseBlock;

// A thin, tilted plane patch as an NDT cell: 0.5 m across, 2 cm thick.
Mat3 planeInformation() {
  const Mat3 R = so3::Exp(Vec3(0.3, -0.2, 0.5));
  const Mat3 covariance = R * Eigen::Vector3d(0.25, 0.25, 0.0004).asDiagonal() * R.transpose();
  return covariance.inverse();
}

TEST(DepthConsistencyFactor, ConstantsReproduceTheMixtureAtZeroAndOneSigma) {
  // Eq. 16 fits −a1·exp(−a2/2·m) + a3 to −log(c1·exp(−m/2) + c2) at m = 0 and m = 1.
  for (const auto& [c1, c2] : {std::pair{4.5, 0.55}, std::pair{1.0, 0.1}, std::pair{10.0, 2.0}}) {
    const NdtScoreConstants k = ndtScoreConstants(c1, c2);
    const double a3 = -std::log(c2);
    EXPECT_LT(k.a1, 0.0);
    EXPECT_GT(k.a2, 0.0);
    EXPECT_NEAR(k.a1 + a3, -std::log(c1 + c2), 1e-12);
    EXPECT_NEAR(k.a1 * std::exp(-k.a2 / 2) + a3, -std::log(c1 * std::exp(-0.5) + c2), 1e-12);
  }
  EXPECT_THROW(ndtScoreConstants(0.0, 0.5), std::invalid_argument);
  EXPECT_THROW(ndtScoreConstants(1.0, -0.5), std::invalid_argument);
}

TEST(DepthConsistencyFactor, CostIsTheNdtScoreDropBoundedAndZeroAtTheMean) {
  const Vec3 mean(1.0, 2.0, 3.0);
  const Mat3 info = planeInformation();
  DepthConsistencyOptions options;
  const DepthConsistencyFactor f(Vec2(0.1, 0.0), mean, info, options);
  const NdtScoreConstants k = ndtScoreConstants(options.c1, options.c2);
  const auto score = [&](const Vec3& z) { return -k.a1 * std::exp(-0.5 * k.a2 * z.dot(info * z)); };
  EXPECT_NEAR(f.cost(mean), 0.0, 1e-15);
  const Vec3 dir = Vec3(0.2, -0.4, 0.9).normalized();
  double previous = 0.0;
  for (double t : {0.001, 0.01, 0.03, 0.1, 0.3, 1.0, 10.0}) {
    const Vec3 z = t * dir;
    const double c = f.cost(mean + z);
    EXPECT_NEAR(c, options.weight * (score(Vec3::Zero()) - score(z)), 1e-12);
    // Strictly growing until it saturates (2 cm thick cell: beyond ~0.1 m the cost is flat).
    if (t <= 0.03) {
      EXPECT_GT(c, previous);
    }
    EXPECT_GE(c, previous);
    EXPECT_LE(c, options.weight * -k.a1 + 1e-15);
    previous = c;
  }
}

TEST(DepthConsistencyFactor, ResidualNormMatchesTheCostAndJacobiansMatchNumeric) {
  std::mt19937 rng(21);
  std::normal_distribution<double> n(0.0, 1.0);
  const PoseManifold m;
  // Offsets from the mean from inside the series branch (m ≈ 0) to far outside the cell.
  for (double offset : {0.0, 1e-5, 0.005, 0.05, 0.3, 2.0}) {
    // The anchor's left camera pose T_w_cl.
    Block camera = poseBlock(Vec3(n(rng), n(rng), n(rng)), so3::Exp(Vec3(0.3 * n(rng), 0.3 * n(rng), n(rng))));
    const Vec2 u(0.1 * n(rng), 0.1 * n(rng));
    Block inverse_depth = {1.0 / (3.0 + n(rng) * 0.3)};
    const PoseBlock T(camera.data());
    const Vec3 p_w = T.R * u.homogeneous() / inverse_depth[0] + T.p;
    const Vec3 mean = p_w - offset * Vec3(n(rng), n(rng), n(rng)).normalized();
    const DepthConsistencyFactor f(u, mean, planeInformation());
    const Eigen::VectorXd r = testing::evaluateResidual(f, {camera, inverse_depth});
    EXPECT_NEAR(r.squaredNorm(), f.cost(p_w), 1e-12) << "offset " << offset;
    testing::expectJacobiansMatchNumeric(f, {camera, inverse_depth}, {&m, nullptr}, 1e-6, 1e-7);
  }
}

TEST(DepthConsistencyFactor, PullsTheDepthOntoTheCell) {
  const Mat3 R_wc = so3::Exp(Vec3(0.0, 0.0, 0.4)) * (Mat3() << 0, 0, 1, -1, 0, 0, 0, -1, 0).finished();
  const Block camera = poseBlock(Vec3(0.5, -0.2, 0.1), R_wc);
  const Vec2 u(0.05, -0.02);
  const PoseBlock T(camera.data());
  const double true_depth = 5.0;
  const Vec3 mean = T.R * u.homogeneous() * true_depth + T.p;
  Block inverse_depth = {1.0 / 4.8};
  ceres::Problem problem;
  DepthConsistencyOptions options;
  options.weight = 1.0;
  problem.AddResidualBlock(new DepthConsistencyFactor(u, mean, planeInformation(), options), nullptr,
                           const_cast<double*>(camera.data()), inverse_depth.data());
  problem.SetParameterBlockConstant(camera.data());
  ceres::Solver::Options solver;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  EXPECT_NEAR(1.0 / inverse_depth[0], true_depth, 1e-4) << summary.BriefReport();
}

TEST(DepthConsistencyFactor, RejectsBadCells) {
  EXPECT_THROW(DepthConsistencyFactor(Vec2::Zero(), Vec3::Zero(), -Mat3::Identity()), std::invalid_argument);
  DepthConsistencyOptions options;
  options.weight = -1.0;
  EXPECT_THROW(DepthConsistencyFactor(Vec2::Zero(), Vec3::Zero(), Mat3::Identity(), options), std::invalid_argument);
}

}  // namespace
}  // namespace lviq
