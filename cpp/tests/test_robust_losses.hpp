#pragma once
// Robust losses for the tests of what linearises factors (the marginalisation, the
// Gauss-Newton system): the case Ceres' own losses do not cover.
#include <ceres/ceres.h>

namespace lviq::testing {

// rho(s) = s + s²/2: rho'' > 0, the case where the robust correction rescales the Jacobian
// along the residual (Huber and Cauchy have rho'' ≤ 0 and only scale by sqrt(rho')).
class QuadraticGrowthLoss final : public ceres::LossFunction {
 public:
  void Evaluate(double s, double rho[3]) const override {
    rho[0] = s + 0.5 * s * s;
    rho[1] = 1.0 + s;
    rho[2] = 1.0;
  }
};

}  // namespace lviq::testing
