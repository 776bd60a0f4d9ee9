#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <vector>

#include "lviq/viko/imu_factor.hpp"
#include "lviq/viko/marginalization.hpp"
#include "lviq/viko/pose_manifold.hpp"
#include "test_factor_numeric_jacobian.hpp"
#include "test_imu_preintegration_trajectory.hpp"
#include "test_robust_losses.hpp"

namespace lviq {
namespace {

// r = Σ_k A_k x_k − z on Euclidean blocks: the linear toy problem.
class LinearFactor final : public ceres::CostFunction {
 public:
  LinearFactor(std::vector<Eigen::MatrixXd> A, Eigen::VectorXd z) : A_(std::move(A)), z_(std::move(z)) {
    set_num_residuals(static_cast<int>(z_.size()));
    for (const auto& a : A_) mutable_parameter_block_sizes()->push_back(static_cast<int>(a.cols()));
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    Eigen::Map<Eigen::VectorXd> r(residuals, z_.size());
    r = -z_;
    for (size_t k = 0; k < A_.size(); ++k) {
      r += A_[k] * Eigen::Map<const Eigen::VectorXd>(x[k], A_[k].cols());
      if (jacobians && jacobians[k]) {
        Eigen::Map<testing::RowMatrix>(jacobians[k], A_[k].rows(), A_[k].cols()) = A_[k];
      }
    }
    return true;
  }
  const Eigen::MatrixXd& A(int k) const { return A_[k]; }

 private:
  std::vector<Eigen::MatrixXd> A_;
  Eigen::VectorXd z_;
};

Eigen::MatrixXd randomMatrix(std::mt19937& rng, int rows, int cols) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::MatrixXd M(rows, cols);
  for (int i = 0; i < M.size(); ++i) M.data()[i] = n(rng);
  return M;
}

ceres::Solver::Summary solve(ceres::Problem& problem) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  options.max_num_iterations = 100;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  return summary;
}

ceres::Problem::Options notOwning() {
  ceres::Problem::Options o;
  o.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return o;
}

