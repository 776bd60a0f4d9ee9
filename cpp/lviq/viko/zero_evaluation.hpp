#pragma once
// A cost that gives nothing: zeroEvaluation() fills a cost's residuals and Jacobians with
// zeros, for a factor with no say at this state (a point behind the camera).
#include <ceres/ceres.h>

#include <algorithm>
#include <vector>

namespace lviq {

/// Zero residuals and (requested) Jacobians of `cost`; returns true (a valid evaluation).
inline bool zeroEvaluation(const ceres::CostFunction& cost, double* residuals, double** jacobians) {
  const int n = cost.num_residuals();
  std::fill(residuals, residuals + n, 0.0);
  if (jacobians) {
    const std::vector<int32_t>& sizes = cost.parameter_block_sizes();
    for (size_t k = 0; k < sizes.size(); ++k) {
      if (jacobians[k]) std::fill(jacobians[k], jacobians[k] + n * sizes[k], 0.0);
    }
  }
  return true;
}

}  // namespace lviq
