// The range-bearing noise model and its propagation to the world with an uncertain pose.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <random>

#include "lviq/lidar/point_noise.hpp"

namespace lviq {
namespace {

TEST(LidarPointNoise, RangeAlongTheBeamBearingAcrossIt) {
  const LidarNoise noise{0.03, 0.002};
  const Vec3 p(6.0, -8.0, 0.0);  // 10 m away
  const Mat3 cov = rangeBearingCovariance(p, noise);
  const Vec3 d = p.normalized();
  EXPECT_NEAR(d.dot(cov * d), 0.03 * 0.03, 1e-15);
  const Vec3 across = d.cross(Vec3::UnitZ()).normalized();
  EXPECT_NEAR(across.dot(cov * across), 0.02 * 0.02, 1e-15);
  EXPECT_NEAR(Vec3::UnitZ().dot(cov * Vec3::UnitZ()), 0.02 * 0.02, 1e-15);
  EXPECT_LT((cov - cov.transpose()).norm(), 1e-18);
  // At the sensor origin the bearing has no meaning: a finite, isotropic fallback.
  EXPECT_TRUE(rangeBearingCovariance(Vec3::Zero(), noise).isApprox(0.03 * 0.03 * Mat3::Identity()));
}

TEST(LidarPointNoise, WorldCovarianceMatchesMonteCarloOfPoseAndPointNoise) {
  std::mt19937 rng(6);
  std::normal_distribution<double> g(0.0, 1.0);
  const Mat3 R = so3::Exp(Vec3(0.3, -0.5, 1.1));
  const Vec3 t(1.0, 2.0, 0.5), p(8.0, 3.0, -1.0);
  const Mat3 cov_p = rangeBearingCovariance(p, {0.02, 0.003});
  const Mat3 cov_rot = Vec3(1e-4, 4e-4, 9e-4).asDiagonal();
  const Mat3 cov_pos = Vec3(1e-4, 1e-4, 4e-4).asDiagonal();
  const Mat3 predicted = worldPointCovariance(R, p, cov_p, cov_rot, cov_pos);
  const Mat3 Lp = cov_p.llt().matrixL(), Lr = cov_rot.llt().matrixL(), Lt = cov_pos.llt().matrixL();
  const int n = 40000;
  Vec3 mean = Vec3::Zero();
  std::vector<Vec3> samples;
  for (int i = 0; i < n; ++i) {
    const Vec3 zp(g(rng), g(rng), g(rng)), zr(g(rng), g(rng), g(rng)), zt(g(rng), g(rng), g(rng));
    samples.push_back(R * so3::Exp(Lr * zr) * (p + Lp * zp) + t + Lt * zt);
    mean += samples.back() / n;
  }
  Mat3 mc = Mat3::Zero();
  for (const Vec3& s : samples) mc += (s - mean) * (s - mean).transpose() / (n - 1);
  EXPECT_LT((mc - predicted).norm() / predicted.norm(), 0.05) << "predicted\n" << predicted << "\nMC\n" << mc;
  // Without pose noise it is the rotated sensor covariance.
  EXPECT_TRUE(worldPointCovariance(R, p, cov_p).isApprox(R * cov_p * R.transpose()));
  // Its pose part alone, as the LIKO update takes it apart.
  const Mat3 pose_part = poseUncertaintyCovariance(R, p, cov_rot, cov_pos);
  EXPECT_LT((R * cov_p * R.transpose() + pose_part - predicted).norm(), 1e-12 * predicted.norm());
  EXPECT_GT(pose_part.trace(), cov_pos.trace());
  EXPECT_EQ(poseUncertaintyCovariance(R, p, Mat3::Zero(), Mat3::Zero()), Mat3::Zero());
}

}  // namespace
}  // namespace lviq