// A chain x1 – x2 – x3 (2-D each) with a prior on x1, a measurement of x3 and a loop x1 – x3.
// Marginalising x1 must give the Schur complement of the factors touching x1, and solving the
// prior with the remaining factors must give the full problem's x2, x3.
TEST(Marginalization, LinearToyProblemReproducesTheSchurComplement) {
  std::mt19937 rng(3);
  const int d = 2;
  Eigen::VectorXd x1(2), x2(2), x3(2);
  x1 << 1.0, 2.0;
  x2 << 0.5, -1.0;
  x3 << 3.0, 0.0;
  auto f1 = std::make_shared<LinearFactor>(std::vector<Eigen::MatrixXd>{randomMatrix(rng, 2, d)}, randomMatrix(rng, 2, 1));
  auto f2 = std::make_shared<LinearFactor>(std::vector<Eigen::MatrixXd>{randomMatrix(rng, 3, d), randomMatrix(rng, 3, d)},
                                           randomMatrix(rng, 3, 1));
  auto f5 = std::make_shared<LinearFactor>(std::vector<Eigen::MatrixXd>{randomMatrix(rng, 2, d), randomMatrix(rng, 2, d)},
                                           randomMatrix(rng, 2, 1));
  auto f3 = std::make_shared<LinearFactor>(std::vector<Eigen::MatrixXd>{randomMatrix(rng, 2, d), randomMatrix(rng, 2, d)},
                                           randomMatrix(rng, 2, 1));
  auto f4 = std::make_shared<LinearFactor>(std::vector<Eigen::MatrixXd>{randomMatrix(rng, 2, d)}, randomMatrix(rng, 2, 1));

  Marginalization marg;
  marg.addResidualBlock(f1, nullptr, {x1.data()}, {0});
  marg.addResidualBlock(f2, nullptr, {x1.data(), x2.data()}, {0});
  marg.addResidualBlock(f5, nullptr, {x1.data(), x3.data()}, {0});
  const auto prior = marg.marginalize();

  // By hand: stack the three factors' Jacobians over (x1 | x2, x3) and eliminate x1.
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(7, 6);
  Eigen::VectorXd r(7);
  J.block(0, 0, 2, 2) = f1->A(0);
  J.block(2, 0, 3, 2) = f2->A(0);
  J.block(2, 2, 3, 2) = f2->A(1);
  J.block(5, 0, 2, 2) = f5->A(0);
  J.block(5, 4, 2, 2) = f5->A(1);
  r.segment(0, 2) = testing::evaluateResidual(*f1, {{x1.data(), x1.data() + 2}});
  r.segment(2, 3) = testing::evaluateResidual(*f2, {{x1.data(), x1.data() + 2}, {x2.data(), x2.data() + 2}});
  r.segment(5, 2) = testing::evaluateResidual(*f5, {{x1.data(), x1.data() + 2}, {x3.data(), x3.data() + 2}});
  const Eigen::MatrixXd H = J.transpose() * J;
  const Eigen::VectorXd g = J.transpose() * r;
  const Eigen::MatrixXd H11_inv = H.topLeftCorner(2, 2).inverse();
  const Eigen::MatrixXd H_schur = H.bottomRightCorner(4, 4) - H.bottomLeftCorner(4, 2) * H11_inv * H.topRightCorner(2, 4);
  const Eigen::VectorXd g_schur = g.tail(4) - H.bottomLeftCorner(4, 2) * H11_inv * g.head(2);

  ASSERT_EQ(prior->blocks.size(), 2u);
  EXPECT_EQ(prior->blocks[0].address, x2.data());
  EXPECT_EQ(prior->blocks[1].address, x3.data());
  EXPECT_LT((prior->H - H_schur).norm(), 1e-12 * H_schur.norm());
  EXPECT_LT((prior->g - g_schur).norm(), 1e-12 * g_schur.norm());
  EXPECT_LT((prior->J0.transpose() * prior->J0 - H_schur).norm(), 1e-10 * H_schur.norm());
  EXPECT_LT((prior->J0.transpose() * prior->r0 - g_schur).norm(), 1e-10 * g_schur.norm());
  EXPECT_GT(H_schur.topRightCorner(2, 2).norm(), 0.1);  // x1's elimination links x2 and x3

  // Full problem vs prior + remaining factors, both from the same start.
  Eigen::VectorXd y1 = x1, y2 = x2, y3 = x3;
  ceres::Problem full(notOwning());
  full.AddResidualBlock(f1.get(), nullptr, y1.data());
  full.AddResidualBlock(f2.get(), nullptr, y1.data(), y2.data());
  full.AddResidualBlock(f5.get(), nullptr, y1.data(), y3.data());
  full.AddResidualBlock(f3.get(), nullptr, y2.data(), y3.data());
  full.AddResidualBlock(f4.get(), nullptr, y3.data());
  ASSERT_TRUE(solve(full).IsSolutionUsable());

  MarginalizationFactor prior_factor(prior);
  ceres::Problem reduced(notOwning());
  reduced.AddResidualBlock(&prior_factor, nullptr, {x2.data(), x3.data()});
  reduced.AddResidualBlock(f3.get(), nullptr, x2.data(), x3.data());
  reduced.AddResidualBlock(f4.get(), nullptr, x3.data());
  ASSERT_TRUE(solve(reduced).IsSolutionUsable());
  EXPECT_LT((x2 - y2).norm(), 1e-9);
  EXPECT_LT((x3 - y3).norm(), 1e-9);
  EXPECT_GT((y2 - Eigen::Vector2d(0.5, -1.0)).norm(), 1e-2);  // the solve moved the states
}

