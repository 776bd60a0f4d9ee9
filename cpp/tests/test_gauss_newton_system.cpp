#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <vector>

#include "lviq/viko/gauss_newton_system.hpp"
#include "lviq/viko/marginalization.hpp"
#include "lviq/viko/pose_manifold.hpp"
#include "test_robust_losses.hpp"

namespace lviq {
namespace {

// r = R(q)ᵀ (λ·a − p) − z on (pose 7 stored p, q xyzw; λ 1) or, without λ, R(q)ᵀ(a − p) − z;
// nonlinear in the rotation and λ, differentiated by Ceres' automatic differentiation on
// the stored coordinates.
struct PointFunctor {
  Eigen::Vector3d a, z;
  template <typename T>
  bool operator()(const T* pose, const T* lambda, T* residual) const {
    const Eigen::Matrix<T, 3, 1> p(pose[0], pose[1], pose[2]);
    const Eigen::Quaternion<T> q(pose[6], pose[3], pose[4], pose[5]);
    const Eigen::Matrix<T, 3, 1> x = q.normalized().conjugate() * (a.cast<T>() * lambda[0] - p);
    for (int i = 0; i < 3; ++i) residual[i] = x[i] - T(z[i]);
    return true;
  }
};
// r = A·(v, w) − z on two Euclidean blocks: v (3) and w (9).
struct LinearFunctor {
  Eigen::Matrix<double, 4, 12> A;
  Eigen::Vector4d z;
  template <typename T>
  bool operator()(const T* v, const T* w, T* residual) const {
    for (int i = 0; i < 4; ++i) {
      residual[i] = T(-z[i]);
      for (int j = 0; j < 3; ++j) residual[i] += T(A(i, j)) * v[j];
      for (int j = 0; j < 9; ++j) residual[i] += T(A(i, 3 + j)) * w[j];
    }
    return true;
  }
};
// r = R(q1)ᵀ(p2 − p1) − z between two poses.
struct RelativeFunctor {
  Eigen::Vector3d z;
  template <typename T>
  bool operator()(const T* x1, const T* x2, T* residual) const {
    const Eigen::Quaternion<T> q(x1[6], x1[3], x1[4], x1[5]);
    const Eigen::Matrix<T, 3, 1> d(x2[0] - x1[0], x2[1] - x1[1], x2[2] - x1[2]);
    const Eigen::Matrix<T, 3, 1> x = q.normalized().conjugate() * d;
    for (int i = 0; i < 3; ++i) residual[i] = x[i] - T(z[i]);
    return true;
  }
};

using testing::QuadraticGrowthLoss;

Eigen::Vector3d randomVector(std::mt19937& rng, double sigma = 1.0) {
  std::normal_distribution<double> n(0.0, sigma);
  return Eigen::Vector3d(n(rng), n(rng), n(rng));
}

// Every factor of the system against Ceres' own evaluation of the same problem (its CRS
// Jacobian on the tangent spaces, robust losses applied): H = JᵀJ and g = Jᵀr with the
// one-dimensional blocks eliminated by the Schur complement, a constant block held fixed, and a
// prior factor away from its linearisation point (which the system takes by its information).
TEST(GaussNewtonSystem, MatchesTheBruteForceSchurComplementOfCeresJacobian) {
  std::mt19937 rng(7);
  PoseManifold manifold;
  auto shared_manifold = std::make_shared<PoseManifold>();
  std::vector<std::vector<double>> poses(3, std::vector<double>(7));
  for (auto& x : poses) storePose(randomVector(rng), so3::Exp(randomVector(rng, 0.7)), x.data());
  std::vector<double> v = {0.3, -0.2, 0.9}, w(9);
  for (double& x : w) x = std::normal_distribution<double>(0.0, 1.0)(rng);
  std::vector<double> lambdas = {0.4, 0.7, 1.3, 0.25};

  // The prior on pose 1 and w, linearised elsewhere.
  Eigen::MatrixXd A = Eigen::MatrixXd::Random(15, 15);
  auto prior = gaussianPrior({{poses[1].data(), 7, 0, 0, shared_manifold, {}}, {w.data(), 9, 0, 0, nullptr, {}}},
                             A.transpose() * A + Eigen::MatrixXd::Identity(15, 15));
  const double kick[6] = {0.1, -0.05, 0.2, 0.3, -0.2, 0.15};
  std::vector<double> moved(7);
  manifold.Plus(poses[1].data(), kick, moved.data());
  poses[1] = moved;
  for (double& x : w) x += 0.05;

  struct Factor {
    std::unique_ptr<ceres::CostFunction> cost;
    std::unique_ptr<ceres::LossFunction> loss;
    std::vector<double*> blocks;
  };
  std::vector<Factor> factors;
  for (int f = 0; f < 8; ++f) {
    auto* functor = new PointFunctor{randomVector(rng), randomVector(rng, 0.5)};
    std::unique_ptr<ceres::LossFunction> loss;
    if (f % 3 == 1) loss = std::make_unique<ceres::HuberLoss>(0.3);
    if (f % 3 == 2) loss = std::make_unique<QuadraticGrowthLoss>();
    factors.push_back({std::make_unique<ceres::AutoDiffCostFunction<PointFunctor, 3, 7, 1>>(functor), std::move(loss),
                       {poses[f % 3].data(), &lambdas[f % 4]}});
  }
  factors.push_back({std::make_unique<ceres::AutoDiffCostFunction<RelativeFunctor, 3, 7, 7>>(
                         new RelativeFunctor{randomVector(rng)}),
                     std::make_unique<ceres::CauchyLoss>(0.5), {poses[0].data(), poses[2].data()}});
  std::vector<double> constant_pose(7);  // held fixed: no Jacobian, no columns
  storePose(randomVector(rng), so3::Exp(randomVector(rng)), constant_pose.data());
  factors.push_back({std::make_unique<ceres::AutoDiffCostFunction<RelativeFunctor, 3, 7, 7>>(
                         new RelativeFunctor{randomVector(rng)}),
                     nullptr, {constant_pose.data(), poses[2].data()}});
  LinearFunctor linear;
  linear.A = Eigen::Matrix<double, 4, 12>::Random();
  linear.z = Eigen::Vector4d::Random();
  factors.push_back({std::make_unique<ceres::AutoDiffCostFunction<LinearFunctor, 4, 3, 9>>(new LinearFunctor(linear)),
                     std::make_unique<ceres::HuberLoss>(0.1), {v.data(), w.data()}});
  factors.push_back({std::make_unique<MarginalizationFactor>(prior), nullptr, {poses[1].data(), w.data()}});

  // The system: dense v, poses, w; λ diagonal; constant_pose constant.
  GaussNewtonSystem system;
  using Kind = GaussNewtonSystem::Kind;
  system.addBlock(v.data(), 3, nullptr, Kind::kDense);
  for (auto& x : poses) system.addBlock(x.data(), 7, &manifold, Kind::kDense);
  system.addBlock(w.data(), 9, nullptr, Kind::kDense);
  system.addBlock(constant_pose.data(), 7, &manifold, Kind::kConstant);
  for (double& l : lambdas) system.addBlock(&l, 1, nullptr, Kind::kDiagonal);
  for (const Factor& f : factors) system.addFactor(*f.cost, f.loss.get(), f.blocks.data());
  ASSERT_EQ(system.denseSize(), 3 + 18 + 9);
  Eigen::MatrixXd S;
  Eigen::VectorXd s;
  system.eliminateDiagonal(0.0, &S, &s);

  // Brute force: Ceres' Jacobian over (dense blocks | λ), H = JᵀJ, Schur complement of λ.
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  for (const Factor& f : factors) problem.AddResidualBlock(f.cost.get(), f.loss.get(), f.blocks);
  for (auto& x : poses) problem.SetManifold(x.data(), &manifold);
  problem.SetManifold(constant_pose.data(), &manifold);
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = {v.data(), poses[0].data(), poses[1].data(), poses[2].data(), w.data()};
  for (double& l : lambdas) eo.parameter_blocks.push_back(&l);
  std::vector<double> residuals;
  ceres::CRSMatrix crs;
  ASSERT_TRUE(problem.Evaluate(eo, nullptr, &residuals, nullptr, &crs));
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int i = 0; i < crs.num_rows; ++i) {
    for (int k = crs.rows[i]; k < crs.rows[i + 1]; ++k) J(i, crs.cols[k]) = crs.values[k];
  }
  const Eigen::VectorXd r = Eigen::Map<const Eigen::VectorXd>(residuals.data(), residuals.size());
  const Eigen::MatrixXd H = J.transpose() * J;
  const Eigen::VectorXd g = J.transpose() * r;
  const int nx = 30, nl = 4;
  ASSERT_EQ(crs.num_cols, nx + nl);
  const Eigen::MatrixXd Hll_inv = H.bottomRightCorner(nl, nl).inverse();
  ASSERT_TRUE(H.bottomRightCorner(nl, nl).isDiagonal(1e-14 * H.norm()));
  const Eigen::MatrixXd S_ref = H.topLeftCorner(nx, nx) - H.topRightCorner(nx, nl) * Hll_inv * H.bottomLeftCorner(nl, nx);
  const Eigen::VectorXd s_ref = g.head(nx) - H.topRightCorner(nx, nl) * Hll_inv * g.tail(nl);
  EXPECT_LT((S - S_ref).norm(), 1e-10 * S_ref.norm()) << "S\n" << S << "\nreference\n" << S_ref;
  EXPECT_LT((s - s_ref).norm(), 1e-10 * s_ref.norm());
  EXPECT_GT(H.topRightCorner(nx, nl).norm(), 0.1);  // the λs do couple into the poses
  // The system's offsets are its registration order.
  EXPECT_EQ(system.offset(v.data()), 0);
  EXPECT_EQ(system.offset(poses[1].data()), 9);
  EXPECT_EQ(system.offset(w.data()), 21);
  EXPECT_THROW(system.offset(&lambdas[0]), std::invalid_argument);
}

// r = a − b on two one-dimensional blocks.
struct DifferenceFunctor {
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    r[0] = a[0] - b[0];
    return true;
  }
};

