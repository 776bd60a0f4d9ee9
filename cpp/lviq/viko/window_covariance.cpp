#include "lviq/viko/window_covariance.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <memory>
#include <stdexcept>
#include <utility>

#include "lviq/viko/imu_factor.hpp"
#include "lviq/viko/pose_manifold.hpp"

namespace lviq {

std::vector<int> windowStateIndices(bool with_extrinsics) {
  using I = StateIndex;
  std::vector<int> blocks = {I::kP, I::kR, I::kV, I::kBa, I::kBg};
  if (with_extrinsics) blocks.insert(blocks.end(), {I::kTCam0, I::kRCam0, I::kTCam1, I::kRCam1});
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

bool newestFrameCovariance(const WindowFactors& f, bool with_extrinsics, Eigen::MatrixXd* cov) {
  // The window's system at the solution: J on the tangent spaces (robust losses applied), H = JᵀJ.
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  PoseManifold manifold;
  std::vector<double*> columns = f.features->inverseDepthBlocks();  // λ first: H_λλ is diagonal
  const int n_lambda = static_cast<int>(columns.size());
  for (double* l : columns) problem.AddParameterBlock(l, 1);
  problem.AddParameterBlock(f.T_b_cl, 7, &manifold);
  problem.AddParameterBlock(f.T_b_cr, 7, &manifold);
  const int n = f.window->numFrames();
  std::vector<std::unique_ptr<ImuFactor>> imu;
  for (int k = 0; k < n; ++k) {
    auto& frame = const_cast<SlidingWindow::Frame&>(f.window->frame(k));
    problem.AddParameterBlock(frame.pose.data(), 7, &manifold);
    problem.AddParameterBlock(frame.speed_bias.data(), 9);
    columns.push_back(frame.pose.data());
    columns.push_back(frame.speed_bias.data());
    if (k == 0) continue;
    auto& prev = const_cast<SlidingWindow::Frame&>(f.window->frame(k - 1));
    imu.push_back(std::make_unique<ImuFactor>(frame.imu, f.window->config().gravity));
    problem.AddResidualBlock(imu.back().get(), nullptr, prev.pose.data(), prev.speed_bias.data(), frame.pose.data(),
                             frame.speed_bias.data());
  }
  if (with_extrinsics) {
    columns.push_back(f.T_b_cl);
    columns.push_back(f.T_b_cr);
  }
  std::unique_ptr<MarginalizationFactor> marginalization;
  if (const auto& prior = f.window->marginalizationPrior()) {
    marginalization = std::make_unique<MarginalizationFactor>(prior);
    problem.AddResidualBlock(marginalization.get(), nullptr, prior->addresses());
  }
  if (f.filter_factors) {
    for (const WindowFactor& w : *f.filter_factors) problem.AddResidualBlock(w.cost.get(), w.loss.get(), w.blocks);
  }
  for (const WindowFactor& w : f.features->factors()) problem.AddResidualBlock(w.cost.get(), w.loss.get(), w.blocks);
  if (f.feet) {
    for (const WindowFactor& w : f.feet->factors()) problem.AddResidualBlock(w.cost.get(), w.loss.get(), w.blocks);
  }

  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = columns;  // blocks not listed (constant extrinsics) are held fixed
  eo.num_threads = 1;
  ceres::CRSMatrix crs;
  if (!problem.Evaluate(eo, nullptr, nullptr, nullptr, &crs)) return false;
  // H = JᵀJ from the rows of J, in blocks: H_xx (upper triangle, row-major so that a row's
  // pairs are contiguous), H_λλ (diagonal: a row touches at most one λ) and H_λx (a row per λ).
  // A row holds a few dozen entries, so this costs Σ nnz² (no sparse-sparse product), and the
  // λs are then eliminated one by one on the few columns each one touches.
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const int n_x = crs.num_cols - n_lambda;
  RowMatrix Hxx = RowMatrix::Zero(n_x, n_x);
  RowMatrix Hlx = RowMatrix::Zero(n_lambda, n_x);
  Eigen::VectorXd Hll = Eigen::VectorXd::Zero(n_lambda);
  std::vector<std::pair<int, double>> row;  // (x column, value)
  for (int r = 0; r < crs.num_rows; ++r) {
    int lambda = -1;
    double v_lambda = 0.0;
    row.clear();
    for (int a = crs.rows[r]; a < crs.rows[r + 1]; ++a) {
      if (crs.values[a] == 0.0) continue;
      if (crs.cols[a] < n_lambda) {
        if (lambda >= 0) throw std::logic_error("newestFrameCovariance: a residual touches two inverse depths");
        lambda = crs.cols[a];
        v_lambda = crs.values[a];
      } else {
        row.emplace_back(crs.cols[a] - n_lambda, crs.values[a]);
      }
    }
    for (size_t a = 0; a < row.size(); ++a) {
      for (size_t b = a; b < row.size(); ++b) {
        const auto [i, j] = std::minmax(row[a].first, row[b].first);
        Hxx(i, j) += row[a].second * row[b].second;
      }
    }
    if (lambda < 0) continue;
    Hll[lambda] += v_lambda * v_lambda;
    for (const auto& [c, v] : row) Hlx(lambda, c) += v_lambda * v;
  }
  Eigen::MatrixXd S = Hxx.selfadjointView<Eigen::Upper>();
  // Eliminate the inverse depths (Schur complement on their diagonal block).
  std::vector<int> nz;
  for (int l = 0; l < n_lambda; ++l) {
    if (!(Hll[l] > 1e-12)) continue;
    nz.clear();
    for (int c = 0; c < n_x; ++c) {
      if (Hlx(l, c) != 0.0) nz.push_back(c);
    }
    const double d_inv = 1.0 / Hll[l];
    for (int j : nz) {
      const double hj = Hlx(l, j) * d_inv;
      for (int i : nz) S(i, j) -= Hlx(l, i) * hj;
    }
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) return false;
  std::vector<int> keep;
  for (int k = 0; k < 15; ++k) keep.push_back((n - 1) * 15 + k);  // newest pose (6) + speed-bias (9)
  if (with_extrinsics) {
    for (int k = 0; k < 12; ++k) keep.push_back(n * 15 + k);
  }
  // Only the kept columns of S⁻¹ are needed.
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(n_x, static_cast<Eigen::Index>(keep.size()));
  for (size_t j = 0; j < keep.size(); ++j) E(keep[j], static_cast<Eigen::Index>(j)) = 1.0;
  const Eigen::MatrixXd Sinv_cols = llt.solve(E);
  cov->resize(keep.size(), keep.size());
  for (size_t i = 0; i < keep.size(); ++i) {
    for (size_t j = 0; j < keep.size(); ++j) (*cov)(i, j) = Sinv_cols(keep[i], j);
  }
  return cov->allFinite();
}

}  // namespace lviq