// One-dimensional dropped blocks (inverse depths) are eliminated by division when no residual
// couples two of them, the rest by the pseudo-inverse: the prior must be the same Schur
// complement as eliminating all dropped blocks at once, with and without such a coupling.
TEST(Marginalization, DiagonalOneDimensionalBlocksGiveTheSameSchurComplement) {
  for (const bool coupled : {false, true}) {
    std::mt19937 rng(11);
    Eigen::VectorXd x1 = randomMatrix(rng, 3, 1), x2 = randomMatrix(rng, 2, 1);
    std::vector<Eigen::VectorXd> l(4, Eigen::VectorXd::Constant(1, 0.5));
    std::vector<std::shared_ptr<LinearFactor>> factors;
    std::vector<std::vector<int>> columns;  // 0: x1 (dropped), 1..4: l (dropped), 5: x2 (kept)
    Marginalization marg;
    auto add = [&](std::vector<int> which) {
      std::vector<Eigen::MatrixXd> A;
      std::vector<double*> blocks;
      std::vector<int> drop;
      for (size_t k = 0; k < which.size(); ++k) {
        const int w = which[k];
        const int cols = w == 0 ? 3 : w == 5 ? 2 : 1;
        A.push_back(randomMatrix(rng, 2, cols));
        blocks.push_back(w == 0 ? x1.data() : w == 5 ? x2.data() : l[w - 1].data());
        if (w != 5) drop.push_back(static_cast<int>(k));
      }
      factors.push_back(std::make_shared<LinearFactor>(A, randomMatrix(rng, 2, 1)));
      columns.push_back(which);
      marg.addResidualBlock(factors.back(), nullptr, blocks, drop);
    };
    add({0});
    for (int i = 1; i <= 4; ++i) {
      add({0, i, 5});
      add({i, 5});
    }
    if (coupled) add({1, 2});
    const auto prior = marg.marginalize();

    // By hand: columns x1 (0-2), l (3-6), x2 (7-8); eliminate the first 7 at once.
    const int offsets[] = {0, 3, 4, 5, 6, 7};
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(2 * static_cast<int>(factors.size()), 9);
    Eigen::VectorXd r(J.rows());
    for (size_t f = 0; f < factors.size(); ++f) {
      std::vector<std::vector<double>> values;
      for (size_t k = 0; k < columns[f].size(); ++k) {
        const int w = columns[f][k];
        J.block(2 * f, offsets[w], 2, factors[f]->A(k).cols()) = factors[f]->A(k);
        const double* x = w == 0 ? x1.data() : w == 5 ? x2.data() : l[w - 1].data();
        values.emplace_back(x, x + factors[f]->A(k).cols());
      }
      r.segment(2 * f, 2) = testing::evaluateResidual(*factors[f], values);
    }
    const Eigen::MatrixXd H = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * r;
    const Eigen::MatrixXd Hdd_inv = H.topLeftCorner(7, 7).inverse();
    const Eigen::MatrixXd H_schur = H.bottomRightCorner(2, 2) - H.bottomLeftCorner(2, 7) * Hdd_inv * H.topRightCorner(7, 2);
    const Eigen::VectorXd g_schur = g.tail(2) - H.bottomLeftCorner(2, 7) * Hdd_inv * g.head(7);
    ASSERT_EQ(prior->blocks.size(), 1u) << "coupled " << coupled;
    EXPECT_LT((prior->H - H_schur).norm(), 1e-10 * H_schur.norm()) << "coupled " << coupled;
    EXPECT_LT((prior->g - g_schur).norm(), 1e-10 * g_schur.norm()) << "coupled " << coupled;
  }
}

using testing::QuadraticGrowthLoss;

