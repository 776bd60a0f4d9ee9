#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include "lviq/viko/pose_manifold.hpp"
#include "lviq/viko/sliding_window.hpp"
#include "test_imu_preintegration_trajectory.hpp"

namespace lviq {
namespace {

using testing::AnalyticTrajectory;

const ImuNoise kNoise = testing::imuNoise(0.02, 0.002, 0.005, 5e-4);
const Vec3 kBa(0.04, -0.03, 0.06), kBg(0.005, -0.004, 0.003);

// r = p − z: a position fix on a pose block (an externally built factor).
class PositionFactor final : public ceres::SizedCostFunction<3, 7> {
 public:
  explicit PositionFactor(const Vec3& z, double sigma) : z_(z), w_(1.0 / sigma) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    Eigen::Map<Vec3> residual(r);
    residual = w_ * (Eigen::Map<const Vec3>(x[0]) - z_);
    if (J && J[0]) {
      Eigen::Map<Eigen::Matrix<double, 3, 7, Eigen::RowMajor>> j(J[0]);
      j.setZero();
      j.leftCols<3>() = w_ * Mat3::Identity();
    }
    return true;
  }

 private:
  Vec3 z_;
  double w_;
};

// r = (λ − 1/‖p − L‖)/σ: a feature's inverse depth tied to its anchor pose's distance to a
// landmark L (a stand-in for the reprojection factors: one pose block and one inverse depth).
class InverseDepthFactor final : public ceres::SizedCostFunction<1, 7, 1> {
 public:
  InverseDepthFactor(const Vec3& landmark, double sigma) : landmark_(landmark), w_(1.0 / sigma) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    const Vec3 d = Eigen::Map<const Vec3>(x[0]) - landmark_;
    const double n = d.norm();
    r[0] = w_ * (x[1][0] - 1.0 / n);
    if (J && J[0]) {
      Eigen::Map<Eigen::Matrix<double, 1, 7, Eigen::RowMajor>> j(J[0]);
      j.setZero();
      j.leftCols<3>() = w_ * d.transpose() / (n * n * n);
    }
    if (J && J[1]) J[1][0] = w_;
    return true;
  }

 private:
  Vec3 landmark_;
  double w_;
};

struct Errors {
  double p = 0, r = 0, v = 0, ba = 0, bg = 0;
};

Errors maxErrors(const SlidingWindow& w, const AnalyticTrajectory& traj, const Vec3& offset = Vec3::Zero()) {
  Errors e;
  for (int k = 0; k < w.numFrames(); ++k) {
    const auto& f = w.frame(k);
    const Pose pose = w.bodyPose(f);
    const Eigen::Map<const Vec9> sb(f.speed_bias.data());
    e.p = std::max(e.p, (pose.t - traj.position(f.t) - offset).norm());
    e.r = std::max(e.r, so3::Log(pose.R.transpose() * traj.rotation(f.t)).norm());
    e.v = std::max(e.v, (sb.head<3>() - traj.velocity(f.t)).norm());
    e.ba = std::max(e.ba, (sb.segment<3>(3) - kBa).norm());
    e.bg = std::max(e.bg, (sb.segment<3>(6) - kBg).norm());
  }
  return e;
}

SlidingWindowConfig testConfig(int size, ceres::LinearSolverType solver) {
  SlidingWindowConfig config;
  config.size = size;
  config.linear_solver = solver;
  config.max_iterations = 30;
  config.max_solver_time = 10.0;  // the tests are about the answer, not the time budget
  return config;
}

// Adds the frame at t with a poor initial guess (zero biases, offset pose and velocity).
void addFrame(SlidingWindow& w, const AnalyticTrajectory& traj, double t, double t_prev) {
  std::shared_ptr<ImuPreintegration> imu;
  if (w.numFrames() > 0) {
    imu = testing::preintegrate(traj, t_prev, t - t_prev, 200.0, kBa, kBg, Vec3::Zero(), Vec3::Zero(), kNoise);
  }
  Vec9 sb = Vec9::Zero();
  sb.head<3>() = traj.velocity(t) + Vec3(0.05, -0.05, 0.03);
  w.addFrame(t, traj.position(t) + Vec3(0.05, 0.03, -0.04), traj.rotation(t) * so3::Exp(Vec3(0.02, -0.01, 0.02)), sb,
             imu);
}

