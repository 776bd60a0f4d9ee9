#pragma once
// Costs that give nothing: zeroEvaluation() fills a cost's residuals and Jacobians with zeros
// (a factor with no say at this state), and SwitchableCost uses it to switch a factor off
// without removing it from the window: the filter prior of a frame that is no longer the
// newest (viko_module.hpp).
#include <ceres/ceres.h>

#include <algorithm>
#include <memory>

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

class SwitchableCost final : public ceres::CostFunction {
 public:
  SwitchableCost(std::shared_ptr<ceres::CostFunction> inner, std::shared_ptr<bool> active)
      : inner_(std::move(inner)), active_(std::move(active)) {
    set_num_residuals(inner_->num_residuals());
    *mutable_parameter_block_sizes() = inner_->parameter_block_sizes();
  }
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    return *active_ ? inner_->Evaluate(x, r, J) : zeroEvaluation(*this, r, J);
  }

 private:
  std::shared_ptr<ceres::CostFunction> inner_;
  std::shared_ptr<bool> active_;
};

}  // namespace lviq