TEST(GaussNewtonSystem, RefusesUnknownBlocksAndFactorsOnTwoDiagonalBlocks) {
  std::vector<double> pose(7), l1 = {0.5}, l2 = {0.7}, l3 = {0.9};
  storePose(Vec3(1.0, 0.0, 0.0), Mat3::Identity(), pose.data());
  PoseManifold manifold;
  GaussNewtonSystem system;
  system.addBlock(pose.data(), 7, &manifold, GaussNewtonSystem::Kind::kDense);
  system.addBlock(l1.data(), 1, nullptr, GaussNewtonSystem::Kind::kDiagonal);
  system.addBlock(l2.data(), 1, nullptr, GaussNewtonSystem::Kind::kDiagonal);
  EXPECT_THROW(system.addBlock(pose.data(), 7, &manifold, GaussNewtonSystem::Kind::kDense), std::invalid_argument);
  EXPECT_THROW(system.addBlock(pose.data() + 1, 7, nullptr, GaussNewtonSystem::Kind::kDiagonal), std::invalid_argument);
  ceres::AutoDiffCostFunction<PointFunctor, 3, 7, 1> cost(new PointFunctor{Vec3(1, 2, 3), Vec3::Zero()});
  const double* unknown[] = {pose.data(), l3.data()};
  EXPECT_THROW(system.addFactor(cost, nullptr, unknown), std::invalid_argument);
  ceres::AutoDiffCostFunction<DifferenceFunctor, 1, 1, 1> coupling(new DifferenceFunctor);
  const double* both[] = {l1.data(), l2.data()};
  EXPECT_THROW(system.addFactor(coupling, nullptr, both), std::invalid_argument);
  const double* known[] = {pose.data(), l1.data()};
  system.addFactor(cost, nullptr, known);
  EXPECT_THROW(system.addBlock(l3.data(), 1, nullptr, GaussNewtonSystem::Kind::kDiagonal), std::logic_error);
}