// A prior on the first frame at the ground truth (the filter's estimate would go there).
void anchorFirstFrame(SlidingWindow& w, const AnalyticTrajectory& traj, double position_info = 1e6) {
  auto& f = w.frame(0);
  storePose(traj.position(f.t), traj.rotation(f.t), f.pose.data());
  Eigen::Map<Vec9> sb(f.speed_bias.data());
  sb << traj.velocity(f.t), kBa, kBg;
  Eigen::Matrix<double, 15, 15> info = Eigen::Matrix<double, 15, 15>::Identity() * 1e6;
  info.topLeftCorner<3, 3>() = Mat3::Identity() * position_info;
  w.addStatePrior(f.id, info);
}

// Frames 0..frames-1 every dt, the first anchored at the truth.
void addAnchoredFrames(SlidingWindow& w, const AnalyticTrajectory& traj, int frames, double dt) {
  addFrame(w, traj, 0.0, 0.0);
  anchorFirstFrame(w, traj);
  for (int k = 1; k < frames; ++k) addFrame(w, traj, k * dt, (k - 1) * dt);
}

// Each error below its bound: position (m), rotation 1e-5 rad, velocity 1e-4 m/s, gyro bias 1e-5,
// accelerometer bias 1e-4.
void expectErrorsBelow(const Errors& e, double position) {
  EXPECT_LT(e.p, position);
  EXPECT_LT(e.r, 1e-5);
  EXPECT_LT(e.v, 1e-4);
  EXPECT_LT(e.bg, 1e-5);
  EXPECT_LT(e.ba, 1e-4);
}

// Slides a 5-frame window over frames 5..12 (marginalise the oldest, add the next frame, solve)
// and checks that it stays on the ground truth.
void slideAndExpectTruth(SlidingWindow& w, const AnalyticTrajectory& traj, double dt) {
  for (int k = 5; k <= 12; ++k) {
    w.marginalizeOldest();
    EXPECT_TRUE(w.hasPrior());
    addFrame(w, traj, k * dt, (k - 1) * dt);
    ASSERT_TRUE(w.solve().IsSolutionUsable());
  }
  expectErrorsBelow(maxErrors(w, traj), 1e-4);
}

TEST(SlidingWindow, ImuOnlyWithPriorReproducesGroundTruthWhileSliding) {
  const AnalyticTrajectory traj;
  SlidingWindow w(testConfig(5, ceres::DENSE_SCHUR));
  const double dt = 0.2;
  addAnchoredFrames(w, traj, 5, dt);
  const Errors before = maxErrors(w, traj);
  EXPECT_GT(before.p, 0.05);
  ASSERT_TRUE(w.solve().IsSolutionUsable());
  // What is left is the midpoint rule's discretisation error at 200 Hz (a few 1e-5 m/s over
  // the window), three orders of magnitude below the initial error.
  expectErrorsBelow(maxErrors(w, traj), 1e-5);

  slideAndExpectTruth(w, traj, dt);
  EXPECT_EQ(w.numFrames(), 5);
  EXPECT_NEAR(w.frame(0).t, 8 * dt, 1e-12);
  EXPECT_EQ(w.numFactors(), 0);  // the anchor prior went into the marginalisation prior
}

// gradient_tolerance is Ceres' own stopping rule, passed through: far above the initial
// gradient the solve stops before its first step and the guess stays; at Ceres' default it
// converges as above.
TEST(SlidingWindow, AGradientToleranceAboveTheGradientStopsBeforeTheFirstStep) {
  const AnalyticTrajectory traj;
  for (const double tolerance : {1e-10, 1e12}) {
    SlidingWindowConfig config = testConfig(5, ceres::DENSE_SCHUR);
    config.gradient_tolerance = tolerance;
    SlidingWindow w(config);
    addAnchoredFrames(w, traj, 5, 0.2);
    const Errors before = maxErrors(w, traj);
    const ceres::Solver::Summary summary = w.solve();
    ASSERT_TRUE(summary.IsSolutionUsable());
    if (tolerance > 1.0) {
      EXPECT_EQ(summary.iterations.size(), 1u) << summary.BriefReport();  // iteration 0 only
      EXPECT_EQ(maxErrors(w, traj).p, before.p);
    } else {
      EXPECT_GT(summary.iterations.size(), 2u);
      expectErrorsBelow(maxErrors(w, traj), 1e-5);
    }
  }
}

