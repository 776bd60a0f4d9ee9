#pragma once
// The Gauss–Newton system of a set of factors on the tangent spaces of their parameter blocks,
// at the blocks' current values: H = Σ JᵀJ, g = Σ Jᵀr. The window's marginalisation prior
// (marginalization.hpp) and the covariance VIKO hands to the filter (window_covariance.hpp) are
// both built from it. Robust losses enter as Ceres' solver sees them (Triggs et al.'s
// correction); a prior factor (MarginalizationFactor, linear in x ⊟ x0) enters by its
// information, H_ab = D_aᵀ (J0ᵀJ0)_ab D_b with D = ∂(x ⊞ δ ⊟ x0)/∂δ, without forming J.
//
// Blocks are dense (H on them stored in full), diagonal (one-dimensional, Euclidean, no factor
// touching two of them, e.g. inverse depths: H on them is diagonal, kept apart and eliminated
// by division) or constant (no Jacobian, held at their values).
#include <ceres/ceres.h>

#include <Eigen/Core>
#include <unordered_map>
#include <vector>

#include "lviq/viko/marginalization.hpp"

namespace lviq {

/// One factor linearised on the tangent spaces of its blocks: r and J_k = ∂r/∂δ_k with
/// x_k ⊞ δ_k, the robust loss's correction applied (so that JᵀJ and Jᵀr are the Gauss–Newton
/// terms of the loss's second-order model, as Ceres' Corrector). Buffers are kept between
/// calls: no allocation once they have grown to the largest factor.
class FactorLinearizer {
 public:
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  struct Block {
    int ambient_size = 0;
    int tangent_size = 0;
    const double* plus_jacobian = nullptr;  ///< ambient x tangent, row-major; null: Euclidean
    /// plus_jacobian is [I₃ 0; 0 E] with E 4x3 (a pose, p ⊞ δp = p + δp): J·PlusJacobian is
    /// then taken as [J_p, J_q·E].
    bool pose_structure = false;
    bool wanted = true;                     ///< false: no Jacobian (a block held constant)
  };
  /// False if the cost function fails or returns a non-finite residual.
  bool linearize(const ceres::CostFunction& cost, const ceres::LossFunction* loss, double const* const* blocks,
                 const Block* const* block_info);
  int numResiduals() const { return rows_; }
  Eigen::Map<const Eigen::VectorXd> residual() const { return {residual_.data(), rows_}; }
  /// Rows x tangent size of block k (only for wanted blocks).
  Eigen::Map<const RowMatrix> jacobian(int k) const {
    return {tangent_.data() + tangent_offset_[k], rows_, tangent_size_[k]};
  }

 private:
  int rows_ = 0;
  std::vector<double> residual_, ambient_, tangent_;
  std::vector<int> tangent_offset_, tangent_size_;
  std::vector<double*> ambient_ptrs_;
};

/// H and g over the registered blocks (header comment).
class GaussNewtonSystem {
 public:
  enum class Kind { kDense, kDiagonal, kConstant };

  /// Registers a block at its current value (its PlusJacobian is taken now); dense blocks get
  /// consecutive tangent offsets in registration order. Register every block before the first
  /// factor. Throws std::invalid_argument on a block registered twice or a diagonal block that
  /// is not one-dimensional and Euclidean.
  void addBlock(const double* block, int ambient_size, const ceres::Manifold* manifold, Kind kind);
  /// Adds a factor on registered blocks. Throws std::invalid_argument on an unknown block or a
  /// factor on two diagonal blocks, std::runtime_error if it fails to evaluate.
  void addFactor(const ceres::CostFunction& cost, const ceres::LossFunction* loss, double const* const* blocks);

  int denseSize() const { return dense_size_; }
  /// The tangent offset of a dense block.
  int offset(const double* block) const;
  /// H on the dense blocks with the diagonal ones eliminated (Schur complement),
  ///   S = H_xx − Σ_l H_xl H_lx / H_ll,   s = g_x − Σ_l H_xl g_l / H_ll;
  /// a diagonal block with H_ll ≤ threshold carries nothing and is left out.
  void eliminateDiagonal(double threshold, Eigen::MatrixXd* S, Eigen::VectorXd* s) const;

 private:
  struct Slot {
    Kind kind = Kind::kDense;
    int index = 0;  ///< dense: tangent offset; diagonal: its row
    int block = 0;  ///< dense: block number (for the coupling bookkeeping)
    FactorLinearizer::Block info;
    const ceres::Manifold* manifold = nullptr;
    std::vector<double> plus_jacobian;
  };
  void ensureAllocated();
  void addPrior(const MarginalizationPrior& prior, double const* const* blocks);
  void addDenseProduct(const Slot& a, const Slot& b, const Eigen::Ref<const Eigen::MatrixXd>& block);

  std::unordered_map<const double*, Slot> slots_;
  int dense_size_ = 0, num_dense_blocks_ = 0, num_diagonal_ = 0;
  std::vector<int> dense_offsets_, dense_sizes_;  ///< per dense block
  bool allocated_ = false;
  Eigen::MatrixXd H_;                   ///< dense part (upper block triangle filled)
  Eigen::VectorXd g_;                   ///< dense part
  Eigen::VectorXd d_, g_diag_;          ///< H_ll and g_l of the diagonal blocks
  FactorLinearizer::RowMatrix C_;       ///< H_lx, a row per diagonal block
  std::vector<unsigned char> touched_;  ///< diagonal x dense block: whether C has entries there
  FactorLinearizer linearizer_;
  std::vector<const Slot*> factor_slots_;
  std::vector<const FactorLinearizer::Block*> factor_info_;
};

}  // namespace lviq