// The prior's Jacobian of x ⊞ δ ⊟ x0: PoseManifold's closed form against central differences.
TEST(GaussNewtonSystem, MinusOfPlusJacobianOfPosesMatchesCentralDifferences) {
  PoseManifold manifold;
  std::vector<double> x0(7), x(7);
  storePose(Vec3(0.5, -1.0, 2.0), so3::Exp(Vec3(0.4, -0.9, 0.3)), x0.data());
  storePose(Vec3(0.7, -0.8, 1.5), so3::Exp(Vec3(1.1, 0.2, -0.5)), x.data());
  const Eigen::MatrixXd D = minusOfPlusJacobian(manifold, x.data(), x0.data());
  ASSERT_EQ(D.rows(), 6);
  constexpr double h = 1e-6;
  Eigen::MatrixXd numeric(6, 6);
  for (int k = 0; k < 6; ++k) {
    Eigen::Matrix<double, 6, 1> delta = Eigen::Matrix<double, 6, 1>::Zero();
    std::vector<double> xp(7), xm(7);
    delta[k] = h;
    manifold.Plus(x.data(), delta.data(), xp.data());
    delta[k] = -h;
    manifold.Plus(x.data(), delta.data(), xm.data());
    Eigen::Matrix<double, 6, 1> dp, dm;
    manifold.Minus(xp.data(), x0.data(), dp.data());
    manifold.Minus(xm.data(), x0.data(), dm.data());
    numeric.col(k) = (dp - dm) / (2 * h);
  }
  EXPECT_LT((D - numeric).cwiseAbs().maxCoeff(), 1e-8) << D << "\n" << numeric;
  EXPECT_GT((D - Eigen::MatrixXd::Identity(6, 6)).norm(), 0.1);  // far from x0: not the identity
}