// The window's estimates as stored, every frame's pose and speed-bias (bit for bit comparisons).
std::vector<double> windowState(const SlidingWindow& w) {
  std::vector<double> x;
  for (int k = 0; k < w.numFrames(); ++k) {
    x.insert(x.end(), w.frame(k).pose.begin(), w.frame(k).pose.end());
    x.insert(x.end(), w.frame(k).speed_bias.begin(), w.frame(k).speed_bias.end());
  }
  return x;
}

// What the model mispredicted of an accepted step, over the cost after it (Ceres reports the
// decrease d and ρ = d / m).
double modelErrorOverCost(const ceres::IterationSummary& s) {
  return std::abs(s.cost_change * (1.0 - 1.0 / s.relative_decrease)) / s.cost;
}

// model_error_tolerance: where Ceres' own rule computes a step only to discard it (its decrease
// below function_tolerance), a bound the last accepted step's model error meets stops the solve
// right after that step instead: the same estimate bit for bit, one linear solve and one cost
// evaluation fewer.
TEST(SlidingWindow, StoppingWhenTheModelPredictedTheStepSkipsTheStepCeresWouldDiscard) {
  const AnalyticTrajectory traj;
  SlidingWindowConfig config = testConfig(5, ceres::DENSE_SCHUR);
  config.function_tolerance = 1e-3;
  SlidingWindow ceres_rule(config);
  addAnchoredFrames(ceres_rule, traj, 5, 0.2);
  const ceres::Solver::Summary a = ceres_rule.solve();
  ASSERT_EQ(a.termination_type, ceres::CONVERGENCE) << a.FullReport();  // by function_tolerance
  const size_t last = a.iterations.size() - 1;
  ASSERT_GE(last, 1u) << a.FullReport();
  // A bound just above the last accepted step's model error and below every earlier one's.
  const double bound = 1.01 * modelErrorOverCost(a.iterations[last]);
  for (size_t k = 1; k < last; ++k) ASSERT_GT(modelErrorOverCost(a.iterations[k]), bound) << k;

  config.model_error_tolerance = bound / config.function_tolerance;
  SlidingWindow early(config);
  addAnchoredFrames(early, traj, 5, 0.2);
  const ceres::Solver::Summary b = early.solve();
  EXPECT_EQ(b.termination_type, ceres::USER_SUCCESS) << b.FullReport();
  EXPECT_TRUE(b.IsSolutionUsable());
  EXPECT_EQ(b.iterations.size(), a.iterations.size());
  EXPECT_EQ(b.num_linear_solves, a.num_linear_solves - 1);
  EXPECT_EQ(b.num_residual_evaluations, a.num_residual_evaluations - 1);
  EXPECT_EQ(windowState(early), windowState(ceres_rule));
}

// A bound no step can miss stops the solve after its first step: the estimate of a solve
// capped at one iteration, bit for bit; 0 leaves Ceres' rule alone.
TEST(SlidingWindow, ALargeModelErrorToleranceStopsAfterTheFirstStep) {
  const AnalyticTrajectory traj;
  SlidingWindowConfig config = testConfig(5, ceres::DENSE_SCHUR);
  config.model_error_tolerance = 1e12;
  SlidingWindow early(config);
  addAnchoredFrames(early, traj, 5, 0.2);
  const ceres::Solver::Summary b = early.solve();
  EXPECT_EQ(b.termination_type, ceres::USER_SUCCESS) << b.FullReport();
  EXPECT_EQ(b.iterations.size(), 2u);

  config.model_error_tolerance = 0.0;
  SlidingWindow one_step(config), ceres_rule(config);
  addAnchoredFrames(one_step, traj, 5, 0.2);
  addAnchoredFrames(ceres_rule, traj, 5, 0.2);
  EXPECT_EQ(one_step.solve(1).iterations.size(), 2u);
  EXPECT_EQ(windowState(early), windowState(one_step));
  const ceres::Solver::Summary a = ceres_rule.solve();
  EXPECT_NE(a.termination_type, ceres::USER_SUCCESS);
  EXPECT_GT(a.iterations.size(), 2u) << a.FullReport();
}

Eigen::VectorXd residualOf(const ComposedFactor& f) {
  const std::vector<const double*> blocks(f.stored.begin(), f.stored.end());
  Eigen::VectorXd r(f.cost->num_residuals());
  EXPECT_TRUE(f.cost->Evaluate(blocks.data(), r.data(), nullptr));
  return r;
}

