#include "lviq/viko/depth_consistency_factor.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>

namespace lviq {
namespace {

// g(m) = (1 − e^{−k m})/m and g'(m); the series below x = k·m = 1e-3 avoids 0/0 at m = 0.
struct ScaleTerm {
  double g, dg;
};

ScaleTerm scaleTerm(double k, double m) {
  const double x = k * m;
  if (x < 1e-3) {
    return {k * (1.0 - x / 2.0 + x * x / 6.0 - x * x * x / 24.0 + x * x * x * x / 120.0),
            k * k * (-0.5 + x / 3.0 - x * x / 8.0 + x * x * x / 30.0)};
  }
  const double one_minus_exp = -std::expm1(-x);
  return {one_minus_exp / m, (x * std::exp(-x) - one_minus_exp) / (m * m)};
}

}  // namespace

NdtScoreConstants ndtScoreConstants(double c1, double c2) {
  if (!(c1 > 0.0) || !(c2 > 0.0)) throw std::invalid_argument("depth consistency: c1 and c2 must be positive");
  const double a3 = -std::log(c2);
  NdtScoreConstants k;
  k.a1 = -std::log(c1 + c2) - a3;
  const double ratio = (-std::log(c1 * std::exp(-0.5) + c2) - a3) / k.a1;
  k.a2 = -2.0 * std::log(ratio);
  if (!(k.a1 < 0.0) || !(k.a2 > 0.0) || !std::isfinite(k.a2)) {
    throw std::invalid_argument("depth consistency: c1, c2 do not give a bounded NDT score (need a1 < 0 < a2)");
  }
  return k;
}

DepthConsistencyFactor::DepthConsistencyFactor(const Eigen::Vector2d& anchor, const Vec3& ndt_mean,
                                               const Mat3& ndt_information, const DepthConsistencyOptions& options)
    : anchor_(anchor.homogeneous()), mean_(ndt_mean), information_(ndt_information),
      constants_(ndtScoreConstants(options.c1, options.c2)), weight_(options.weight) {
  const Eigen::LLT<Mat3> llt(information_);
  if (llt.info() != Eigen::Success) throw std::invalid_argument("depth consistency: NDT information is not positive definite");
  if (!(weight_ >= 0.0)) throw std::invalid_argument("depth consistency: weight must be non-negative");
  sqrt_information_t_ = llt.matrixU();  // Uᵀ U = Ω⁻¹, so ‖U z‖² = zᵀ Ω⁻¹ z
}

double DepthConsistencyFactor::cost(const Vec3& point_world) const {
  const Vec3 z = point_world - mean_;
  const double m = z.dot(information_ * z);
  return weight_ * (-constants_.a1) * -std::expm1(-0.5 * constants_.a2 * m);
}

bool DepthConsistencyFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const PoseBlock Ti(parameters[0]);
  const double lambda = parameters[1][0];
  const Vec3 p_c = anchor_ / lambda;
  const Vec3 z = Ti.R * p_c + Ti.p - mean_;
  const Vec3 y = sqrt_information_t_ * z;
  const double m = y.squaredNorm();
  const double scale = weight_ * (-constants_.a1);
  const ScaleTerm t = scaleTerm(0.5 * constants_.a2, m);
  const double s = std::sqrt(scale * t.g);
  Eigen::Map<Vec3> r(residuals);
  r = s * y;
  if (jacobians == nullptr) return true;
  if (s <= 0.0) {  // weight 0: the factor is inert
    for (int k = 0; k < 2; ++k) {
      if (jacobians[k] != nullptr) Eigen::Map<Eigen::VectorXd>(jacobians[k], 3 * (k == 0 ? 7 : 1)).setZero();
    }
    return true;
  }
  const double ds = scale * t.dg / (2.0 * s);
  const Mat3 dr_dz = (s * Mat3::Identity() + 2.0 * ds * y * y.transpose()) * sqrt_information_t_;
  if (jacobians[0] != nullptr) {
    Eigen::Matrix<double, 3, 6> J;
    J << dr_dz, -dr_dz * Ti.R * so3::hat(p_c);
    Eigen::Map<Eigen::Matrix<double, 3, 7, Eigen::RowMajor>> J0(jacobians[0]);
    J0 = liftPoseJacobian<3>(J, Ti.q);
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<Vec3> J1(jacobians[1]);
    J1 = -dr_dz * Ti.R * anchor_ / (lambda * lambda);
  }
  return true;
}

}  // namespace lviq
