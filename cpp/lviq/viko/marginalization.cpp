#include "lviq/viko/marginalization.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

namespace lviq {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// ∂(x ⊞ δ ⊟ x0)/∂δ at δ = 0 by central differences through the manifold's own Plus and
// Minus, so the prior's Jacobian is right for any manifold (for PoseManifold it is
// diag(I, Jr⁻¹(Log(R0ᵀR)))); the step keeps the error near 1e-9, far below what matters to
// a Gauss–Newton step.
Eigen::MatrixXd minusOfPlusJacobian(const ceres::Manifold& m, const double* x, const double* x0) {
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

// Pseudo-inverse of a symmetric positive semi-definite matrix.
Eigen::MatrixXd pseudoInverse(const Eigen::MatrixXd& A, double threshold) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (A + A.transpose()));
  const Eigen::VectorXd s = es.eigenvalues();
  const Eigen::VectorXd s_inv = (s.array() > threshold).select(s.array().inverse(), 0.0);
  return es.eigenvectors() * s_inv.asDiagonal() * es.eigenvectors().transpose();
}

// H* = V S Vᵀ  ⇒  J0 = S^½ Vᵀ, r0 = S^-½ Vᵀ g* (the null space of H* carries no information).
void factorize(MarginalizationPrior& prior, double threshold) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(prior.H);
  std::vector<int> kept;
  for (int i = 0; i < es.eigenvalues().size(); ++i) {
    if (es.eigenvalues()[i] > threshold) kept.push_back(i);
  }
  const int rank = static_cast<int>(kept.size());
  prior.J0.resize(rank, prior.H.cols());
  prior.r0.resize(rank);
  for (int i = 0; i < rank; ++i) {
    const double s = es.eigenvalues()[kept[i]];
    const Eigen::VectorXd v = es.eigenvectors().col(kept[i]);
    prior.J0.row(i) = std::sqrt(s) * v.transpose();
    prior.r0[i] = v.dot(prior.g) / std::sqrt(s);
  }
}

}  // namespace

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
  // Order the blocks: dropped ones first, then the kept ones in order of appearance.
  std::set<const double*> dropped;
  for (const Residual& res : residuals_) {
    for (int d : res.drop) dropped.insert(res.blocks[d]);
  }
  struct Slot {
    int ambient, tangent, offset;
    std::shared_ptr<const ceres::Manifold> manifold;
  };
  std::map<const double*, Slot> slots;
  std::vector<double*> order_dropped, order_kept;
  for (const Residual& res : residuals_) {
    for (size_t k = 0; k < res.blocks.size(); ++k) {
      double* b = res.blocks[k];
      if (slots.count(b)) continue;
      const auto it = manifolds_.find(b);
      const auto manifold = it == manifolds_.end() ? nullptr : it->second;
      const int ambient = res.cost->parameter_block_sizes()[k];
      slots[b] = {ambient, manifold ? manifold->TangentSize() : ambient, 0, manifold};
      (dropped.count(b) ? order_dropped : order_kept).push_back(b);
    }
  }
  if (order_kept.empty()) throw std::runtime_error("Marginalization: no parameter block is kept");
  // One-dimensional dropped blocks (inverse depths) first: when no residual couples two of
  // them, their block of H is diagonal and they are eliminated by division (below).
  std::stable_partition(order_dropped.begin(), order_dropped.end(), [&](double* b) { return slots[b].tangent == 1; });
  int n = 0;
  auto place = [&](double* b) {
    slots[b].offset = n;
    n += slots[b].tangent;
  };
  std::for_each(order_dropped.begin(), order_dropped.end(), place);
  const int m = n;  // dropped tangent dimensions come first
  std::for_each(order_kept.begin(), order_kept.end(), place);
  int m1 = static_cast<int>(std::count_if(order_dropped.begin(), order_dropped.end(),
                                          [&](double* b) { return slots[b].tangent == 1; }));

  // Gauss–Newton system on the tangent spaces.
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
  std::vector<const Slot*> res_slots;
  for (const Residual& res : residuals_) {
    const int nr = res.cost->num_residuals();
    const size_t nb = res.blocks.size();
    res_slots.clear();
    for (double* b : res.blocks) res_slots.push_back(&slots.at(b));
    Eigen::VectorXd r(nr);
    std::vector<RowMatrix> J_ambient(nb);
    std::vector<double*> jac_ptrs(nb);
    for (size_t k = 0; k < nb; ++k) {
      J_ambient[k].resize(nr, res_slots[k]->ambient);
      jac_ptrs[k] = J_ambient[k].data();
    }
    if (!res.cost->Evaluate(res.blocks.data(), r.data(), jac_ptrs.data()) || !r.allFinite()) {
      throw std::runtime_error("Marginalization: a residual block failed to evaluate");
    }
    std::vector<Eigen::MatrixXd> J(nb);
    for (size_t k = 0; k < nb; ++k) {
      const Slot& s = *res_slots[k];
      if (s.manifold) {
        RowMatrix plus_jacobian(s.ambient, s.tangent);
        s.manifold->PlusJacobian(res.blocks[k], plus_jacobian.data());
        J[k] = J_ambient[k] * plus_jacobian;
      } else {
        J[k] = J_ambient[k];
      }
    }
    if (res.loss) {
      // Robust loss: scale residual and Jacobian so that their Gauss–Newton terms match the
      // loss's second-order model (Triggs et al., as Ceres' own corrector does).
      const double sq = r.squaredNorm();
      double rho[3];
      res.loss->Evaluate(sq, rho);
      const double sqrt_rho1 = std::sqrt(std::max(rho[1], 0.0));
      double alpha = 0.0;
      if (sq > 0.0 && rho[2] > 0.0 && rho[1] > 0.0) alpha = 1.0 - std::sqrt(1.0 + 2.0 * sq * rho[2] / rho[1]);
      for (auto& Jk : J) Jk = sqrt_rho1 * (Jk - (alpha / std::max(sq, 1e-300)) * r * (r.transpose() * Jk));
      r *= sqrt_rho1 / (1.0 - alpha);
    }
    for (size_t a = 0; a < nb; ++a) {
      const Slot& sa = *res_slots[a];
      g.segment(sa.offset, sa.tangent).noalias() += J[a].transpose() * r;
      for (size_t b = 0; b < nb; ++b) {
        const Slot& sb = *res_slots[b];
        H.block(sa.offset, sb.offset, sa.tangent, sb.tangent).noalias() += J[a].transpose() * J[b];
      }
    }
  }

  // The leading one-dimensional dropped blocks, if H is diagonal on them, eliminated first:
  // H_dd's pseudo-inverse below then works on the few remaining dropped dimensions only (the
  // same Schur complement: for a positive semi-definite H it does not depend on the order).
  const Eigen::MatrixXd D = H.topLeftCorner(m1, m1);
  if (!D.isDiagonal(0.0)) m1 = 0;
  if (m1 > 0) {
    Eigen::VectorXd d_inv(m1);
    for (int i = 0; i < m1; ++i) d_inv[i] = H(i, i) > eigenvalue_threshold ? 1.0 / H(i, i) : 0.0;
    const int rest = n - m1;
    const Eigen::MatrixXd B = H.bottomLeftCorner(rest, m1) * d_inv.asDiagonal();
    Eigen::MatrixXd H_rest = H.bottomRightCorner(rest, rest);
    H_rest.noalias() -= B * H.topRightCorner(m1, rest);
    Eigen::VectorXd g_rest = g.tail(rest);
    g_rest.noalias() -= B * g.head(m1);
    H = std::move(H_rest);
    g = std::move(g_rest);
  }
  // Schur complement of the (remaining) dropped blocks.
  const int k = n - m;
  const int md = m - m1;
  const Eigen::MatrixXd Hdd_inv =
      md > 0 ? pseudoInverse(H.topLeftCorner(md, md), eigenvalue_threshold) : Eigen::MatrixXd(0, 0);
  const Eigen::MatrixXd Hkd = H.bottomLeftCorner(k, md);
  auto prior = std::make_shared<MarginalizationPrior>();
  prior->H = H.bottomRightCorner(k, k) - Hkd * Hdd_inv * Hkd.transpose();
  prior->H = 0.5 * (prior->H + prior->H.transpose());
  prior->g = g.tail(k) - Hkd * Hdd_inv * g.head(md);

  factorize(*prior, eigenvalue_threshold);
  for (double* b : order_kept) {
    const Slot& s = slots[b];
    prior->blocks.push_back({b, s.ambient, s.tangent, s.offset - m, s.manifold, std::vector<double>(b, b + s.ambient)});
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
    const Eigen::MatrixXd J_tangent = p.J0.middleCols(b.tangent_offset, b.tangent_size);
    if (b.manifold) {
      // Chain rule on the tangent, then lifted with MinusJacobian (MinusJacobian·PlusJacobian
      // = I, so Ceres' J·PlusJacobian gives back the tangent Jacobian).
      RowMatrix lift(b.tangent_size, b.ambient_size);
      if (!b.manifold->MinusJacobian(parameters[k], lift.data())) return false;
      J = J_tangent * minusOfPlusJacobian(*b.manifold, parameters[k], b.x0.data()) * lift;
    } else {
      J = J_tangent;
    }
  }
  return true;
}

}  // namespace lviq
