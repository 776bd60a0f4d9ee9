#pragma once
// Marginalisation of the VIKO sliding window (VINS-Mono/Fusion style): the prior term
// ‖r_prior − H_prior X‖² of the paper's eq. 6. The residual blocks connected to the states
// that leave the window are linearised at the current estimate, their Gauss–Newton system
// (H, g) = Σ (JᵀJ, Jᵀr) is built on the tangent spaces, the dropped states are eliminated by
// the Schur complement,
//   H* = H_kk − H_kd H_dd⁺ H_dk,   g* = g_k − H_kd H_dd⁺ g_d,
// and the result is kept as a linear residual on the kept states,
//   r(x) = r0 + J0·(x ⊟ x0),   J0ᵀJ0 = H*,  J0ᵀr0 = g*,
// so that ½‖r(x)‖² = ½ δxᵀH*δx + g*ᵀδx + const reproduces the information of the factors it
// replaces. x ⊟ x0 uses the block's manifold (PoseManifold for poses), x − x0 otherwise.
#include <ceres/ceres.h>

#include <Eigen/Core>
#include <map>
#include <memory>
#include <vector>

namespace lviq {

/// The linearised prior on the kept parameter blocks, in the order of `blocks`.
struct MarginalizationPrior {
  struct Block {
    double* address = nullptr;  ///< where the window stores the block
    int ambient_size = 0;
    int tangent_size = 0;
    int tangent_offset = 0;     ///< columns of J0 / rows of H
    std::shared_ptr<const ceres::Manifold> manifold;  ///< null: Euclidean
    std::vector<double> x0;     ///< linearisation point
  };
  std::vector<Block> blocks;
  Eigen::MatrixXd H;   ///< H*, on the kept tangent spaces
  Eigen::VectorXd g;   ///< g*
  Eigen::MatrixXd J0;  ///< rank x tangent size
  Eigen::VectorXd r0;
  /// J0ᵀJ0 and J0ᵀr0: the information and gradient the residual carries (H* and g* without
  /// the directions below the eigenvalue threshold).
  Eigen::MatrixXd J0tJ0;
  Eigen::VectorXd J0tr0;
  std::vector<double*> addresses() const;
};

/// ∂(x ⊞ δ ⊟ x0)/∂δ at δ = 0, tangent x tangent: diag(I, Jr⁻¹(Log(R0ᵀR))) for PoseManifold,
/// central differences through Plus and Minus for any other manifold.
Eigen::MatrixXd minusOfPlusJacobian(const ceres::Manifold& m, const double* x, const double* x0);

/// A Gaussian prior N(x0, information⁻¹) on the blocks at the values they hold now (e.g. the
/// first window state with the filter's covariance): r = J0 (x ⊟ x0) with J0ᵀJ0 = information.
/// `blocks` gives address, ambient size and manifold; tangent offsets follow their order.
/// Throws std::invalid_argument if the information's size does not match the tangent sizes.
std::shared_ptr<MarginalizationPrior> gaussianPrior(std::vector<MarginalizationPrior::Block> blocks,
                                                    const Eigen::MatrixXd& information,
                                                    double eigenvalue_threshold = 1e-12);
/// The quadratic ½ δᵀ·information·δ + gradientᵀ·δ, δ = x ⊟ (the blocks' values now), as the
/// residual r = r0 + J0 δ (J0ᵀJ0 = information, J0ᵀr0 = gradient): e.g. a measurement known
/// only by the information it added to a filter and the shift it caused. Directions with an
/// eigenvalue below the threshold carry nothing, and the gradient's part along them is dropped.
/// Throws std::invalid_argument on sizes that do not match the blocks' tangent sizes.
std::shared_ptr<MarginalizationPrior> quadraticFactor(std::vector<MarginalizationPrior::Block> blocks,
                                                      const Eigen::MatrixXd& information,
                                                      const Eigen::VectorXd& gradient,
                                                      double eigenvalue_threshold);

/// Collects the residual blocks to marginalise and produces the prior.
class Marginalization {
 public:
  /// A residual block and the indices (into `blocks`) of the parameter blocks it drops.
  /// Blocks dropped by any residual are dropped everywhere. The cost and loss are shared with
  /// the problem they come from and only evaluated here.
  void addResidualBlock(std::shared_ptr<const ceres::CostFunction> cost,
                        std::shared_ptr<const ceres::LossFunction> loss, std::vector<double*> blocks,
                        std::vector<int> drop);
  /// The manifold of a parameter block (blocks without one are Euclidean).
  void setManifold(const double* block, std::shared_ptr<const ceres::Manifold> manifold);

  /// Linearises at the values the block addresses hold now and eliminates the dropped blocks.
  /// Eigenvalues below `eigenvalue_threshold` (of H_dd and of H*) are treated as zero.
  /// Throws std::runtime_error if a residual block fails to evaluate or nothing is kept.
  std::shared_ptr<MarginalizationPrior> marginalize(double eigenvalue_threshold = 1e-8) const;

 private:
  struct Residual {
    std::shared_ptr<const ceres::CostFunction> cost;
    std::shared_ptr<const ceres::LossFunction> loss;
    std::vector<double*> blocks;
    std::vector<int> drop;
  };
  std::vector<Residual> residuals_;
  std::map<const double*, std::shared_ptr<const ceres::Manifold>> manifolds_;
};

/// The prior as a Ceres cost function; its parameter blocks are prior->addresses() (or
/// blocks of the same sizes, in that order, if the window moved them).
class MarginalizationFactor final : public ceres::CostFunction {
 public:
  explicit MarginalizationFactor(std::shared_ptr<const MarginalizationPrior> prior);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  const MarginalizationPrior& prior() const { return *prior_; }

 private:
  std::shared_ptr<const MarginalizationPrior> prior_;
};

}  // namespace lviq