// A robust loss enters the prior exactly as Ceres' own solver sees it: the Schur complement of
// the corrected Jacobian and residual that Problem::Evaluate returns.
TEST(Marginalization, RobustLossMatchesCeresCorrection) {
  std::mt19937 rng(9);
  auto factor = std::make_shared<LinearFactor>(std::vector<Eigen::MatrixXd>{randomMatrix(rng, 4, 2), randomMatrix(rng, 4, 2)},
                                               3.0 * randomMatrix(rng, 4, 1));
  std::vector<std::shared_ptr<ceres::LossFunction>> losses = {std::make_shared<ceres::HuberLoss>(0.5),
                                                              std::make_shared<ceres::CauchyLoss>(1.0),
                                                              std::make_shared<QuadraticGrowthLoss>()};
  for (const auto& loss : losses) {
    Eigen::Vector2d x(0.3, -0.7), y(1.2, 0.4);
    auto extra = std::make_shared<LinearFactor>(std::vector<Eigen::MatrixXd>{Eigen::MatrixXd::Identity(2, 2)},
                                                Eigen::VectorXd::Zero(2));  // keeps H_xx invertible
    Marginalization marg;
    marg.addResidualBlock(factor, loss, {x.data(), y.data()}, {0});
    marg.addResidualBlock(extra, nullptr, {x.data()}, {0});
    const auto prior = marg.marginalize();

    ceres::Problem problem(notOwning());
    problem.AddResidualBlock(factor.get(), loss.get(), x.data(), y.data());
    problem.AddResidualBlock(extra.get(), nullptr, x.data());
    ceres::Problem::EvaluateOptions eval;
    eval.parameter_blocks = {x.data(), y.data()};
    std::vector<double> residuals;
    ceres::CRSMatrix crs;
    problem.Evaluate(eval, nullptr, &residuals, nullptr, &crs);
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
    for (int i = 0; i < crs.num_rows; ++i) {
      for (int k = crs.rows[i]; k < crs.rows[i + 1]; ++k) J(i, crs.cols[k]) = crs.values[k];
    }
    const Eigen::VectorXd r = Eigen::Map<Eigen::VectorXd>(residuals.data(), residuals.size());
    const Eigen::MatrixXd H = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * r;
    const Eigen::MatrixXd Hxx_inv = H.topLeftCorner(2, 2).inverse();
    const Eigen::MatrixXd H_schur = H.bottomRightCorner(2, 2) - H.bottomLeftCorner(2, 2) * Hxx_inv * H.topRightCorner(2, 2);
    const Eigen::VectorXd g_schur = g.tail(2) - H.bottomLeftCorner(2, 2) * Hxx_inv * g.head(2);
    EXPECT_LT((prior->H - H_schur).norm(), 1e-10 * H_schur.norm());
    EXPECT_LT((prior->g - g_schur).norm(), 1e-10 * g_schur.norm());
    // and the loss did change something: without it the prior differs.
    Marginalization plain;
    plain.addResidualBlock(factor, nullptr, {x.data(), y.data()}, {0});
    plain.addResidualBlock(extra, nullptr, {x.data()}, {0});
    EXPECT_GT((plain.marginalize()->g - g_schur).norm(), 1e-3 * g_schur.norm());
  }
}

// The prior factor's Jacobians, away from its linearisation point, on a pose and a vector.
TEST(Marginalization, PriorFactorJacobiansMatchNumericDifferentiation) {
  auto manifold = std::make_shared<PoseManifold>();
  std::vector<double> pose(7), vec = {0.3, -0.2, 1.1};
  storePose(Vec3(1.0, 2.0, -0.5), so3::Exp(Vec3(0.3, -0.4, 1.2)), pose.data());
  std::mt19937 rng(11);
  const Eigen::MatrixXd A = randomMatrix(rng, 9, 9);
  auto prior = gaussianPrior({{pose.data(), 7, 0, 0, manifold, {}}, {vec.data(), 3, 0, 0, nullptr, {}}},
                             A.transpose() * A + Eigen::MatrixXd::Identity(9, 9));
  ASSERT_EQ(prior->J0.rows(), 9);
  const MarginalizationFactor factor(prior);
  EXPECT_LT(testing::evaluateResidual(factor, {pose, vec}).norm(), 1e-12);  // zero at x0
  // Moved: the residual is J0·(x ⊟ x0).
  const double delta[6] = {0.1, -0.2, 0.05, 0.3, -0.25, 0.2};
  std::vector<double> moved(7);
  manifold->Plus(pose.data(), delta, moved.data());
  std::vector<double> vec_moved = {0.5, -0.1, 1.0};
  Eigen::VectorXd dx(9);
  dx << Eigen::Map<const Eigen::Matrix<double, 6, 1>>(delta), 0.2, 0.1, -0.1;
  EXPECT_LT((testing::evaluateResidual(factor, {moved, vec_moved}) - prior->J0 * dx).norm(), 1e-12);
  testing::expectJacobiansMatchNumeric(factor, {moved, vec_moved}, {manifold.get(), nullptr}, 1e-6);
}

