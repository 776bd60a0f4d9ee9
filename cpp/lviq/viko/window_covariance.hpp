#pragma once
// The covariance VIKO hands back to the filter (Fig. 7): the marginal covariance of the newest
// frame from the window's Gauss–Newton system at the solution, and its embedding into the
// 35-dim filter covariance.
#include <Eigen/Core>
#include <vector>

#include "lviq/state/state.hpp"
#include "lviq/viko/feature_manager.hpp"
#include "lviq/viko/foot_factor.hpp"
#include "lviq/viko/sliding_window.hpp"

namespace lviq {

/// The factors of a window whose covariance is wanted: the window's own (IMU, marginalisation
/// prior), its features' and feet's, and the filter's priors on its frames.
struct WindowFactors {
  const SlidingWindow* window = nullptr;
  const FeatureManager* features = nullptr;
  const FootFactorManager* feet = nullptr;  ///< may be null (no legs)
  const std::vector<WindowFactor>* filter_factors = nullptr;
  double* T_b_cl = nullptr;   ///< the extrinsic blocks (7 each): the left camera's
  double* T_cl_cr = nullptr;  ///< and the stereo pair's
};

/// Covariance of the newest frame's body (δp, δθ), δv, δba, δbg [+ cam0 and cam1 (δt, δθ) when
/// `cameras` ≥ 1], in the order of windowStateIndices(cameras == 0 ? 0 : 2). `cameras`: the
/// extrinsics the window estimates, 0 none, 1 T_b_cl (the pair held rigid: cam1 moves with cam0),
/// 2 T_b_cl and T_cl_cr. J on the tangent spaces (robust losses applied), H = JᵀJ, the inverse
/// depths eliminated by the Schur complement, the other frames by inversion, and the window's
/// blocks (T_w_cl, T_b_cl, T_cl_cr) carried to the filter's (T_w_b, T_b_cl, T_b_cr) by their
/// Jacobian. False when the system is singular.
bool newestFrameCovariance(const WindowFactors& factors, int cameras, Eigen::MatrixXd* cov);

/// The window's tangent order of the newest frame (above) as indices of the 35-dim state.
std::vector<int> windowStateIndices(int cameras);

/// P(rows, cols).
Eigen::MatrixXd selectBlock(const StateCovariance& P, const std::vector<int>& rows, const std::vector<int>& cols);

/// The 35-dim covariance after the blocks `idx` were estimated with covariance C from a prior
/// whose covariance on them is P_u (= P_prior(idx, idx) as the window used it): C on idx, the
/// other blocks by Gaussian conditioning through the prior's correlations,
///   P_uo = C P_u⁻¹ B,  P_oo = P_oo⁰ − Bᵀ P_u⁻¹ (P_u − C) P_u⁻¹ B,  B = P_prior(idx, other).
StateCovariance conditionedCovariance(const StateCovariance& P_prior, const std::vector<int>& idx,
                                      const Eigen::MatrixXd& P_u, const Eigen::MatrixXd& C);

}  // namespace lviq