// The window storing camera poses T_w_c = T_w_b·T_b_c (setCameraFrame; here the extrinsic is
// held): addFrame and bodyPose speak of body poses, the IMU factors see them through
// ComposedPoseFactor (the same residuals as the body-frame window's), and the solve and the
// marginalisation find the ground truth's body poses as in the test above.
TEST(SlidingWindow, ACameraFrameWindowSolvesForTheBodyPosesThroughItsExtrinsic) {
  const AnalyticTrajectory traj;
  const Pose T_b_c(so3::Exp(Vec3(0.1, -1.5, 0.3)), Vec3(0.2, 0.05, -0.1));
  std::array<double, 7> extrinsic{};
  storePose(T_b_c.t, T_b_c.R, extrinsic.data());
  SlidingWindow w(testConfig(5, ceres::DENSE_SCHUR)), body(testConfig(5, ceres::DENSE_SCHUR));
  EXPECT_THROW(w.setCameraFrame(extrinsic.data()), std::invalid_argument);  // not a window block yet
  w.addExternalBlock(extrinsic.data(), 7, std::make_shared<PoseManifold>(), true);
  w.setCameraFrame(extrinsic.data());
  const double dt = 0.2;
  for (SlidingWindow* x : {&w, &body}) {
    addFrame(*x, traj, 0.0, 0.0);
    for (int k = 1; k < 5; ++k) addFrame(*x, traj, k * dt, (k - 1) * dt);
  }
  EXPECT_THROW(w.setCameraFrame(extrinsic.data()), std::logic_error);  // frames exist
  for (int k = 0; k < 5; ++k) {
    const Pose a = w.bodyPose(w.frame(k)), b = body.bodyPose(body.frame(k));
    EXPECT_LT((a.t - b.t).norm(), 1e-12);
    EXPECT_LT(so3::Log(a.R.transpose() * b.R).norm(), 1e-12);
    const Pose stored = readPose(w.frame(k).pose.data()), camera = b * T_b_c;
    EXPECT_LT((stored.t - camera.t).norm(), 1e-12);
    if (k > 0) {
      const Eigen::VectorXd r = residualOf(w.imuFactor(k)), r_body = residualOf(body.imuFactor(k));
      EXPECT_GT(r_body.norm(), 1.0);  // the initial guesses are off
      EXPECT_LT((r - r_body).norm(), 1e-9 * r_body.norm());
    }
  }
  // The first frame held at the truth by a prior on its stored (camera) pose.
  auto& first = w.frame(0);
  const Pose truth = Pose(traj.rotation(first.t), traj.position(first.t)) * T_b_c;
  storePose(truth.t, truth.R, first.pose.data());
  Eigen::Map<Vec9>(first.speed_bias.data()) << traj.velocity(first.t), kBa, kBg;
  w.addStatePrior(first.id, Eigen::Matrix<double, 15, 15>::Identity() * 1e6);
  ASSERT_TRUE(w.solve().IsSolutionUsable());
  expectErrorsBelow(maxErrors(w, traj), 1e-5);
  slideAndExpectTruth(w, traj, dt);
}

TEST(SlidingWindow, DroppingTheSecondNewestMergesItsImuInterval) {
  const AnalyticTrajectory traj;
  SlidingWindow w(testConfig(6, ceres::DENSE_SCHUR));
  addAnchoredFrames(w, traj, 4, 0.25);
  ASSERT_TRUE(w.solve().IsSolutionUsable());
  w.marginalizeOldest();  // the prior now holds frame 1 (t = 0.25)
  const long feature_frame = w.frame(1).id;  // t = 0.5, about to be dropped
  w.addFeature(7, feature_frame, 0.5);
  EXPECT_EQ(w.dropSecondNewest(), std::vector<long>{7});
  ASSERT_EQ(w.numFrames(), 2);
  EXPECT_NEAR(w.frame(1).imu->startTime(), 0.25, 1e-12);
  EXPECT_NEAR(w.frame(1).imu->sumDt(), 0.5, 1e-12);
  addFrame(w, traj, 1.0, 0.75);
  ASSERT_TRUE(w.solve().IsSolutionUsable());
  const Errors e = maxErrors(w, traj);
  EXPECT_LT(e.p, 1e-4);
  EXPECT_LT(e.r, 1e-5);
  EXPECT_LT(e.v, 1e-4);
}

