#include "lviq/viko/gauss_newton_system.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <typeinfo>

namespace lviq {
namespace {

using RowMatrix = FactorLinearizer::RowMatrix;
using OuterMap = Eigen::Map<Eigen::MatrixXd, 0, Eigen::OuterStride<>>;

// out (A x B, column-major with leading dimension ld) += Jaᵀ Jb for row-major Ja (rows x A),
// Jb (rows x B): with the sizes fixed, Eigen unrolls the small products (the window's factors
// are 1-4 rows on 6- and 9-dim blocks, and a dynamic-size product per block pair costs more in
// its set-up than in its arithmetic).
template <int R, int A, int B>
void addJtJFixed(const double* Ja, const double* Jb, int rows, double* out, int ld) {
  // (A one-column row-major matrix is a column vector, which Eigen wants column-major.)
  using MapA = Eigen::Map<const Eigen::Matrix<double, R, A, A == 1 ? Eigen::ColMajor : Eigen::RowMajor>>;
  using MapB = Eigen::Map<const Eigen::Matrix<double, R, B, B == 1 ? Eigen::ColMajor : Eigen::RowMajor>>;
  Eigen::Map<Eigen::Matrix<double, A, B>, 0, Eigen::OuterStride<>> H(out, A, B, Eigen::OuterStride<>(ld));
  H.noalias() += MapA(Ja, rows, A).transpose() * MapB(Jb, rows, B);
}

// J_tangent = J_ambient · PlusJacobian for a pose block whose PlusJacobian is [I₃ 0; 0 E]:
// [J_p, J_q·E], without the products with the zero blocks.
template <int R>
void poseToTangent(const double* ambient, const double* plus_jacobian, int rows, double* tangent) {
  using Stride = Eigen::OuterStride<>;
  Eigen::Map<Eigen::Matrix<double, R, 3, Eigen::RowMajor>, 0, Stride>(tangent, rows, 3, Stride(6)) =
      Eigen::Map<const Eigen::Matrix<double, R, 3, Eigen::RowMajor>, 0, Stride>(ambient, rows, 3, Stride(7));
  Eigen::Map<Eigen::Matrix<double, R, 3, Eigen::RowMajor>, 0, Stride>(tangent + 3, rows, 3, Stride(6)).noalias() =
      Eigen::Map<const Eigen::Matrix<double, R, 4, Eigen::RowMajor>, 0, Stride>(ambient + 3, rows, 4, Stride(7)) *
      Eigen::Map<const Eigen::Matrix<double, 4, 3, Eigen::RowMajor>, 0, Stride>(plus_jacobian + 21, 4, 3, Stride(6));
}

template <int A, int B>
void addJtJSized(const double* Ja, const double* Jb, int rows, double* out, int ld) {
  switch (rows) {
    case 1: return addJtJFixed<1, A, B>(Ja, Jb, rows, out, ld);
    case 2: return addJtJFixed<2, A, B>(Ja, Jb, rows, out, ld);
    case 3: return addJtJFixed<3, A, B>(Ja, Jb, rows, out, ld);
    case 4: return addJtJFixed<4, A, B>(Ja, Jb, rows, out, ld);
    default: return addJtJFixed<Eigen::Dynamic, A, B>(Ja, Jb, rows, out, ld);
  }
}

void addJtJ(const double* Ja, int a, const double* Jb, int b, int rows, double* out, int ld) {
  if (a == 6 && b == 6) return addJtJSized<6, 6>(Ja, Jb, rows, out, ld);
  if (a == 6 && b == 9) return addJtJSized<6, 9>(Ja, Jb, rows, out, ld);
  if (a == 9 && b == 6) return addJtJSized<9, 6>(Ja, Jb, rows, out, ld);
  if (a == 9 && b == 9) return addJtJSized<9, 9>(Ja, Jb, rows, out, ld);
  if (a == 1 && b == 6) return addJtJSized<1, 6>(Ja, Jb, rows, out, ld);
  if (a == 1 && b == 9) return addJtJSized<1, 9>(Ja, Jb, rows, out, ld);
  OuterMap H(out, a, b, Eigen::OuterStride<>(ld));
  H.noalias() += Eigen::Map<const RowMatrix>(Ja, rows, a).transpose() * Eigen::Map<const RowMatrix>(Jb, rows, b);
}

}  // namespace

bool FactorLinearizer::linearize(const ceres::CostFunction& cost, const ceres::LossFunction* loss,
                                 double const* const* blocks, const Block* const* block_info) {
  const int nb = static_cast<int>(cost.parameter_block_sizes().size());
  rows_ = cost.num_residuals();
  int ambient = 0, tangent = 0;
  tangent_offset_.resize(nb);
  tangent_size_.resize(nb);
  for (int k = 0; k < nb; ++k) {
    const Block& b = *block_info[k];
    tangent_offset_[k] = tangent;
    tangent_size_[k] = b.wanted ? b.tangent_size : 0;
    if (b.wanted) {
      tangent += rows_ * b.tangent_size;
      if (b.plus_jacobian) ambient += rows_ * b.ambient_size;
    }
  }
  if (static_cast<int>(residual_.size()) < rows_) residual_.resize(rows_);
  if (static_cast<int>(ambient_.size()) < ambient) ambient_.resize(ambient);
  if (static_cast<int>(tangent_.size()) < tangent) tangent_.resize(tangent);
  ambient_ptrs_.resize(nb);
  for (int k = 0, a = 0; k < nb; ++k) {
    const Block& b = *block_info[k];
    if (!b.wanted) {
      ambient_ptrs_[k] = nullptr;
    } else if (b.plus_jacobian) {
      ambient_ptrs_[k] = ambient_.data() + a;
      a += rows_ * b.ambient_size;
    } else {
      ambient_ptrs_[k] = tangent_.data() + tangent_offset_[k];  // Euclidean: the tangent is the ambient space
    }
  }
  if (!cost.Evaluate(blocks, residual_.data(), ambient_ptrs_.data())) return false;
  Eigen::Map<Eigen::VectorXd> r(residual_.data(), rows_);
  if (!r.allFinite()) return false;
  for (int k = 0; k < nb; ++k) {
    const Block& b = *block_info[k];
    if (!b.wanted || !b.plus_jacobian) continue;
    Eigen::Map<RowMatrix> J(tangent_.data() + tangent_offset_[k], rows_, b.tangent_size);
    if (b.pose_structure) {
      switch (rows_) {
        case 2: poseToTangent<2>(ambient_ptrs_[k], b.plus_jacobian, rows_, J.data()); break;
        case 3: poseToTangent<3>(ambient_ptrs_[k], b.plus_jacobian, rows_, J.data()); break;
        case 4: poseToTangent<4>(ambient_ptrs_[k], b.plus_jacobian, rows_, J.data()); break;
        default: poseToTangent<Eigen::Dynamic>(ambient_ptrs_[k], b.plus_jacobian, rows_, J.data());
      }
    } else {
      J.noalias() = Eigen::Map<const RowMatrix>(ambient_ptrs_[k], rows_, b.ambient_size) *
                    Eigen::Map<const RowMatrix>(b.plus_jacobian, b.ambient_size, b.tangent_size);
    }
  }
  if (loss) {
    // Scale residual and Jacobian so that their Gauss–Newton terms match the loss's
    // second-order model (Triggs et al., as Ceres' own Corrector does).
    const double sq = r.squaredNorm();
    double rho[3];
    loss->Evaluate(sq, rho);
    const double sqrt_rho1 = std::sqrt(std::max(rho[1], 0.0));
    double alpha = 0.0;
    if (sq > 0.0 && rho[2] > 0.0 && rho[1] > 0.0) alpha = 1.0 - std::sqrt(1.0 + 2.0 * sq * rho[2] / rho[1]);
    if (alpha == 0.0 && sqrt_rho1 == 1.0) return true;  // e.g. Huber's quadratic region: nothing to correct
    for (int k = 0; k < nb; ++k) {
      if (tangent_size_[k] == 0) continue;
      Eigen::Map<RowMatrix> J(tangent_.data() + tangent_offset_[k], rows_, tangent_size_[k]);
      if (alpha != 0.0) J -= (alpha / std::max(sq, 1e-300)) * r * (r.transpose() * J);
      J *= sqrt_rho1;
    }
    r *= sqrt_rho1 / (1.0 - alpha);
  }
  return true;
}

void GaussNewtonSystem::addBlock(const double* block, int ambient_size, const ceres::Manifold* manifold, Kind kind) {
  if (allocated_) throw std::logic_error("GaussNewtonSystem::addBlock: blocks come before factors");
  if (block == nullptr || ambient_size <= 0 || (manifold && manifold->AmbientSize() != ambient_size)) {
    throw std::invalid_argument("GaussNewtonSystem::addBlock: bad block");
  }
  if (kind == Kind::kDiagonal && (ambient_size != 1 || manifold)) {
    throw std::invalid_argument("GaussNewtonSystem::addBlock: a diagonal block is one-dimensional and Euclidean");
  }
  auto [it, inserted] = slots_.try_emplace(block);
  if (!inserted) throw std::invalid_argument("GaussNewtonSystem::addBlock: block registered twice");
  Slot& s = it->second;
  s.kind = kind;
  s.manifold = manifold;
  s.info.ambient_size = ambient_size;
  s.info.tangent_size = manifold ? manifold->TangentSize() : ambient_size;
  s.info.wanted = kind != Kind::kConstant;
  if (manifold && s.info.wanted) {
    s.plus_jacobian.resize(ambient_size * s.info.tangent_size);
    manifold->PlusJacobian(block, s.plus_jacobian.data());
    s.info.plus_jacobian = s.plus_jacobian.data();
    if (ambient_size == 7 && s.info.tangent_size == 6) {
      const Eigen::Map<const Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> P(s.plus_jacobian.data());
      s.info.pose_structure = P.topLeftCorner<3, 3>() == Eigen::Matrix3d::Identity() && P.topRightCorner<3, 3>().isZero(0.0) &&
                              P.bottomLeftCorner<4, 3>().isZero(0.0);
    }
  }
  if (kind == Kind::kDense) {
    s.index = dense_size_;
    s.block = num_dense_blocks_++;
    dense_offsets_.push_back(dense_size_);
    dense_sizes_.push_back(s.info.tangent_size);
    dense_size_ += s.info.tangent_size;
  } else if (kind == Kind::kDiagonal) {
    s.index = num_diagonal_++;
  }
}

int GaussNewtonSystem::offset(const double* block) const {
  const auto it = slots_.find(block);
  if (it == slots_.end() || it->second.kind != Kind::kDense) {
    throw std::invalid_argument("GaussNewtonSystem::offset: not a dense block");
  }
  return it->second.index;
}

void GaussNewtonSystem::ensureAllocated() {
  if (allocated_) return;
  allocated_ = true;
  H_ = Eigen::MatrixXd::Zero(dense_size_, dense_size_);
  g_ = Eigen::VectorXd::Zero(dense_size_);
  d_ = Eigen::VectorXd::Zero(num_diagonal_);
  g_diag_ = Eigen::VectorXd::Zero(num_diagonal_);
  C_ = FactorLinearizer::RowMatrix::Zero(num_diagonal_, dense_size_);
  touched_.assign(static_cast<size_t>(num_diagonal_) * num_dense_blocks_, 0);
}

// H_ab += block on the upper block triangle (block = the (a, b) term; transposed if b comes first).
void GaussNewtonSystem::addDenseProduct(const Slot& a, const Slot& b, const Eigen::Ref<const Eigen::MatrixXd>& block) {
  if (a.index <= b.index) {
    H_.block(a.index, b.index, a.info.tangent_size, b.info.tangent_size) += block;
  } else {
    H_.block(b.index, a.index, b.info.tangent_size, a.info.tangent_size) += block.transpose();
  }
}

void GaussNewtonSystem::addFactor(const ceres::CostFunction& cost, const ceres::LossFunction* loss,
                                  double const* const* blocks) {
  ensureAllocated();
  const size_t nb = cost.parameter_block_sizes().size();
  factor_slots_.resize(nb);
  factor_info_.resize(nb);
  const Slot* diagonal = nullptr;
  int diagonal_k = -1;
  for (size_t k = 0; k < nb; ++k) {
    const auto it = slots_.find(blocks[k]);
    if (it == slots_.end() || it->second.info.ambient_size != cost.parameter_block_sizes()[k]) {
      throw std::invalid_argument("GaussNewtonSystem::addFactor: a block is not registered (or has another size)");
    }
    factor_slots_[k] = &it->second;
    factor_info_[k] = &it->second.info;
    if (it->second.kind == Kind::kDiagonal) {
      if (diagonal) throw std::invalid_argument("GaussNewtonSystem::addFactor: a factor on two diagonal blocks");
      diagonal = &it->second;
      diagonal_k = static_cast<int>(k);
    }
  }
  if (!loss && !diagonal && typeid(cost) == typeid(MarginalizationFactor)) {  // final: no subclass to miss
    addPrior(static_cast<const MarginalizationFactor&>(cost).prior(), blocks);
    return;
  }
  if (!linearizer_.linearize(cost, loss, blocks, factor_info_.data())) {
    throw std::runtime_error("GaussNewtonSystem: a factor failed to evaluate");
  }
  const auto r = linearizer_.residual();
  const int rows = linearizer_.numResiduals();
  const int ld = static_cast<int>(H_.rows());
  for (size_t a = 0; a < nb; ++a) {
    const Slot& sa = *factor_slots_[a];
    if (sa.kind != Kind::kDense) continue;
    const int ta = sa.info.tangent_size;
    const double* Ja = linearizer_.jacobian(static_cast<int>(a)).data();
    // g_a += Ja^T r, as the 1 x ta product rᵀ Ja.
    addJtJ(r.data(), 1, Ja, ta, rows, g_.data() + sa.index, 1);
    for (size_t b = a; b < nb; ++b) {
      const Slot& sb = *factor_slots_[b];
      if (sb.kind != Kind::kDense) continue;
      const int tb = sb.info.tangent_size;
      const double* Jb = linearizer_.jacobian(static_cast<int>(b)).data();
      if (sa.index <= sb.index) {
        addJtJ(Ja, ta, Jb, tb, rows, H_.data() + sa.index + static_cast<Eigen::Index>(sb.index) * ld, ld);
      } else {
        addJtJ(Jb, tb, Ja, ta, rows, H_.data() + sb.index + static_cast<Eigen::Index>(sa.index) * ld, ld);
      }
    }
  }
  if (!diagonal) return;
  const double* jl = linearizer_.jacobian(diagonal_k).data();
  const int l = diagonal->index;
  for (int i = 0; i < rows; ++i) {
    d_[l] += jl[i] * jl[i];
    g_diag_[l] += jl[i] * r[i];
  }
  for (size_t b = 0; b < nb; ++b) {
    const Slot& sb = *factor_slots_[b];
    if (sb.kind != Kind::kDense) continue;
    // C_l,b += jlᵀ Jb (C is row-major: a 1 x tb row).
    addJtJ(jl, 1, linearizer_.jacobian(static_cast<int>(b)).data(), sb.info.tangent_size, rows,
           C_.data() + static_cast<Eigen::Index>(l) * C_.cols() + sb.index, 1);
    touched_[static_cast<size_t>(l) * num_dense_blocks_ + sb.block] = 1;
  }
}

// The prior r = r0 + J0 (x ⊟ x0) by its information: J = J0 D with D block-diagonal, so
// JᵀJ = Dᵀ (J0ᵀJ0) D and Jᵀr = Dᵀ (J0ᵀr0 + J0ᵀJ0 δ), δ = x ⊟ x0.
void GaussNewtonSystem::addPrior(const MarginalizationPrior& p, double const* const* blocks) {
  const size_t nb = p.blocks.size();
  const int n = static_cast<int>(p.J0tJ0.rows());
  Eigen::VectorXd delta(n);
  std::vector<Eigen::MatrixXd> D(nb);
  for (size_t k = 0; k < nb; ++k) {
    const auto& b = p.blocks[k];
    if (b.manifold) {
      if (!b.manifold->Minus(blocks[k], b.x0.data(), delta.data() + b.tangent_offset)) {
        throw std::runtime_error("GaussNewtonSystem: a prior's block failed to evaluate");
      }
      D[k] = minusOfPlusJacobian(*b.manifold, blocks[k], b.x0.data());
    } else {
      for (int i = 0; i < b.ambient_size; ++i) delta[b.tangent_offset + i] = blocks[k][i] - b.x0[i];
    }
  }
  const Eigen::VectorXd gradient = p.J0tr0 + p.J0tJ0 * delta;
  auto rightD = [&](size_t k, const Eigen::MatrixXd& M) -> Eigen::MatrixXd { return D[k].size() ? M * D[k] : M; };
  for (size_t a = 0; a < nb; ++a) {
    const Slot& sa = *factor_slots_[a];
    if (sa.kind != Kind::kDense) continue;
    const auto& ba = p.blocks[a];
    const auto ga = gradient.segment(ba.tangent_offset, ba.tangent_size);
    if (D[a].size()) {
      g_.segment(sa.index, sa.info.tangent_size).noalias() += D[a].transpose() * ga;
    } else {
      g_.segment(sa.index, sa.info.tangent_size) += ga;
    }
    for (size_t b = a; b < nb; ++b) {
      const Slot& sb = *factor_slots_[b];
      if (sb.kind != Kind::kDense) continue;
      const auto& bb = p.blocks[b];
      Eigen::MatrixXd block = rightD(b, p.J0tJ0.block(ba.tangent_offset, bb.tangent_offset, ba.tangent_size, bb.tangent_size));
      if (D[a].size()) block = D[a].transpose() * block;
      addDenseProduct(sa, sb, block);
    }
  }
}

void GaussNewtonSystem::eliminateDiagonal(double threshold, Eigen::MatrixXd* S, Eigen::VectorXd* s) const {
  if (!allocated_) {  // no factor added: nothing known about the blocks
    *S = Eigen::MatrixXd::Zero(dense_size_, dense_size_);
    *s = Eigen::VectorXd::Zero(dense_size_);
    return;
  }
  Eigen::MatrixXd& out = *S;
  out = H_;
  *s = g_;
  // Per diagonal block l, its row c of H_lx is non-zero on the few dense blocks it touches:
  // S −= cᵀ c / d and s −= cᵀ g_l / d block by block on the upper block triangle.
  const int ld = static_cast<int>(out.rows());
  std::vector<int> blocks;
  std::vector<double> v(dense_size_);  // −c / d on the touched blocks
  blocks.reserve(num_dense_blocks_);
  for (int l = 0; l < num_diagonal_; ++l) {
    if (!(d_[l] > threshold)) continue;
    blocks.clear();
    for (int b = 0; b < num_dense_blocks_; ++b) {
      if (touched_[static_cast<size_t>(l) * num_dense_blocks_ + b]) blocks.push_back(b);
    }
    const double d_inv = 1.0 / d_[l];
    const double* c = C_.data() + static_cast<Eigen::Index>(l) * C_.cols();
    for (int b : blocks) {
      for (int i = dense_offsets_[b]; i < dense_offsets_[b] + dense_sizes_[b]; ++i) {
        v[i] = -(c[i] * d_inv);
        (*s)[i] += v[i] * g_diag_[l];
      }
    }
    for (size_t i = 0; i < blocks.size(); ++i) {
      const int oi = dense_offsets_[blocks[i]], ni = dense_sizes_[blocks[i]];
      for (size_t j = i; j < blocks.size(); ++j) {
        const int oj = dense_offsets_[blocks[j]], nj = dense_sizes_[blocks[j]];
        addJtJ(c + oi, ni, v.data() + oj, nj, 1, out.data() + oi + static_cast<Eigen::Index>(oj) * ld, ld);
      }
    }
  }
  Eigen::MatrixXd full = out.selfadjointView<Eigen::Upper>();
  out.swap(full);
}

}  // namespace lviq