// A quadratic factor ½δᵀHδ + gᵀδ (a filter's update known by its information and shift): its
// residual reproduces H and g, its minimum is at δ = −H⁺g, and a gradient along a direction
// without information is dropped rather than turned into an infinite pull.
TEST(Marginalization, QuadraticFactorHasItsMinimumAtMinusHInverseG) {
  std::vector<double> x = {1.0, -2.0, 0.5};
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  H.topLeftCorner<2, 2>() << 4.0, 1.0, 1.0, 3.0;  // rank 2: nothing on the third coordinate
  const Eigen::Vector3d g(0.8, -0.3, 5.0);
  auto q = quadraticFactor({{x.data(), 3, 0, 0, nullptr, {}}}, H, g, 1e-9);
  ASSERT_EQ(q->J0.rows(), 2);
  EXPECT_LT((q->J0.transpose() * q->J0 - H).norm(), 1e-12);
  EXPECT_LT((q->J0.transpose() * q->r0 - Eigen::Vector3d(0.8, -0.3, 0.0)).norm(), 1e-12);
  const MarginalizationFactor factor(q);
  ceres::Problem problem(notOwning());
  problem.AddResidualBlock(const_cast<MarginalizationFactor*>(&factor), nullptr, x.data());
  ASSERT_TRUE(solve(problem).IsSolutionUsable());
  Eigen::Vector3d expected(1.0, -2.0, 0.5);
  expected.head<2>() -= H.topLeftCorner<2, 2>().inverse() * g.head<2>();
  EXPECT_LT((Eigen::Map<const Eigen::Vector3d>(x.data()) - expected).norm(), 1e-9);
  EXPECT_THROW(quadraticFactor({{x.data(), 3, 0, 0, nullptr, {}}}, H, Eigen::VectorXd::Zero(2), 1e-9),
               std::invalid_argument);
}

// Tangent-space Gauss–Newton Hessian JᵀJ of a problem at its current values, columns in the
// order of `blocks` (Ceres evaluates Jacobians on the manifolds' tangent spaces).
Eigen::MatrixXd gaussNewtonHessian(ceres::Problem& problem, const std::vector<double*>& blocks) {
  ceres::Problem::EvaluateOptions options;
  options.parameter_blocks = blocks;
  ceres::CRSMatrix crs;
  problem.Evaluate(options, nullptr, nullptr, nullptr, &crs);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int i = 0; i < crs.num_rows; ++i) {
    for (int k = crs.rows[i]; k < crs.rows[i + 1]; ++k) J(i, crs.cols[k]) = crs.values[k];
  }
  return J.transpose() * J;
}

