#pragma once
// A factor written on poses that the window does not store, evaluated on the blocks it does.
// The window keeps each frame's left-camera pose T_w_cl and the extrinsics T_b_cl, T_cl_cr
// (stereo_reprojection_factor.hpp); the IMU, leg and filter factors are written on the body pose
// T_w_b = T_w_cl·T_b_cl⁻¹ and the right extrinsic T_b_cr = T_b_cl·T_cl_cr. ComposedPoseFactor
// hands such a factor the composed poses and carries its Jacobians back by the chain rule on
// the tangents (δp, δθ) of PoseManifold, so that the factor itself stays as written and tested.
#include <ceres/ceres.h>

#include <memory>
#include <variant>
#include <vector>

#include "lviq/math/se3.hpp"
#include "lviq/viko/pose_manifold.hpp"

namespace lviq {

/// Tangent Jacobians of C = A·B (right perturbations on all three, tangents (δp, δθ)):
/// ∂C/∂A = [[I, −R_A [t_B]×], [0, R_Bᵀ]].
Mat6 composeJacobianLeft(const Pose& A, const Pose& B);
/// ∂(A·B)/∂B = [[R_A, 0], [0, I]].
Mat6 composeJacobianRight(const Pose& A);
/// ∂(E⁻¹)/∂E = [[−R_Eᵀ, −[R_Eᵀ t_E]×], [0, −R_E]].
Mat6 inverseJacobian(const Pose& E);

/// ∂C/∂A and ∂C/∂B for C = A·B, or for C = A·B⁻¹ with invert_b (the two above, and the
/// inverse's through the chain rule).
struct CompositionJacobians {
  Mat6 a, b;
};
CompositionJacobians compositionJacobians(const Pose& A, const Pose& B, bool invert_b);

/// A pose block that is a composition of two stored pose blocks: a·b, or a·b⁻¹ with invert_b.
struct ComposedPose {
  double* a = nullptr;
  double* b = nullptr;
  bool invert_b = false;
};
/// A parameter block of the factor as written: a stored block, or a composed pose.
using FactorBlock = std::variant<double*, ComposedPose>;

/// The factor `inner` on `blocks` (one per inner parameter block, in its order), as a cost
/// function on stored blocks; `stored` receives those blocks, each once, in order of first
/// appearance. Composed poses must be 7-number PoseManifold poses of stored PoseManifold
/// blocks; a stored block that also enters a composition must be one too.
struct ComposedFactor {
  std::shared_ptr<ceres::CostFunction> cost;
  std::vector<double*> stored;
};
ComposedFactor composePoseBlocks(std::shared_ptr<const ceres::CostFunction> inner, const std::vector<FactorBlock>& blocks);

class ComposedPoseFactor final : public ceres::CostFunction {
 public:
  /// One entry per inner block: `a` (and `b` ≥ 0 for a composition) index the stored blocks.
  struct Source {
    int a = 0;
    int b = -1;
    bool invert_b = false;
  };
  ComposedPoseFactor(std::shared_ptr<const ceres::CostFunction> inner, std::vector<Source> sources,
                     std::vector<int> stored_sizes);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  std::shared_ptr<const ceres::CostFunction> inner_;
  std::vector<Source> sources_;
  std::vector<bool> tangent_;  ///< per stored block: its Jacobian is summed on the pose tangent
};

}  // namespace lviq