// Both ways of taking the square root of the prior's information (Cholesky when it is positive
// definite, the eigen-decomposition otherwise) carry H and g, and say so in J0tJ0 and J0tr0.
TEST(GaussNewtonSystem, PriorSquareRootsCarryTheirInformation) {
  std::vector<double> x = {1.0, -2.0, 0.5};
  Eigen::Matrix3d definite;
  definite << 4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0;
  Eigen::Matrix3d semidefinite = Eigen::Matrix3d::Zero();
  semidefinite.topLeftCorner<2, 2>() << 4.0, 1.0, 1.0, 3.0;
  const Eigen::Vector3d g(0.8, -0.3, 5.0);
  for (const Eigen::Matrix3d& H : {definite, semidefinite}) {
    const auto q = quadraticFactor({{x.data(), 3, 0, 0, nullptr, {}}}, H, g, 1e-9);
    EXPECT_LT((q->J0.transpose() * q->J0 - H).norm(), 1e-12);
    EXPECT_LT((q->J0tJ0 - q->J0.transpose() * q->J0).norm(), 1e-12);
    EXPECT_LT((q->J0tr0 - q->J0.transpose() * q->r0).norm(), 1e-12);
  }
  EXPECT_EQ(quadraticFactor({{x.data(), 3, 0, 0, nullptr, {}}}, definite, g, 1e-9)->J0.rows(), 3);
  EXPECT_EQ(quadraticFactor({{x.data(), 3, 0, 0, nullptr, {}}}, semidefinite, g, 1e-9)->J0.rows(), 2);
  // An eigenvalue just above the threshold is kept, just below it is dropped, by either path.
  Eigen::Matrix3d small = definite;
  small(2, 2) = 0.0;
  small(2, 0) = small(0, 2) = small(2, 1) = small(1, 2) = 0.0;
  small(2, 2) = 2e-9;
  EXPECT_EQ(quadraticFactor({{x.data(), 3, 0, 0, nullptr, {}}}, small, g, 1e-9)->J0.rows(), 3);
  small(2, 2) = 0.5e-9;
  EXPECT_EQ(quadraticFactor({{x.data(), 3, 0, 0, nullptr, {}}}, small, g, 1e-9)->J0.rows(), 2);
}

}  // namespace
}  // namespace lviq
