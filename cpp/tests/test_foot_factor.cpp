// The VIKO foot factor (eq. 12 on body poses through the leg kinematics): analytic Jacobians
// against central differences, and a rigidly carried foot fits while a slid one does not.
#include <gtest/gtest.h>

#include <random>

#include "lviq/viko/foot_factor.hpp"
#include "lviq/viko/pose_manifold.hpp"
#include "test_factor_numeric_jacobian.hpp"
#include "test_legs_common.hpp"

namespace lviq {
namespace {

struct FootCase {
  FootPreintegration pre;
  FootKinematics kin_i, kin_j;
  Pose T_i, T_j;  // body poses consistent with the preintegrated motion
};

// The body turns at ω and moves at v_b (body frame) with the legs held still, so the foot is
// carried rigidly; the body poses follow the same Euler steps as the preintegration.
FootCase rigidlyCarriedFoot(std::mt19937& rng, const Vec3& velocity_error = Vec3::Zero(),
                            const FootVelocityNoise& noise = {}) {
  const RobotModel robot = test::syntheticRobot();
  const LegChain& leg = robot.leg(0);
  FootCase c;
  const Eigen::VectorXd q = test::randomVector(rng, leg.numJoints(), 0.5);
  c.kin_i = c.kin_j = leg.evaluate(q);
  const Vec3 w(0.2, -0.3, 0.5), v(0.4, 0.1, -0.05);
  const double dt = 0.0025;
  c.T_i = Pose(so3::Exp(test::randomVec3(rng, 1.0)), test::randomVec3(rng, 1.0));
  Pose T = c.T_i;
  std::vector<LegSample> samples;
  for (int k = 0; k < 80; ++k) {
    samples.push_back({dt, q, Eigen::VectorXd::Zero(q.size()), w, v + velocity_error});  // the estimate given
    T = Pose(T.R * so3::Exp(w * dt), T.t + T.R * (v + w.cross(c.kin_i.position)) * dt - (T.R * so3::Exp(w * dt) - T.R) * c.kin_i.position);
  }
  c.T_j = T;
  c.pre = preintegrateFoot(leg, samples, Vec3::Zero(), noise);
  return c;
}

TEST(FootFactor, JacobiansMatchNumericDifferentiation) {
  std::mt19937 rng(4);
  const PoseManifold manifold;
  for (int trial = 0; trial < 5; ++trial) {
    const FootCase c = rigidlyCarriedFoot(rng);
    const FootFactor f(c.pre, c.kin_i, c.kin_j, 1e-3, c.T_i, c.T_j);
    // Away from the fit, where the rotation residual is not small.
    const Pose Tj(c.T_j.R * so3::Exp(test::randomVec3(rng, 0.3)), c.T_j.t + test::randomVec3(rng, 0.2));
    testing::expectJacobiansMatchNumeric(
        f, {testing::poseBlock(c.T_i.t, c.T_i.R), testing::poseBlock(Tj.t, Tj.R)}, {&manifold, &manifold}, 1e-5);
  }
}

TEST(FootFactor, ARigidlyCarriedFootFitsAndASlidOneDoesNot) {
  std::mt19937 rng(9);
  const FootCase c = rigidlyCarriedFoot(rng);
  const FootFactor f(c.pre, c.kin_i, c.kin_j, 1e-3, c.T_i, c.T_j);
  auto whitened = [&](const Pose& Tj) {
    return testing::evaluateResidual(f, {testing::poseBlock(c.T_i.t, c.T_i.R), testing::poseBlock(Tj.t, Tj.R)});
  };
  const Eigen::VectorXd fit = whitened(c.T_j);
  const Eigen::VectorXd slid = whitened(Pose(c.T_j.R, c.T_j.t + Vec3(0.03, 0.0, 0.0)));
  std::cout << "whitened residual: carried " << fit.norm() << ", slid 3 cm " << slid.norm() << "\n";
  EXPECT_LT(fit.norm(), 1e-6);
  EXPECT_GT(slid.norm(), 10.0);
}

// The body velocity the preintegration is built from is an estimate, off by one error over the
// whole interval (80 samples here). Given its covariance, the factor's whitened residual for a
// velocity 1σ off is about 1; with that covariance left out (or spread as noise per sample) the
// factor would claim the velocity is known and pull the poses to it.
TEST(FootFactor, ABodyVelocityOffByItsSigmaIsOneSigmaOff) {
  const double sigma = 0.02;  // m/s
  const Vec3 error = sigma * Vec3(0.6, -0.8, 0.0);
  const Mat3 cov = sigma * sigma * Mat3::Identity();
  std::mt19937 rng(11), same(11);
  const FootCase c = rigidlyCarriedFoot(rng, error);
  FootVelocityNoise per_sample;
  per_sample.body_velocity_cov = cov;
  const FootCase w = rigidlyCarriedFoot(same, error, per_sample);  // the same case, Σ_v as noise per sample
  const FootFactor with(c.pre, c.kin_i, c.kin_j, 1e-3, c.T_i, c.T_j, cov);
  const FootFactor white(w.pre, w.kin_i, w.kin_j, 1e-3, w.T_i, w.T_j);
  const FootFactor without(c.pre, c.kin_i, c.kin_j, 1e-3, c.T_i, c.T_j);
  const std::vector<std::vector<double>> truth = {testing::poseBlock(c.T_i.t, c.T_i.R),
                                                  testing::poseBlock(c.T_j.t, c.T_j.R)};
  const double r_with = testing::evaluateResidual(with, truth).norm();
  const double r_white = testing::evaluateResidual(white, truth).norm();
  const double r_without = testing::evaluateResidual(without, truth).norm();
  std::cout << "whitened residual of a 1-sigma velocity error: " << r_with << " with its covariance, " << r_white
            << " with it as noise per sample, " << r_without << " without\n";
  EXPECT_NEAR(r_with, 1.0, 0.1);
  EXPECT_GT(r_white, 4.0);  // about sqrt(80) if the joints' noise were nothing
  EXPECT_GT(r_without, r_white);
}

}  // namespace
}  // namespace lviq
