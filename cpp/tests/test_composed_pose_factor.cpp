// ComposedPoseFactor: a factor written on body poses and T_b_cr evaluated on the window's
// blocks T_w_cl, T_b_cl, T_cl_cr (composed_pose_factor.hpp); the composition Jacobians against
// central differences on PoseManifold, the factor's values against the inner factor at the
// composed poses, its Jacobians against numeric differentiation.
#include <gtest/gtest.h>

#include <random>

#include "lviq/viko/composed_pose_factor.hpp"
#include "lviq/viko/marginalization.hpp"
#include "test_factor_numeric_jacobian.hpp"

namespace lviq {
namespace {

using Block = std::vector<double>;

Pose randomPose(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Pose(so3::Exp(Vec3(n(rng), n(rng), n(rng))), Vec3(n(rng), n(rng), n(rng)));
}

Block stored(const Pose& T) { return testing::poseBlock(T.t, T.R); }

// Central differences of f on the tangent of its argument, through PoseManifold's Plus and Minus.
template <typename F>
Mat6 numericPoseJacobian(const F& f, const Pose& x) {
  const PoseManifold m;
  const Block x0 = stored(x), y0 = stored(f(x));
  const double h = 1e-6;
  Mat6 J;
  for (int c = 0; c < 6; ++c) {
    Vec6 d = Vec6::Zero();
    Block plus(7), minus(7);
    d[c] = h;
    m.Plus(x0.data(), d.data(), plus.data());
    d[c] = -h;
    m.Plus(x0.data(), d.data(), minus.data());
    Vec6 up, down;
    m.Minus(stored(f(readPose(plus.data()))).data(), y0.data(), up.data());
    m.Minus(stored(f(readPose(minus.data()))).data(), y0.data(), down.data());
    J.col(c) = (up - down) / (2 * h);
  }
  return J;
}

TEST(PoseComposition, JacobiansMatchNumericDifferentiation) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 5; ++trial) {
    const Pose A = randomPose(rng), B = randomPose(rng);
    EXPECT_LT((composeJacobianLeft(A, B) - numericPoseJacobian([&](const Pose& x) { return x * B; }, A)).norm(), 1e-7);
    EXPECT_LT((composeJacobianRight(A) - numericPoseJacobian([&](const Pose& x) { return A * x; }, B)).norm(), 1e-7);
    EXPECT_LT((inverseJacobian(B) - numericPoseJacobian([](const Pose& x) { return x.inverse(); }, B)).norm(), 1e-7);
    const CompositionJacobians D = compositionJacobians(A, B, true);  // A·B⁻¹
    EXPECT_LT((D.a - numericPoseJacobian([&](const Pose& x) { return x * B.inverse(); }, A)).norm(), 1e-7);
    EXPECT_LT((D.b - numericPoseJacobian([&](const Pose& x) { return A * x.inverse(); }, B)).norm(), 1e-7);
  }
}

// The filter's prior as VIKO builds it: a Gaussian on (T_w_b, speed-bias, T_b_cl, T_b_cr), on
// the window's (T_w_cl, T_b_cl, speed-bias, T_cl_cr) with T_w_b = T_w_cl·T_b_cl⁻¹ and
// T_b_cr = T_b_cl·T_cl_cr; T_b_cl enters directly and through both compositions.
TEST(ComposedPoseFactor, IsTheFactorAtTheComposedPosesWithMatchingJacobians) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  auto manifold = std::make_shared<PoseManifold>();
  const PoseManifold m;
  for (int trial = 0; trial < 3; ++trial) {
    const Pose T_w_cl = randomPose(rng), T_b_cl = randomPose(rng), T_cl_cr = randomPose(rng);
    Block cam = stored(T_w_cl), ext_l = stored(T_b_cl), stereo = stored(T_cl_cr), sb(9);
    for (double& x : sb) x = n(rng);
    // The prior's linearisation point: the composed values, moved, so the residual is not zero.
    Block body = stored(T_w_cl * T_b_cl.inverse() * Pose(so3::Exp(Vec3(0.1, -0.2, 0.05)), Vec3(0.3, 0.1, -0.2)));
    Block right = stored(T_b_cl * T_cl_cr * Pose(so3::Exp(Vec3(-0.05, 0.1, 0.2)), Vec3(0.02, -0.1, 0.05)));
    Block ext_l0 = stored(T_b_cl * Pose(so3::Exp(Vec3(0.02, 0.01, -0.03)), Vec3(0.01, 0.0, 0.02)));
    Block sb0 = sb;
    sb0[4] += 0.3;
    Eigen::MatrixXd A = Eigen::MatrixXd::NullaryExpr(27, 27, [&]() { return n(rng); });
    const auto prior = gaussianPrior({{body.data(), 7, 0, 0, manifold, {}},
                                      {sb0.data(), 9, 0, 0, nullptr, {}},
                                      {ext_l0.data(), 7, 0, 0, manifold, {}},
                                      {right.data(), 7, 0, 0, manifold, {}}},
                                     A.transpose() * A + Eigen::MatrixXd::Identity(27, 27));
    auto inner = std::make_shared<MarginalizationFactor>(prior);
    const ComposedFactor f = composePoseBlocks(
        inner, {ComposedPose{cam.data(), ext_l.data(), true}, sb.data(), ext_l.data(),
                ComposedPose{ext_l.data(), stereo.data(), false}});
    ASSERT_EQ(f.stored, (std::vector<double*>{cam.data(), ext_l.data(), sb.data(), stereo.data()}));
    const Block body_now = stored(T_w_cl * T_b_cl.inverse()), right_now = stored(T_b_cl * T_cl_cr);
    const Eigen::VectorXd expected = testing::evaluateResidual(*inner, {body_now, sb, ext_l, right_now});
    const Eigen::VectorXd r = testing::evaluateResidual(*f.cost, {cam, ext_l, sb, stereo});
    EXPECT_GT(r.norm(), 0.1);
    EXPECT_LT((r - expected).norm(), 1e-9 * r.norm());
    testing::expectJacobiansMatchNumeric(*f.cost, {cam, ext_l, sb, stereo}, {&m, &m, nullptr, &m}, 1e-6);
  }
}

TEST(ComposedPoseFactor, RejectsBlocksThatDoNotFit) {
  Block pose = stored(Pose()), other = stored(Pose()), vec(3, 0.0);
  auto manifold = std::make_shared<PoseManifold>();
  auto inner = std::make_shared<MarginalizationFactor>(
      gaussianPrior({{pose.data(), 7, 0, 0, manifold, {}}, {vec.data(), 3, 0, 0, nullptr, {}}},
                    Eigen::MatrixXd::Identity(9, 9)));
  EXPECT_THROW(composePoseBlocks(inner, {pose.data()}), std::invalid_argument);  // one block short
  EXPECT_THROW(composePoseBlocks(inner, {pose.data(), ComposedPose{pose.data(), other.data(), false}}),
               std::invalid_argument);  // a vector cannot be a composed pose
  EXPECT_THROW(composePoseBlocks(inner, {pose.data(), pose.data()}), std::invalid_argument);  // given twice
}

}  // namespace
}  // namespace lviq
