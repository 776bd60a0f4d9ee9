#include <gtest/gtest.h>

#include <random>

#include "lviq/viko/stereo_reprojection_factor.hpp"
#include "test_factor_numeric_jacobian.hpp"

namespace lviq {
namespace {

using Block = std::vector<double>;

using testing::poseBlock;

// A stereo rig like EuRoC's (camera z forward, body x forward) and two body poses that both
// see one world point with both cameras.
struct Scene {
  Block pose_i, pose_j, ext_l, ext_r, inverse_depth;
  Vec2 anchor, left_j, right_j, right_i;
  Eigen::Isometry3d T_wi, T_wj, T_bl, T_br;
};

Eigen::Isometry3d isometry(const Vec3& p, const Mat3& R) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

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
  s.pose_i = poseBlock(s.T_wi.translation(), s.T_wi.linear());
  s.pose_j = poseBlock(s.T_wj.translation(), s.T_wj.linear());
  s.ext_l = poseBlock(s.T_bl.translation(), s.T_bl.linear());
  s.ext_r = poseBlock(s.T_br.translation(), s.T_br.linear());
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
  EXPECT_LT(testing::evaluateResidual(f, {s.pose_i, s.pose_j, s.ext_l, s.ext_r, s.inverse_depth}).norm(), 1e-9);
  // One pixel of error in the left observation is 1/1.5 sigma.
  const StereoReprojectionFactor shifted(s.anchor, s.left_j + Vec2(1.0 / 458.0, 0.0), s.right_j, kInfo, kInfo);
  const Eigen::VectorXd r =
      testing::evaluateResidual(shifted, {s.pose_i, s.pose_j, s.ext_l, s.ext_r, s.inverse_depth});
  EXPECT_NEAR(r[0], 1.0 / 1.5, 1e-9);
  EXPECT_LT(r.tail<3>().norm(), 1e-9);
}

TEST(StereoReprojectionFactor, JacobiansMatchNumericDifferentiation) {
  std::mt19937 rng(12);
  const PoseManifold m;
  for (int trial = 0; trial < 5; ++trial) {
    Scene s = makeScene(rng);
    const StereoReprojectionFactor f(s.anchor, s.left_j, s.right_j, kInfo, kInfo);
    perturb(rng, {&s.pose_i, &s.pose_j, &s.ext_l, &s.ext_r}, s.inverse_depth);
    testing::expectJacobiansMatchNumeric(f, {s.pose_i, s.pose_j, s.ext_l, s.ext_r, s.inverse_depth},
                                         {&m, &m, &m, &m, nullptr});
  }
}

TEST(MonoReprojectionFactor, JacobiansMatchNumericDifferentiation) {
  std::mt19937 rng(13);
  const PoseManifold m;
  for (int trial = 0; trial < 5; ++trial) {
    Scene s = makeScene(rng);
    const MonoReprojectionFactor f(s.anchor, s.left_j, kInfo);
    EXPECT_LT(testing::evaluateResidual(f, {s.pose_i, s.pose_j, s.ext_l, s.inverse_depth}).norm(), 1e-9);
    perturb(rng, {&s.pose_i, &s.pose_j, &s.ext_l}, s.inverse_depth);
    testing::expectJacobiansMatchNumeric(f, {s.pose_i, s.pose_j, s.ext_l, s.inverse_depth}, {&m, &m, &m, nullptr});
  }
}

TEST(AnchorStereoFactor, JacobiansMatchNumericDifferentiation) {
  std::mt19937 rng(14);
  const PoseManifold m;
  for (int trial = 0; trial < 5; ++trial) {
    Scene s = makeScene(rng);
    const AnchorStereoFactor f(s.anchor, s.right_i, kInfo);
    EXPECT_LT(testing::evaluateResidual(f, {s.ext_l, s.ext_r, s.inverse_depth}).norm(), 1e-9);
    perturb(rng, {&s.ext_l, &s.ext_r}, s.inverse_depth);
    testing::expectJacobiansMatchNumeric(f, {s.ext_l, s.ext_r, s.inverse_depth}, {&m, &m, nullptr});
  }
}

// The rig's right camera T_b_cl·T_cl_cr as a pose block.
Block rigRight(const Block& ext_l, const Pose& T_cl_cr) {
  const PoseBlock l(ext_l.data());
  return poseBlock(l.R * T_cl_cr.t + l.p, l.R * T_cl_cr.R);
}

Pose stereoCalibration(const Scene& s) {
  const Eigen::Isometry3d T = s.T_bl.inverse() * s.T_br;
  return Pose(T.linear(), T.translation());
}

// Held rigid, the pair gives the residuals of the free factors with T_b_cr = T_b_cl·T_cl_cr,
// also away from the truth, and the Jacobians w.r.t. the left extrinsic carry the right
// camera's through the rig.
TEST(RigidStereoReprojectionFactor, IsTheStereoFactorWithTheRigsRightCameraAndMatchesNumericJacobians) {
  std::mt19937 rng(17);
  const PoseManifold m;
  for (int trial = 0; trial < 5; ++trial) {
    Scene s = makeScene(rng);
    const Pose T_cl_cr = stereoCalibration(s);
    const RigidStereoReprojectionFactor f(s.anchor, s.left_j, s.right_j, kInfo, kInfo, T_cl_cr);
    EXPECT_LT(testing::evaluateResidual(f, {s.pose_i, s.pose_j, s.ext_l, s.inverse_depth}).norm(), 1e-9);
    perturb(rng, {&s.pose_i, &s.pose_j, &s.ext_l}, s.inverse_depth);
    const StereoReprojectionFactor free(s.anchor, s.left_j, s.right_j, kInfo, kInfo);
    const Eigen::VectorXd r = testing::evaluateResidual(f, {s.pose_i, s.pose_j, s.ext_l, s.inverse_depth});
    EXPECT_GT(r.norm(), 1.0);
    EXPECT_LT((r - testing::evaluateResidual(
                       free, {s.pose_i, s.pose_j, s.ext_l, rigRight(s.ext_l, T_cl_cr), s.inverse_depth}))
                  .norm(),
              1e-9);
    testing::expectJacobiansMatchNumeric(f, {s.pose_i, s.pose_j, s.ext_l, s.inverse_depth}, {&m, &m, &m, nullptr});
  }
}

TEST(RigidAnchorStereoFactor, IsTheAnchorFactorWithTheRigsRightCameraAndMatchesNumericJacobians) {
  std::mt19937 rng(18);
  for (int trial = 0; trial < 5; ++trial) {
    Scene s = makeScene(rng);
    const Pose T_cl_cr = stereoCalibration(s);
    const RigidAnchorStereoFactor f(s.anchor, s.right_i, kInfo, T_cl_cr);
    EXPECT_LT(testing::evaluateResidual(f, {s.inverse_depth}).norm(), 1e-9);
    s.inverse_depth[0] *= 1.1;
    const AnchorStereoFactor free(s.anchor, s.right_i, kInfo);
    const Eigen::VectorXd r = testing::evaluateResidual(f, {s.inverse_depth});
    EXPECT_GT(r.norm(), 0.1);
    EXPECT_LT((r - testing::evaluateResidual(free, {s.ext_l, rigRight(s.ext_l, T_cl_cr), s.inverse_depth})).norm(),
              1e-9);
    testing::expectJacobiansMatchNumeric(f, {s.inverse_depth}, {nullptr});
  }
}

TEST(RigidRightExtrinsicJacobian, MatchesNumericDifferentiationOfTheRig) {
  std::mt19937 rng(19);
  const PoseManifold m;
  const Scene s = makeScene(rng);
  const Pose T_cl_cr = stereoCalibration(s);
  const Mat6 J = rigidRightExtrinsicJacobian(s.T_bl.linear(), T_cl_cr);
  const Block right = rigRight(s.ext_l, T_cl_cr);
  const double h = 1e-6;
  for (int c = 0; c < 6; ++c) {
    Vec6 d = Vec6::Zero();
    Block plus(7), minus(7);
    d[c] = h;
    m.Plus(s.ext_l.data(), d.data(), plus.data());
    d[c] = -h;
    m.Plus(s.ext_l.data(), d.data(), minus.data());
    Vec6 up, down;
    m.Minus(rigRight(plus, T_cl_cr).data(), right.data(), up.data());
    m.Minus(rigRight(minus, T_cl_cr).data(), right.data(), down.data());
    EXPECT_LT(((up - down) / (2 * h) - J.col(c)).norm(), 1e-7) << "column " << c;
  }
}

// Behind the camera the factor contributes nothing (zero residual and Jacobians) rather than
// failing the evaluation, which would make the solver reject every step near that state.
TEST(StereoReprojectionFactor, PointBehindTheCameraContributesNothing) {
  std::mt19937 rng(15);
  Scene s = makeScene(rng);
  const StereoReprojectionFactor f(s.anchor, s.left_j, s.right_j, kInfo, kInfo);
  Block negative = {-s.inverse_depth[0]};
  std::vector<const double*> params = {s.pose_i.data(), s.pose_j.data(), s.ext_l.data(), s.ext_r.data(),
                                       negative.data()};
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
  for (Block* b : {&s.pose_i, &s.pose_j, &s.ext_l, &s.ext_r}) {
    problem.AddParameterBlock(b->data(), 7, new PoseManifold);
    problem.SetParameterBlockConstant(b->data());
  }
  VisualFactorOptions options;
  options.left_focal = options.right_focal = Vec2(458.0, 457.0);
  const ceres::ResidualBlockId anchor = addVisualObservation(problem, s.anchor, {s.anchor, s.right_i}, true,
                                                             s.pose_i.data(), nullptr, s.ext_l.data(), s.ext_r.data(),
                                                             s.inverse_depth.data(), options);
  const ceres::ResidualBlockId stereo = addVisualObservation(problem, s.anchor, {s.left_j, s.right_j}, false,
                                                             s.pose_i.data(), s.pose_j.data(), s.ext_l.data(),
                                                             s.ext_r.data(), s.inverse_depth.data(), options);
  const ceres::ResidualBlockId mono = addVisualObservation(problem, s.anchor, {s.left_j, std::nullopt}, false,
                                                           s.pose_i.data(), s.pose_j.data(), s.ext_l.data(),
                                                           s.ext_r.data(), s.inverse_depth.data(), options);
  EXPECT_EQ(addVisualObservation(problem, s.anchor, {s.anchor, std::nullopt}, true, s.pose_i.data(), nullptr,
                                 s.ext_l.data(), s.ext_r.data(), s.inverse_depth.data(), options),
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