// External factors take part in the solve and in the marginalisation: position fixes offset
// by c, with a weak position prior, move the whole window by c.
TEST(SlidingWindow, ExternalFactorsAreSolvedAndMarginalised) {
  const AnalyticTrajectory traj;
  SlidingWindow w(testConfig(4, ceres::SPARSE_NORMAL_CHOLESKY));
  const Vec3 c(0.3, -0.2, 0.1);
  double prev = 0.0;
  auto add = [&](double t) {
    addFrame(w, traj, t, prev);
    prev = t;
    auto& f = w.frame(w.numFrames() - 1);
    w.addFactor(std::make_shared<PositionFactor>(traj.position(t) + c, 1e-3), nullptr, {f.pose.data()});
  };
  add(0.0);
  anchorFirstFrame(w, traj, 1e-6);  // position nearly free
  for (int k = 1; k < 4; ++k) add(0.25 * k);
  EXPECT_EQ(w.numFactors(), 5);
  ASSERT_TRUE(w.solve().IsSolutionUsable());
  EXPECT_LT(maxErrors(w, traj, c).p, 1e-4);
  w.marginalizeOldest();
  EXPECT_EQ(w.numFactors(), 3);  // frame 0's prior and fix are now in the marginalisation prior
  add(1.0);
  ASSERT_TRUE(w.solve().IsSolutionUsable());
  const Errors e = maxErrors(w, traj, c);
  EXPECT_LT(e.p, 1e-4);
  EXPECT_LT(e.r, 1e-4);

  double unknown[7] = {0, 0, 0, 0, 0, 0, 1};
  EXPECT_THROW(w.addFactor(std::make_shared<PositionFactor>(Vec3::Zero(), 1.0), nullptr, {unknown}),
               std::invalid_argument);
}

// The window hands a Schur solver its elimination order while the inverse depths fit in its
// slots (feature_capacity); past that Ceres orders the blocks itself. Both give the same
// solution, and a freed slot is the next one handed out (the order, and so the result, then
// depends on the input alone).
TEST(SlidingWindow, FeatureSlotsGiveTheSameSolutionAsCeresOwnOrdering) {
  const AnalyticTrajectory traj;
  auto solved = [&](int capacity, std::vector<double>* depths) {
    SlidingWindowConfig config = testConfig(4, ceres::DENSE_SCHUR);
    config.feature_capacity = capacity;
    SlidingWindow w(config);
    double prev = 0.0;
    for (int k = 0; k < 4; ++k) {
      addFrame(w, traj, 0.25 * k, prev);
      prev = 0.25 * k;
      if (k == 0) anchorFirstFrame(w, traj);
    }
    for (int i = 0; i < 6; ++i) {
      const Vec3 landmark(2.0 + i, -1.0 + 0.5 * i, 1.0);
      double* lambda = w.addFeature(i, w.frame(0).id, 0.2);
      for (int k = 0; k < 4; ++k) {
        w.addFactor(std::make_shared<InverseDepthFactor>(landmark, 1e-3), nullptr, {w.frame(k).pose.data(), lambda});
      }
    }
    EXPECT_TRUE(w.solve().IsSolutionUsable());
    depths->clear();
    for (int k = 0; k < 4; ++k) {
      for (double x : w.frame(k).pose) depths->push_back(x);
    }
    // A removed feature's slot is the next one given out.
    double* third = w.addFeature(100, w.frame(1).id, 0.5);
    w.removeFeature(2);
    w.removeFeature(100);
    double* again = w.addFeature(101, w.frame(1).id, 0.5);
    return std::make_pair(third, again);
  };
  std::vector<double> with_slots, with_ceres;
  const auto [third, again] = solved(8192, &with_slots);
  solved(2, &with_ceres);  // four of the six features overflow
  ASSERT_EQ(with_slots.size(), with_ceres.size());
  for (size_t i = 0; i < with_slots.size(); ++i) EXPECT_NEAR(with_slots[i], with_ceres[i], 1e-9) << i;
  EXPECT_LT(again, third);  // feature 2's slot, below the one feature 100 had
}

