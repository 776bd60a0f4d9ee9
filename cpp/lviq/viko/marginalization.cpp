#include "lviq/viko/marginalization.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

#include "lviq/viko/gauss_newton_system.hpp"
#include "lviq/viko/pose_manifold.hpp"

namespace lviq {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Pseudo-inverse of a symmetric positive semi-definite matrix.
Eigen::MatrixXd pseudoInverse(const Eigen::MatrixXd& A, double threshold) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (A + A.transpose()));
  const Eigen::VectorXd s = es.eigenvalues();
  const Eigen::VectorXd s_inv = (s.array() > threshold).select(s.array().inverse(), 0.0);
  return es.eigenvectors() * s_inv.asDiagonal() * es.eigenvectors().transpose();
}

// J0ᵀJ0 = H*, J0ᵀr0 = g*, where the directions of H* with an eigenvalue at or below the
// threshold carry nothing (the null space of H* has no information) and g*'s part along them
// is dropped: H* = V S Vᵀ ⇒ J0 = S^½ Vᵀ, r0 = S^-½ Vᵀ g*. When no eigenvalue is that small
// (H* − threshold·I is positive definite: one Cholesky tells) nothing is dropped and any
// square root does: J0 = Lᵀ, r0 = L⁻¹ g* from H* = L Lᵀ, a few times cheaper than the
// eigen-decomposition for the window's ~150 dimensions.
void factorize(MarginalizationPrior& prior, double threshold) {
  const Eigen::Index n = prior.H.rows();
  if (n > 0) {
    Eigen::MatrixXd shifted = prior.H;
    shifted.diagonal().array() -= threshold;
    if (Eigen::LLT<Eigen::MatrixXd>(shifted).info() == Eigen::Success) {
      const Eigen::LLT<Eigen::MatrixXd> llt(prior.H);
      if (llt.info() == Eigen::Success) {
        prior.J0 = llt.matrixU();
        prior.r0 = llt.matrixL().solve(prior.g);
        prior.J0tJ0 = prior.H;  // L Lᵀ
        prior.J0tr0 = prior.g;
        return;
      }
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(prior.H);
  std::vector<int> kept;
  for (int i = 0; i < es.eigenvalues().size(); ++i) {
    if (es.eigenvalues()[i] > threshold) kept.push_back(i);
  }
  const int rank = static_cast<int>(kept.size());
  prior.J0.resize(rank, n);
  prior.r0.resize(rank);
  for (int i = 0; i < rank; ++i) {
    const double s = es.eigenvalues()[kept[i]];
    const Eigen::VectorXd v = es.eigenvectors().col(kept[i]);
    prior.J0.row(i) = std::sqrt(s) * v.transpose();
    prior.r0[i] = v.dot(prior.g) / std::sqrt(s);
  }
  prior.J0tJ0 = prior.J0.transpose() * prior.J0;
  prior.J0tr0 = prior.J0.transpose() * prior.r0;
}

}  // namespace

Eigen::MatrixXd minusOfPlusJacobian(const ceres::Manifold& m, const double* x, const double* x0) {
  if (dynamic_cast<const PoseManifold*>(&m)) {
    // Minus(x ⊞ δ, x0) = (p + δp − p0, Log(R0ᵀ R Exp(δθ))): ∂/∂δθ = Jr⁻¹(Log(R0ᵀR)).
    const PoseBlock a(x0), b(x);
    Eigen::MatrixXd D = Eigen::MatrixXd::Identity(6, 6);
    D.bottomRightCorner<3, 3>() = so3::rightJacobianInverse(so3::Log(a.R.transpose() * b.R));
    return D;
  }
  // Any other manifold: central differences through its own Plus and Minus (the step keeps
  // the error near 1e-9, far below what matters to a Gauss–Newton step).
  const int n = m.TangentSize();
  constexpr double h = 1e-6;
  Eigen::MatrixXd D(n, n);
  std::vector<double> xp(m.AmbientSize()), xm(m.AmbientSize());
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(n), dp(n), dm(n);
  for (int k = 0; k < n; ++k) {
    delta[k] = h;
    m.Plus(x, delta.data(), xp.data());
    delta[k] = -h;
    m.Plus(x, delta.data(), xm.data());
    delta[k] = 0.0;
    m.Minus(xp.data(), x0, dp.data());
    m.Minus(xm.data(), x0, dm.data());
    D.col(k) = (dp - dm) / (2 * h);
  }
  return D;
}

std::shared_ptr<MarginalizationPrior> gaussianPrior(std::vector<MarginalizationPrior::Block> blocks,
                                                    const Eigen::MatrixXd& information, double eigenvalue_threshold) {
  return quadraticFactor(std::move(blocks), information, Eigen::VectorXd::Zero(information.rows()),
                         eigenvalue_threshold);
}

std::shared_ptr<MarginalizationPrior> quadraticFactor(std::vector<MarginalizationPrior::Block> blocks,
                                                      const Eigen::MatrixXd& information,
                                                      const Eigen::VectorXd& gradient, double eigenvalue_threshold) {
  auto prior = std::make_shared<MarginalizationPrior>();
  int n = 0;
  for (auto& b : blocks) {
    if (b.address == nullptr || b.ambient_size <= 0) throw std::invalid_argument("quadraticFactor: bad block");
    b.tangent_size = b.manifold ? b.manifold->TangentSize() : b.ambient_size;
    b.tangent_offset = n;
    n += b.tangent_size;
    b.x0.assign(b.address, b.address + b.ambient_size);
  }
  if (information.rows() != n || information.cols() != n || gradient.size() != n) {
    throw std::invalid_argument("quadraticFactor: information or gradient size does not match the blocks' tangent sizes");
  }
  prior->blocks = std::move(blocks);
  prior->H = 0.5 * (information + information.transpose());
  prior->g = gradient;
  factorize(*prior, eigenvalue_threshold);
  return prior;
}

std::vector<double*> MarginalizationPrior::addresses() const {
  std::vector<double*> a;
  for (const Block& b : blocks) a.push_back(b.address);
  return a;
}

void Marginalization::addResidualBlock(std::shared_ptr<const ceres::CostFunction> cost,
                                       std::shared_ptr<const ceres::LossFunction> loss,
                                       std::vector<double*> blocks, std::vector<int> drop) {
  if (!cost || blocks.size() != cost->parameter_block_sizes().size()) {
    throw std::invalid_argument("Marginalization: the blocks do not match the cost function");
  }
  for (int d : drop) {
    if (d < 0 || d >= static_cast<int>(blocks.size())) throw std::invalid_argument("Marginalization: bad drop index");
  }
  residuals_.push_back({std::move(cost), std::move(loss), std::move(blocks), std::move(drop)});
}

void Marginalization::setManifold(const double* block, std::shared_ptr<const ceres::Manifold> manifold) {
  manifolds_[block] = std::move(manifold);
}

std::shared_ptr<MarginalizationPrior> Marginalization::marginalize(double eigenvalue_threshold) const {
  std::unordered_set<const double*> dropped;
  for (const Residual& res : residuals_) {
    for (int d : res.drop) dropped.insert(res.blocks[d]);
  }
  // The blocks in order of appearance, with their sizes and manifolds.
  struct Slot {
    int ambient;
    std::shared_ptr<const ceres::Manifold> manifold;
    bool diagonal = false;
  };
  std::unordered_map<const double*, Slot> slots;
  std::vector<double*> order_dropped, order_kept;
  for (const Residual& res : residuals_) {
    for (size_t k = 0; k < res.blocks.size(); ++k) {
      double* b = res.blocks[k];
      if (slots.count(b)) continue;
      const auto it = manifolds_.find(b);
      auto manifold = it == manifolds_.end() ? nullptr : it->second;
      const int ambient = res.cost->parameter_block_sizes()[k];
      const bool one_dimensional = dropped.count(b) && ambient == 1 && !manifold;
      slots[b] = {ambient, std::move(manifold), one_dimensional};
      (dropped.count(b) ? order_dropped : order_kept).push_back(b);
    }
  }
  if (order_kept.empty()) throw std::runtime_error("Marginalization: no parameter block is kept");
  // One-dimensional dropped blocks (inverse depths) that no residual couples with another are
  // eliminated by division (GaussNewtonSystem's diagonal blocks); coupled ones join the other
  // dropped blocks, eliminated by the pseudo-inverse (the same Schur complement: for a
  // positive semi-definite H it does not depend on the order).
  for (const Residual& res : residuals_) {
    int n_diagonal = 0;
    for (double* b : res.blocks) n_diagonal += slots[b].diagonal ? 1 : 0;
    if (n_diagonal < 2) continue;
    for (double* b : res.blocks) slots[b].diagonal = false;
  }
  GaussNewtonSystem system;
  int md = 0;  // dense dropped tangent dimensions, first
  for (double* b : order_dropped) {
    const Slot& s = slots[b];
    if (s.diagonal) continue;
    system.addBlock(b, s.ambient, s.manifold.get(), GaussNewtonSystem::Kind::kDense);
    md += s.manifold ? s.manifold->TangentSize() : s.ambient;
  }
  for (double* b : order_kept) system.addBlock(b, slots[b].ambient, slots[b].manifold.get(), GaussNewtonSystem::Kind::kDense);
  for (double* b : order_dropped) {
    if (slots[b].diagonal) system.addBlock(b, 1, nullptr, GaussNewtonSystem::Kind::kDiagonal);
  }
  for (const Residual& res : residuals_) {
    try {
      system.addFactor(*res.cost, res.loss.get(), res.blocks.data());
    } catch (const std::runtime_error&) {
      throw std::runtime_error("Marginalization: a residual block failed to evaluate");
    }
  }
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  system.eliminateDiagonal(eigenvalue_threshold, &H, &g);

  // Schur complement of the (remaining) dropped blocks.
  const int k = system.denseSize() - md;
  const Eigen::MatrixXd Hdd_inv =
      md > 0 ? pseudoInverse(H.topLeftCorner(md, md), eigenvalue_threshold) : Eigen::MatrixXd(0, 0);
  const Eigen::MatrixXd HkdHdd_inv = H.bottomLeftCorner(k, md) * Hdd_inv;
  auto prior = std::make_shared<MarginalizationPrior>();
  prior->H = H.bottomRightCorner(k, k);
  prior->H.noalias() -= HkdHdd_inv * H.topRightCorner(md, k);
  prior->H = 0.5 * (prior->H + prior->H.transpose());
  prior->g = g.tail(k);
  prior->g.noalias() -= HkdHdd_inv * g.head(md);

  factorize(*prior, eigenvalue_threshold);
  for (double* b : order_kept) {
    const Slot& s = slots[b];
    prior->blocks.push_back({b, s.ambient, s.manifold ? s.manifold->TangentSize() : s.ambient, system.offset(b) - md,
                             s.manifold, std::vector<double>(b, b + s.ambient)});
  }
  return prior;
}

MarginalizationFactor::MarginalizationFactor(std::shared_ptr<const MarginalizationPrior> prior)
    : prior_(std::move(prior)) {
  if (!prior_ || prior_->J0.rows() == 0) throw std::invalid_argument("MarginalizationFactor: empty prior");
  set_num_residuals(static_cast<int>(prior_->J0.rows()));
  for (const auto& b : prior_->blocks) mutable_parameter_block_sizes()->push_back(b.ambient_size);
}

bool MarginalizationFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const MarginalizationPrior& p = *prior_;
  const int rows = static_cast<int>(p.J0.rows());
  Eigen::VectorXd dx(p.J0.cols());
  for (size_t k = 0; k < p.blocks.size(); ++k) {
    const auto& b = p.blocks[k];
    if (b.manifold) {
      if (!b.manifold->Minus(parameters[k], b.x0.data(), dx.data() + b.tangent_offset)) return false;
    } else {
      for (int i = 0; i < b.ambient_size; ++i) dx[b.tangent_offset + i] = parameters[k][i] - b.x0[i];
    }
  }
  Eigen::Map<Eigen::VectorXd> r(residuals, rows);
  r = p.r0 + p.J0 * dx;
  if (jacobians == nullptr) return true;
  for (size_t k = 0; k < p.blocks.size(); ++k) {
    if (jacobians[k] == nullptr) continue;
    const auto& b = p.blocks[k];
    Eigen::Map<RowMatrix> J(jacobians[k], rows, b.ambient_size);
    const auto J_tangent = p.J0.middleCols(b.tangent_offset, b.tangent_size);
    if (b.manifold) {
      // Chain rule on the tangent, then lifted with MinusJacobian (MinusJacobian·PlusJacobian
      // = I, so Ceres' J·PlusJacobian gives back the tangent Jacobian).
      RowMatrix lift(b.tangent_size, b.ambient_size);
      if (!b.manifold->MinusJacobian(parameters[k], lift.data())) return false;
      const Eigen::MatrixXd D_lift = minusOfPlusJacobian(*b.manifold, parameters[k], b.x0.data()) * lift;
      J.noalias() = J_tangent * D_lift;
    } else {
      J = J_tangent;
    }
  }
  return true;
}

}  // namespace lviq
