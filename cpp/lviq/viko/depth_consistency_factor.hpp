#pragma once
// The depth-consistency factor of eqs. 15-16: a feature's 3D point should follow the 3D-NDT
// cell (μ, Ω) of the LiDAR points in its superpixel (vision/superpixel_depth.hpp).
//
// Frame: the cell lives in the world frame (built from LIKO's registered scans), so
//   z = R_i u/λ + p_i − μ,
// with T_w_cl (R_i, p_i) the anchor frame's left camera pose (the window's block), which ties
// that pose and λ to the LiDAR map; the paper's z = f/λ − μ is this with the anchor camera's
// transform written out.
//
// Eq. 15 is Magnusson's NDT score s(z) = −a1·exp(−a2/2·zᵀΩ⁻¹z), which is largest at z = 0
// (a1 < 0): taken literally as a least-squares residual it would push features away from μ.
// The residual here has the same optimum and gradient direction as maximising s:
//   ‖r‖² = w_co·(s(0) − s(z)) = w_co·(−a1)·(1 − exp(−a2/2·m)),  m = zᵀΩ⁻¹z,
// written r = sqrt(w_co·(−a1)·(1 − e^{−a2 m/2})/m) · Lᵀz with LLᵀ = Ω⁻¹ (smooth at z = 0,
// bounded cost for outliers, as the NDT score is).
#include <ceres/ceres.h>

#include "lviq/viko/pose_manifold.hpp"

namespace lviq {

/// a1, a2 (a3 folded in) of eq. 16 from the bounding constants c1, c2.
struct NdtScoreConstants {
  double a1 = 0.0;
  double a2 = 0.0;
};
/// Throws std::invalid_argument unless c1, c2 > 0 give a1 < 0 < a2.
NdtScoreConstants ndtScoreConstants(double c1, double c2);

struct DepthConsistencyOptions {
  /// c1, c2 of eq. 16; the paper does not give them. These are PCL's NDT defaults for an
  /// outlier ratio of 0.55 and a 1 m cell: c1 = 10·(1 − 0.55), c2 = 0.55.
  double c1 = 4.5;
  double c2 = 0.55;
  double weight = 0.05;  ///< w_co of eq. 13 (the paper's value)
};

/// Residual 3, blocks: the anchor's left camera pose T_w_cl (7), λ (1).
class DepthConsistencyFactor final : public ceres::SizedCostFunction<3, 7, 1> {
 public:
  DepthConsistencyFactor(const Eigen::Vector2d& anchor, const Vec3& ndt_mean, const Mat3& ndt_information,
                         const DepthConsistencyOptions& options = {});
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  /// The weighted cost ‖r‖² at a world point (for tests and diagnostics).
  double cost(const Vec3& point_world) const;

 private:
  Vec3 anchor_;
  Vec3 mean_;
  Mat3 information_;
  Mat3 sqrt_information_t_;  // Lᵀ
  NdtScoreConstants constants_;
  double weight_;
};

}  // namespace lviq