// The polish after the outlier gate: removeFeatures takes the features and every factor on
// them out in one pass; the solve after it is the solve of the same window built without them,
// to the bit.
TEST(SlidingWindow, ASolveAfterRemovingFeaturesIsTheSolveOfTheWindowWithoutThem) {
  const AnalyticTrajectory traj;
  const SlidingWindowConfig config = testConfig(4, ceres::DENSE_SCHUR);
  SlidingWindow kept(config), fresh(config);
  SlidingWindow* windows[] = {&kept, &fresh};
  double prev = 0.0;
  for (int k = 0; k < 4; ++k) {
    const double t = 0.25 * k;
    std::shared_ptr<ImuPreintegration> imu;  // shared: both windows repropagate the same one
    if (k > 0) imu = testing::preintegrate(traj, prev, t - prev, 200.0, kBa, kBg, Vec3::Zero(), Vec3::Zero(), kNoise);
    Vec9 sb = Vec9::Zero();
    sb.head<3>() = traj.velocity(t) + Vec3(0.05, -0.05, 0.03);
    for (SlidingWindow* w : windows) {
      w->addFrame(t, traj.position(t) + Vec3(0.05, 0.03, -0.04), traj.rotation(t) * so3::Exp(Vec3(0.02, -0.01, 0.02)),
                  sb, imu);
    }
    prev = t;
  }
  // Features 1 and 4 are outliers (their landmark is off by 0.5 m); the fresh window never has them.
  std::vector<double*> depths[2];
  for (int n = 0; n < 2; ++n) {
    anchorFirstFrame(*windows[n], traj);
    for (int i = 0; i < 6; ++i) {
      const bool outlier = i == 1 || i == 4;
      if (outlier && windows[n] == &fresh) {
        depths[n].push_back(nullptr);
        continue;
      }
      const Vec3 landmark = Vec3(2.0 + i, -1.0 + 0.5 * i, 1.0) + (outlier ? Vec3(0.5, 0.0, 0.0) : Vec3::Zero());
      depths[n].push_back(windows[n]->addFeature(i, windows[n]->frame(0).id, 0.2));
      for (int k = 0; k < 4; ++k) {
        windows[n]->addFactor(std::make_shared<InverseDepthFactor>(landmark, 1e-2), nullptr,
                              {windows[n]->frame(k).pose.data(), depths[n].back()});
      }
    }
  }
  ASSERT_TRUE(kept.solve().IsSolutionUsable());
  ASSERT_TRUE(kept.solve().IsSolutionUsable());  // the biases settle
  // The fresh window starts where the kept one is now.
  for (int k = 0; k < 4; ++k) {
    fresh.frame(k).pose = kept.frame(k).pose;
    fresh.frame(k).speed_bias = kept.frame(k).speed_bias;
  }
  for (size_t i = 0; i < depths[0].size(); ++i) {
    if (depths[1][i]) *depths[1][i] = *depths[0][i];
  }
  const std::array<double, 7> before = kept.frame(3).pose;
  kept.removeFeatures({1, 4, 77});  // 77: unknown, ignored
  const ceres::Solver::Summary polish = kept.solve(5), rebuilt = fresh.solve(5);
  ASSERT_TRUE(polish.IsSolutionUsable() && rebuilt.IsSolutionUsable());
  // The removed features' 8 factors are gone, and removing them mattered.
  EXPECT_EQ(polish.num_residual_blocks, rebuilt.num_residual_blocks);
  EXPECT_GT(std::abs(kept.frame(3).pose[0] - before[0]), 1e-6);
  EXPECT_EQ(polish.final_cost, rebuilt.final_cost);
  for (int k = 0; k < 4; ++k) {
    for (int i = 0; i < 7; ++i) EXPECT_EQ(kept.frame(k).pose[i], fresh.frame(k).pose[i]) << k << " " << i;
    for (int i = 0; i < 9; ++i) EXPECT_EQ(kept.frame(k).speed_bias[i], fresh.frame(k).speed_bias[i]) << k << " " << i;
  }
  for (int i : {0, 2, 3, 5}) EXPECT_EQ(*depths[0][i], *depths[1][i]) << i;
}

TEST(SlidingWindow, RejectsInconsistentFrames) {
  const AnalyticTrajectory traj;
  SlidingWindow w;
  addFrame(w, traj, 0.0, 0.0);
  EXPECT_THROW(w.addFrame(0.5, Vec3::Zero(), Mat3::Identity(), Vec9::Zero(), nullptr), std::invalid_argument);
  auto wrong = testing::preintegrate(traj, 0.1, 0.4, 200.0, kBa, kBg, Vec3::Zero(), Vec3::Zero(), kNoise);
  EXPECT_THROW(w.addFrame(0.5, Vec3::Zero(), Mat3::Identity(), Vec9::Zero(), wrong), std::invalid_argument);
  EXPECT_EQ(w.numFrames(), 1);
  EXPECT_THROW(w.marginalizeOldest(), std::logic_error);
}

}  // namespace
}  // namespace lviq
