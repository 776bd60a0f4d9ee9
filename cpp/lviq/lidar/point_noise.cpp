#include "lviq/lidar/point_noise.hpp"

namespace lviq {

Mat3 rangeBearingCovariance(const Vec3& p_sensor, const LidarNoise& noise) {
  const double r = p_sensor.norm();
  if (r < 1e-9) return noise.range_sigma * noise.range_sigma * Mat3::Identity();
  const Vec3 d = p_sensor / r;
  const Mat3 along = d * d.transpose();
  const double across_var = (r * noise.bearing_sigma) * (r * noise.bearing_sigma);
  return noise.range_sigma * noise.range_sigma * along + across_var * (Mat3::Identity() - along);
}

Mat3 worldPointCovariance(const Mat3& R, const Vec3& p, const Mat3& cov_p, const Mat3& cov_rot,
                          const Mat3& cov_pos) {
  Mat3 cov = poseUncertaintyCovariance(R, p, cov_rot, cov_pos);
  cov.noalias() += R * cov_p * R.transpose();
  return cov;
}

Mat3 poseUncertaintyCovariance(const Mat3& R, const Vec3& p, const Mat3& cov_rot, const Mat3& cov_pos) {
  // d(R·Exp(δθ)·p)/dδθ = −R [p]×.
  const Mat3 J_rot = R * so3::hat(p);
  Mat3 cov = cov_pos;
  cov.noalias() += J_rot * cov_rot * J_rot.transpose();
  return cov;
}

}  // namespace lviq
