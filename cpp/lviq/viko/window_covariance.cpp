#include "lviq/viko/window_covariance.hpp"

#include <Eigen/Cholesky>
#include <algorithm>

#include "lviq/viko/composed_pose_factor.hpp"
#include "lviq/viko/gauss_newton_system.hpp"
#include "lviq/viko/pose_manifold.hpp"

namespace lviq {

std::vector<int> windowStateIndices(int cameras) {
  using I = StateIndex;
  std::vector<int> blocks = {I::kP, I::kR, I::kV, I::kBa, I::kBg};
  if (cameras >= 1) blocks.insert(blocks.end(), {I::kTCam0, I::kRCam0});
  if (cameras >= 2) blocks.insert(blocks.end(), {I::kTCam1, I::kRCam1});
  std::vector<int> idx;
  for (int b : blocks) {
    for (int k = 0; k < 3; ++k) idx.push_back(b + k);
  }
  return idx;
}

Eigen::MatrixXd selectBlock(const StateCovariance& P, const std::vector<int>& rows, const std::vector<int>& cols) {
  Eigen::MatrixXd out(rows.size(), cols.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    for (size_t j = 0; j < cols.size(); ++j) out(i, j) = P(rows[i], cols[j]);
  }
  return out;
}

StateCovariance conditionedCovariance(const StateCovariance& P_prior, const std::vector<int>& idx,
                                      const Eigen::MatrixXd& P_u, const Eigen::MatrixXd& C) {
  std::vector<int> other;
  for (int i = 0; i < StateIndex::kDim; ++i) {
    if (std::find(idx.begin(), idx.end(), i) == idx.end()) other.push_back(i);
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(P_u);
  const Eigen::MatrixXd B = selectBlock(P_prior, idx, other);
  const Eigen::MatrixXd AinvB = llt.solve(B);
  const Eigen::MatrixXd P_uo = C * AinvB;
  const Eigen::MatrixXd P_oo = selectBlock(P_prior, other, other) - AinvB.transpose() * (P_u - C) * AinvB;
  StateCovariance P = StateCovariance::Zero();
  for (size_t i = 0; i < idx.size(); ++i) {
    for (size_t j = 0; j < idx.size(); ++j) P(idx[i], idx[j]) = C(i, j);
    for (size_t j = 0; j < other.size(); ++j) P(idx[i], other[j]) = P(other[j], idx[i]) = P_uo(i, j);
  }
  for (size_t i = 0; i < other.size(); ++i) {
    for (size_t j = 0; j < other.size(); ++j) P(other[i], other[j]) = P_oo(i, j);
  }
  return 0.5 * (P + P.transpose());
}

bool newestFrameCovariance(const WindowFactors& f, int cameras, Eigen::MatrixXd* cov) {
  // The window's system at the solution on the tangent spaces (robust losses applied), the
  // inverse depths as diagonal blocks (each residual touches at most one) eliminated by
  // division (Schur complement); the frames (p, θ, v, ba, bg) in window order, then the extrinsics when they
  // are estimated (held fixed otherwise), so the newest frame's blocks come last.
  using Kind = GaussNewtonSystem::Kind;
  const PoseManifold manifold;
  GaussNewtonSystem system;
  const int n = f.window->numFrames();
  for (int k = 0; k < n; ++k) {
    const SlidingWindow::Frame& frame = f.window->frame(k);
    system.addBlock(frame.pose.data(), 7, &manifold, Kind::kDense);
    system.addBlock(frame.speed_bias.data(), 9, nullptr, Kind::kDense);
  }
  system.addBlock(f.T_b_cl, 7, &manifold, cameras >= 1 ? Kind::kDense : Kind::kConstant);
  system.addBlock(f.T_cl_cr, 7, &manifold, cameras >= 2 ? Kind::kDense : Kind::kConstant);
  for (double* l : f.features->inverseDepthBlocks()) system.addBlock(l, 1, nullptr, Kind::kDiagonal);

  auto add = [&](const WindowFactor& w) { system.addFactor(*w.cost, w.loss.get(), w.blocks.data()); };
  for (int k = 1; k < n; ++k) {
    const ComposedFactor imu = f.window->imuFactor(k);
    system.addFactor(*imu.cost, nullptr, imu.stored.data());
  }
  if (const auto& prior = f.window->marginalizationPrior()) {
    const MarginalizationFactor factor(prior);
    system.addFactor(factor, nullptr, prior->addresses().data());
  }
  if (f.filter_factors) std::for_each(f.filter_factors->begin(), f.filter_factors->end(), add);
  f.features->forEachFactor(add);
  if (f.feet) f.feet->forEachFactor(add);

  Eigen::MatrixXd S;
  Eigen::VectorXd s;
  system.eliminateDiagonal(1e-12, &S, &s);
  const Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) return false;
  // The kept blocks are the last m of S = L Lᵀ: their block of S⁻¹ is (L_mm L_mmᵀ)⁻¹, L_mm the
  // trailing diagonal block of L (its rows of L⁻¹ are zero left of it).
  const int m = 15 + 6 * cameras;
  const Eigen::MatrixXd L_mm = llt.matrixLLT().bottomRightCorner(m, m).triangularView<Eigen::Lower>();
  Eigen::MatrixXd L_inv = Eigen::MatrixXd::Identity(m, m);
  L_mm.triangularView<Eigen::Lower>().solveInPlace(L_inv);
  const Eigen::MatrixXd C = L_inv.transpose() * L_inv;

  // From the window's blocks to the filter's: T_w_b = T_w_cl·T_b_cl⁻¹, T_b_cr = T_b_cl·T_cl_cr.
  const Pose T_w_cl = readPose(f.window->frame(n - 1).pose.data());
  const Pose T_b_cl = readPose(f.T_b_cl), T_cl_cr = readPose(f.T_cl_cr);
  const CompositionJacobians body = compositionJacobians(T_w_cl, T_b_cl, true);
  const CompositionJacobians right = compositionJacobians(T_b_cl, T_cl_cr, false);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(cameras == 0 ? 15 : 27, m);
  J.topLeftCorner<6, 6>() = body.a;
  J.block<9, 9>(6, 6).setIdentity();
  if (cameras >= 1) {
    J.block<6, 6>(0, 15) = body.b;
    J.block<6, 6>(15, 15).setIdentity();
    J.block<6, 6>(21, 15) = right.a;
  }
  if (cameras >= 2) J.block<6, 6>(21, 21) = right.b;
  *cov = J * C * J.transpose();
  return cov->allFinite();
}

}  // namespace lviq
