#include <gtest/gtest.h>

#include <random>

#include "lviq/viko/stereo_reprojection_factor.hpp"
#include "test_factor_numeric_jacobian.hpp"

namespace lviq {
namespace {

using Block = std::vector<double>;

using testing::poseBlock;

// A stereo rig like EuRoC's (camera z forward, body x forward) and two body poses that both
// see one world point with both cameras. The factors' blocks are the left cameras' poses
// T_w_cl = T_w_b·T_b_cl and the pair's T_cl_cr.
struct Scene {
  Block cam_i, cam_j, stereo, inverse_depth;
  Vec2 anchor, left_j, right_j, right_i;
  Eigen::Isometry3d T_wi, T_wj, T_bl, T_br;
};

Eigen::Isometry3d isometry(const Vec3& p, const Mat3& R) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

Eigen::Isometry3d isometry(const Block& pose) {
  const PoseBlock b(pose.data());
  return isometry(b.p, b.R);
}

Block poseBlockOf(const Eigen::Isometry3d& T) { return poseBlock(T.translation(), T.linear()); }

Vec2 normalizedIn(const Eigen::Isometry3d& T_w_c, const Vec3& p_w) {
  const Vec3 p = T_w_c.inverse() * p_w;
  return p.head<2>() / p.z();
}

Scene makeScene(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Scene s;
  const Mat3 R_bc = so3::Exp(Vec3(0.02, -0.01, 0.03)) * (Mat3() << 0, 0, 1, -1, 0, 0, 0, -1, 0).finished();
  s.T_bl = isometry(Vec3(0.05, 0.02, -0.01), R_bc);
  s.T_br = isometry(s.T_bl * Vec3(0.11, 0.001, -0.002), R_bc * so3::Exp(Vec3(0.003, 0.004, -0.002)));
  s.T_wi = isometry(Vec3(n(rng), n(rng), n(rng)), so3::Exp(Vec3(0.2 * n(rng), 0.2 * n(rng), n(rng))));
  s.T_wj = s.T_wi * isometry(Vec3(0.3 + 0.1 * n(rng), 0.1 * n(rng), 0.05 * n(rng)),
                             so3::Exp(Vec3(0.05 * n(rng), 0.05 * n(rng), 0.1 * n(rng))));
  // A point about 4 m ahead of the anchor's left camera.
  const Eigen::Isometry3d T_wl_i = s.T_wi * s.T_bl;
  const Vec3 p_cl(0.3 * n(rng), 0.2 * n(rng), 4.0 + 0.5 * n(rng));
  const Vec3 p_w = T_wl_i * p_cl;
  s.anchor = p_cl.head<2>() / p_cl.z();
  s.inverse_depth = {1.0 / p_cl.z()};
  s.left_j = normalizedIn(s.T_wj * s.T_bl, p_w);
  s.right_j = normalizedIn(s.T_wj * s.T_br, p_w);
  s.right_i = normalizedIn(s.T_wi * s.T_br, p_w);
  s.cam_i = poseBlockOf(T_wl_i);
  s.cam_j = poseBlockOf(s.T_wj * s.T_bl);
  s.stereo = poseBlockOf(s.T_bl.inverse() * s.T_br);
  return s;
}

// Moves every block away from the exact solution so the Jacobians are checked at a point
// with non-zero residuals.
void perturb(std::mt19937& rng, std::vector<Block*> poses, Block& inverse_depth) {
  std::normal_distribution<double> n(0.0, 0.02);
  const PoseManifold m;
  for (Block* b : poses) {
    const Eigen::Matrix<double, 6, 1> d = (Eigen::Matrix<double, 6, 1>() << n(rng), n(rng), n(rng), n(rng), n(rng), n(rng)).finished();
    Block out(7);
    m.Plus(b->data(), d.data(), out.data());
    *b = out;
  }
  inverse_depth[0] *= 1.1;
}

const Eigen::Matrix2d kInfo = reprojectionSqrtInformation(Vec2(458.0, 457.0), 1.5);

TEST(StereoReprojectionFactor, ZeroAtTheTruthAndPixelsElsewhere) {
  std::mt19937 rng(11);
  Scene s = makeScene(rng);
  const StereoReprojectionFactor f(s.anchor, s.left_j, s.right_j, kInfo, kInfo);
  EXPECT_LT(testing::evaluateResidual(f, {s.cam_i, s.cam_j, s.stereo, s.inverse_depth}).norm(), 1e-9);
  // One pixel of error in the left observation is 1/1.5 sigma.
  const StereoReprojectionFactor shifted(s.anchor, s.left_j + Vec2(1.0 / 458.0, 0.0), s.right_j, kInfo, kInfo);
  const Eigen::VectorXd r = testing::evaluateResidual(shifted, {s.cam_i, s.cam_j, s.stereo, s.inverse_depth});
  EXPECT_NEAR(r[0], 1.0 / 1.5, 1e-9);
  EXPECT_LT(r.tail<3>().norm(), 1e-9);
}

// Away from the truth the residuals are eq. 14's, written on body poses and both extrinsics:
// P_c,j = R_bcᵀ (R_jᵀ (R_i (R_bl P_cl,i + t_bl) + p_i − p_j) − t_bc), for the cameras that the
// blocks give (T_w_b = T_w_cl·T_b_cl⁻¹, T_b_cr = T_b_cl·T_cl_cr).
TEST(StereoReprojectionFactor, IsEq14OnTheBodyPosesAndBothExtrinsics) {
  std::mt19937 rng(21);
  for (int trial = 0; trial < 5; ++trial) {
    Scene s = makeScene(rng);
    perturb(rng, {&s.cam_i, &s.cam_j, &s.stereo}, s.inverse_depth);
    const Eigen::Isometry3d T_wi = isometry(s.cam_i) * s.T_bl.inverse(), T_wj = isometry(s.cam_j) * s.T_bl.inverse();
    const Eigen::Isometry3d T_br = s.T_bl * isometry(s.stereo);
    const Vec3 p_b = s.T_bl * (s.anchor.homogeneous() / s.inverse_depth[0]);
    const Vec3 p_bj = T_wj.inverse() * (T_wi * p_b);
    const Vec3 p_l = s.T_bl.inverse() * p_bj, p_r = T_br.inverse() * p_bj;
    Eigen::Vector4d expected;
    expected << kInfo * (s.left_j - p_l.head<2>() / p_l.z()), kInfo * (s.right_j - p_r.head<2>() / p_r.z());
    const StereoReprojectionFactor f(s.anchor, s.left_j, s.right_j, kInfo, kInfo);
    const Eigen::VectorXd r = testing::evaluateResidual(f, {s.cam_i, s.cam_j, s.stereo, s.inverse_depth});
    EXPECT_GT(r.norm(), 1.0);
    EXPECT_LT((r - expected).norm(), 1e-9 * r.norm());
    const AnchorStereoFactor a(s.anchor, s.right_i, kInfo);
    const Vec3 p_ri = T_br.inverse() * p_b;
    EXPECT_LT((testing::evaluateResidual(a, {s.stereo, s.inverse_depth}) -
               kInfo * (s.right_i - p_ri.head<2>() / p_ri.z()))
                  .norm(),
              1e-9);
  }
}

TEST(StereoReprojectionFactor, JacobiansMatchNumericDifferentiation) {
  std::mt19937 rng(12);
  const PoseManifold m;
  for (int trial = 0; trial < 5; ++trial) {
    Scene s = makeScene(rng);
    const StereoReprojectionFactor f(s.anchor, s.left_j, s.right_j, kInfo, kInfo);
    perturb(rng, {&s.cam_i, &s.cam_j, &s.stereo}, s.inverse_depth);
    testing::expectJacobiansMatchNumeric(f, {s.cam_i, s.cam_j, s.stereo, s.inverse_depth}, {&m, &m, &m, nullptr});
  }
}

TEST(MonoReprojectionFactor, JacobiansMatchNumericDifferentiation) {
  std::mt19937 rng(13);
  const PoseManifold m;
  for (int trial = 0; trial < 5; ++trial) {
    Scene s = makeScene(rng);
    const MonoReprojectionFactor f(s.anchor, s.left_j, kInfo);
    EXPECT_LT(testing::evaluateResidual(f, {s.cam_i, s.cam_j, s.inverse_depth}).norm(), 1e-9);
    perturb(rng, {&s.cam_i, &s.cam_j}, s.inverse_depth);
    testing::expectJacobiansMatchNumeric(f, {s.cam_i, s.cam_j, s.inverse_depth}, {&m, &m, nullptr});
  }
}

TEST(AnchorStereoFactor, JacobiansMatchNumericDifferentiation) {
  std::mt19937 rng(14);
  const PoseManifold m;
  for (int trial = 0; trial < 5; ++trial) {
    Scene s = makeScene(rng);
    const AnchorStereoFactor f(s.anchor, s.right_i, kInfo);
    EXPECT_LT(testing::evaluateResidual(f, {s.stereo, s.inverse_depth}).norm(), 1e-9);
    perturb(rng, {&s.stereo}, s.inverse_depth);
    testing::expectJacobiansMatchNumeric(f, {s.stereo, s.inverse_depth}, {&m, nullptr});
  }
}

// Behind the camera the factor contributes nothing (zero residual and Jacobians) rather than
// failing the evaluation, which would make the solver reject every step near that state.
TEST(StereoReprojectionFactor, PointBehindTheCameraContributesNothing) {
  std::mt19937 rng(15);
  Scene s = makeScene(rng);
  const StereoReprojectionFactor f(s.anchor, s.left_j, s.right_j, kInfo, kInfo);
  Block negative = {-s.inverse_depth[0]};
  std::vector<const double*> params = {s.cam_i.data(), s.cam_j.data(), s.stereo.data(), negative.data()};
  double r[4] = {1, 1, 1, 1};
  std::vector<std::vector<double>> J;
  std::vector<double*> J_ptr;
  for (int32_t size : f.parameter_block_sizes()) {
    J.emplace_back(4 * size, 1.0);
    J_ptr.push_back(J.back().data());
  }
  ASSERT_TRUE(f.Evaluate(params.data(), r, J_ptr.data()));
  for (double x : r) EXPECT_EQ(x, 0.0);
  for (const auto& block : J) {
    for (double x : block) EXPECT_EQ(x, 0.0);
  }
}

TEST(VisualObservation, AddsTheFittingFactorWithHuberLossAndRecoversDepth) {
  std::mt19937 rng(16);
  Scene s = makeScene(rng);
  const double truth = s.inverse_depth[0];
  ceres::Problem problem;
  for (Block* b : {&s.cam_i, &s.cam_j, &s.stereo}) {
    problem.AddParameterBlock(b->data(), 7, new PoseManifold);
    problem.SetParameterBlockConstant(b->data());
  }
  VisualFactorOptions options;
  options.left_focal = options.right_focal = Vec2(458.0, 457.0);
  const ceres::ResidualBlockId anchor = addVisualObservation(problem, s.anchor, {s.anchor, s.right_i}, true,
                                                             s.cam_i.data(), nullptr, s.stereo.data(),
                                                             s.inverse_depth.data(), options);
  const ceres::ResidualBlockId stereo = addVisualObservation(problem, s.anchor, {s.left_j, s.right_j}, false,
                                                             s.cam_i.data(), s.cam_j.data(), s.stereo.data(),
                                                             s.inverse_depth.data(), options);
  const ceres::ResidualBlockId mono = addVisualObservation(problem, s.anchor, {s.left_j, std::nullopt}, false,
                                                           s.cam_i.data(), s.cam_j.data(), s.stereo.data(),
                                                           s.inverse_depth.data(), options);
  EXPECT_EQ(addVisualObservation(problem, s.anchor, {s.anchor, std::nullopt}, true, s.cam_i.data(), nullptr,
                                 s.stereo.data(), s.inverse_depth.data(), options),
            nullptr);
  ASSERT_NE(anchor, nullptr);
  EXPECT_EQ(problem.GetCostFunctionForResidualBlock(stereo)->num_residuals(), 4);
  EXPECT_EQ(problem.GetCostFunctionForResidualBlock(mono)->num_residuals(), 2);
  for (ceres::ResidualBlockId id : {anchor, stereo, mono}) {
    EXPECT_NE(dynamic_cast<const ceres::HuberLoss*>(problem.GetLossFunctionForResidualBlock(id)), nullptr);
  }
  s.inverse_depth[0] = 0.6 * truth;
  ceres::Solver::Options solver;
  solver.max_num_iterations = 20;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  EXPECT_NEAR(s.inverse_depth[0], truth, 1e-6 * truth) << summary.BriefReport();
}

}  // namespace
}  // namespace lviq
