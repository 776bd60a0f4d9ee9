#pragma once
// The preintegrated foot factor r_ν of eq. 12 for the VIKO window, on the body poses of two
// frames i and j. The foot states Ψ, s of eq. 2 enter through the leg kinematics at the frame
// times, Ψ = R Φ(q), s = p + R f(q) (docs/foot_preintegration.md §2), so the factor needs no
// extra window blocks; the joint-angle noise at i and j is added to the preintegration's
// covariance through the same kinematics. Residual r_νp, 3, whitened; blocks: pose_i, pose_j
// (7, PoseManifold), body poses (the manager puts it on a camera-frame window's blocks with
// SlidingWindow::bodyFrameFactor). With the foot states eliminated, r_νR = Log(ΔΨᵀ Φ_iᵀ R_iᵀ R_j Φ_j) would
// restate the gyroscope integration that the IMU factor already holds (with its bias estimated),
// so only the position part, the leg odometry, enters. The preintegration's linearisation
// point θ = (b_g, δv) is held (no first-order correction): a caller whose bias moves
// re-preintegrates.
#include <ceres/ceres.h>

#include <deque>
#include <functional>
#include <memory>
#include <vector>

#include "lviq/legs/foot_preintegration.hpp"
#include "lviq/legs/foot_residual.hpp"
#include "lviq/legs/leg_chain.hpp"
#include "lviq/legs/robot_model.hpp"
#include "lviq/math/se3.hpp"
#include "lviq/viko/feature_manager.hpp"
#include "lviq/viko/sliding_window.hpp"

namespace lviq {

/// The foot's pose in the world from the body pose and the leg kinematics, and its tangent
/// Jacobian ∂(δψ, δs)/∂(δp, δθ) of the body (right perturbations).
FootPose footPoseFromBody(const Pose& T_w_b, const FootKinematics& kin, Mat6* d_foot_d_body = nullptr);

class FootFactor final : public ceres::SizedCostFunction<3, 7, 7> {
 public:
  /// The covariance is evaluated at the body poses given (their current estimates). Throws
  /// std::invalid_argument if it is not positive definite. body_velocity_cov (body frame): of
  /// the error of the body velocity the preintegration was built from. That velocity is an
  /// estimate carried over the interval, so its error is one error for all samples, not noise
  /// per sample: it enters once, through ∂Δs/∂δv (as white noise per sample it would count
  /// for about 1/N of itself over N samples, and the factor would hold the estimate's velocity
  /// as if it were known).
  FootFactor(const FootPreintegration& pre, const FootKinematics& kin_i, const FootKinematics& kin_j,
             double joint_angle_sigma, const Pose& T_w_bi, const Pose& T_w_bj,
             const Mat3& body_velocity_cov = Mat3::Zero());
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  /// U with UᵀU = covariance⁻¹.
  const Mat3& sqrtInformation() const { return sqrt_info_; }

 private:
  FootPreintegration pre_;
  FootKinematics kin_i_, kin_j_;
  Mat3 sqrt_info_;
};

/// The foot factors of the VIKO window: joint states in, one FootFactor per leg between
/// consecutive window frames, their raw samples kept so that the intervals around a dropped
/// frame are preintegrated again as one.
class FootFactorManager {
 public:
  FootFactorManager(const RobotModel& robot, const FootVelocityNoise& noise);
  /// q, dq in the RobotModel's joint order; wrong sizes or non-finite values are dropped.
  void addJoints(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& dq);
  /// Adds one factor per leg from window frame i (time t_i) to frame j (t_j), the newest.
  /// gyro(t) is the IMU's angular rate at t; body_velocity(t) the body-frame velocity used by the
  /// foot velocities (eq. 9's input): frame i's estimate carried on by the IMU, since the body's
  /// velocity changes within an interval (a trot's bounce) and holding it biases the factor.
  /// body_velocity_cov: the covariance of that velocity (body frame), which the factor's
  /// covariance carries (the velocity is data here, not a window block); at least the noise's.
  /// Returns the number added (0 when the joints do not cover the interval).
  int addInterval(SlidingWindow& window, long i, long j, const std::function<Vec3(double)>& gyro,
                  const std::function<Vec3(double)>& body_velocity, const Mat3& body_velocity_cov);
  /// Before window.marginalizeOldest(): forgets the factors the window takes into its prior.
  void beforeMarginalizeOldest(const SlidingWindow& window);
  /// After window.dropSecondNewest() dropped frame `gone`: the two intervals around it become one.
  void afterDropSecondNewest(SlidingWindow& window, long gone);
  void reset() { links_.clear(); }
  /// Calls fn on every foot factor in the window (as FeatureManager::forEachFactor).
  template <typename Fn>
  void forEachFactor(Fn&& fn) const {
    for (const Link& l : links_) fn(l.factor);
  }

 private:
  struct Link {
    long i = 0, j = 0;
    int leg = 0;
    double t_i = 0.0, t_j = 0.0;
    std::vector<LegSample> samples;
    Eigen::VectorXd q_i, q_j;
    Mat3 body_velocity_cov = Mat3::Zero();
    WindowFactor factor;
  };
  bool jointsAt(double t, Eigen::VectorXd* q, Eigen::VectorXd* dq) const;
  WindowFactor makeFactor(SlidingWindow& window, Link& link) const;

  const RobotModel& robot_;
  FootVelocityNoise noise_;
  std::vector<int> offsets_;  ///< first joint of each leg in the full joint vector
  std::deque<double> t_;
  std::deque<Eigen::VectorXd> q_, dq_;
  std::vector<Link> links_;
};

}  // namespace lviq