// Three keyframes linked by IMU factors from noisy samples, a Gaussian prior on the first
// state and a position-only prior on the last (so the optimum has non-zero residuals).
// Marginalising keyframe 0 at the optimum must leave the optimum of the kept states
// unchanged and give them the same information as the full problem's marginal.
TEST(Marginalization, NonlinearImuChainKeepsTheOptimumAndTheMarginalInformation) {
  using Vec9 = Eigen::Matrix<double, 9, 1>;
  const testing::AnalyticTrajectory traj;
  const ImuNoise noise = testing::imuNoise(0.05, 0.005, 0.01, 1e-3);
  const Vec3 ba(0.05, -0.03, 0.08), bg(0.01, 0.005, -0.008);
  const double times[3] = {0.2, 0.6, 1.0};
  std::mt19937 rng(5);
  auto manifold = std::make_shared<PoseManifold>();
  std::vector<std::vector<double>> pose(3, std::vector<double>(7)), sb(3, std::vector<double>(9));
  for (int k = 0; k < 3; ++k) {
    storePose(traj.position(times[k]), traj.rotation(times[k]), pose[k].data());
    Vec9 s;
    s << traj.velocity(times[k]), ba, bg;
    Eigen::Map<Vec9>(sb[k].data()) = s;
  }
  std::vector<std::shared_ptr<ImuFactor>> imu;
  for (int k = 0; k < 2; ++k) {
    imu.push_back(std::make_shared<ImuFactor>(
        testing::preintegrate(traj, times[k], times[k + 1] - times[k], 200.0, ba, bg, Vec3::Zero(), Vec3::Zero(),
                              noise, &rng),
        traj.gravity));
  }
  // Priors: keyframe 0 (pose + speed-bias, 15) and the position of keyframe 2, both offset.
  Eigen::Matrix<double, 15, 15> info0 = Eigen::Matrix<double, 15, 15>::Identity() * 1e4;
  info0.block<3, 3>(12, 12) *= 10.0;
  pose[0][0] += 0.02;
  auto prior0 = std::make_shared<MarginalizationFactor>(
      gaussianPrior({{pose[0].data(), 7, 0, 0, manifold, {}}, {sb[0].data(), 9, 0, 0, nullptr, {}}}, info0));
  pose[0][0] -= 0.02;
  Eigen::Matrix<double, 6, 6> info2 = Eigen::Matrix<double, 6, 6>::Zero();
  info2.block<3, 3>(0, 0) = Mat3::Identity() * 1e3;
  pose[2][1] -= 0.05;
  auto prior2 = std::make_shared<MarginalizationFactor>(gaussianPrior({{pose[2].data(), 7, 0, 0, manifold, {}}}, info2));
  pose[2][1] += 0.05;

  ceres::Problem full(notOwning());
  full.AddResidualBlock(prior0.get(), nullptr, {pose[0].data(), sb[0].data()});
  full.AddResidualBlock(prior2.get(), nullptr, {pose[2].data()});
  for (int k = 0; k < 2; ++k) {
    full.AddResidualBlock(imu[k].get(), nullptr, {pose[k].data(), sb[k].data(), pose[k + 1].data(), sb[k + 1].data()});
  }
  for (auto& p : pose) full.SetManifold(p.data(), manifold.get());
  const ceres::Solver::Summary s_full = solve(full);
  ASSERT_TRUE(s_full.IsSolutionUsable()) << s_full.FullReport();
  EXPECT_GT(s_full.final_cost, 1e-3);  // the priors disagree with the IMU: a real trade-off

  const std::vector<double*> all = {pose[0].data(), sb[0].data(), pose[1].data(), sb[1].data(), pose[2].data(), sb[2].data()};
  const Eigen::MatrixXd H_full = gaussNewtonHessian(full, all);  // 45 x 45, keyframe 0 first
  const Eigen::MatrixXd H_marginal = H_full.bottomRightCorner(30, 30) - H_full.bottomLeftCorner(30, 15) *
                                                                          H_full.topLeftCorner(15, 15).inverse() *
                                                                          H_full.topRightCorner(15, 30);
  const auto optimum = pose;
  const auto optimum_sb = sb;

  Marginalization marg;
  marg.setManifold(pose[0].data(), manifold);
  marg.setManifold(pose[1].data(), manifold);
  marg.addResidualBlock(prior0, nullptr, {pose[0].data(), sb[0].data()}, {0, 1});
  marg.addResidualBlock(imu[0], nullptr, {pose[0].data(), sb[0].data(), pose[1].data(), sb[1].data()}, {0, 1});
  MarginalizationFactor window_prior(marg.marginalize());
  ASSERT_EQ(window_prior.prior().blocks.size(), 2u);

  ceres::Problem reduced(notOwning());
  reduced.AddResidualBlock(&window_prior, nullptr, window_prior.prior().addresses());
  reduced.AddResidualBlock(prior2.get(), nullptr, {pose[2].data()});
  reduced.AddResidualBlock(imu[1].get(), nullptr, {pose[1].data(), sb[1].data(), pose[2].data(), sb[2].data()});
  for (int k = 1; k < 3; ++k) reduced.SetManifold(pose[k].data(), manifold.get());
  const std::vector<double*> kept = {pose[1].data(), sb[1].data(), pose[2].data(), sb[2].data()};
  const Eigen::MatrixXd H_reduced = gaussNewtonHessian(reduced, kept);
  EXPECT_LT((H_reduced - H_marginal).norm(), 1e-6 * H_marginal.norm());

  // From a perturbed start the reduced problem returns to the full problem's optimum.
  const double kick[6] = {0.05, -0.04, 0.03, 0.02, -0.03, 0.04};
  for (int k = 1; k < 3; ++k) {
    std::vector<double> moved(7);
    manifold->Plus(pose[k].data(), kick, moved.data());
    pose[k] = moved;
    for (double& v : sb[k]) v += 0.01;
  }
  const ceres::Solver::Summary s_reduced = solve(reduced);
  ASSERT_TRUE(s_reduced.IsSolutionUsable()) << s_reduced.FullReport();
  for (int k = 1; k < 3; ++k) {
    std::vector<double> d(6);
    manifold->Minus(pose[k].data(), optimum[k].data(), d.data());
    EXPECT_LT(Eigen::Map<Eigen::VectorXd>(d.data(), 6).norm(), 1e-7) << "keyframe " << k;
    EXPECT_LT((Eigen::Map<Vec9>(sb[k].data()) - Eigen::Map<const Vec9>(optimum_sb[k].data())).norm(), 1e-7);
  }
}

}  // namespace
}  // namespace lviq
