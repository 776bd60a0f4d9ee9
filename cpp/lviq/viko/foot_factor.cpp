#include "lviq/viko/foot_factor.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <stdexcept>

#include "lviq/viko/pose_manifold.hpp"

namespace lviq {
namespace {
using Mat6x = Eigen::Matrix<double, 6, Eigen::Dynamic>;

// ∂(δψ, δs)/∂q: Ψ(q + δq) = Ψ Exp(Φᵀ J_ω δq), s(q + δq) = s + R J_v δq.
Mat6x footWrtJoints(const Mat3& R, const FootKinematics& kin) {
  Mat6x G(6, kin.linear_jacobian.cols());
  G.topRows<3>() = kin.rotation.transpose() * kin.angular_jacobian;
  G.bottomRows<3>() = R * kin.linear_jacobian;
  return G;
}
}  // namespace

FootPose footPoseFromBody(const Pose& T_w_b, const FootKinematics& kin, Mat6* d_foot_d_body) {
  FootPose foot{T_w_b.R * kin.rotation, T_w_b.t + T_w_b.R * kin.position};
  if (d_foot_d_body) {
    // R Exp(δθ) Φ = RΦ Exp(Φᵀδθ);  p + δp + R Exp(δθ) f ≈ s + δp − R [f]× δθ.
    d_foot_d_body->setZero();
    d_foot_d_body->block<3, 3>(0, 3) = kin.rotation.transpose();
    d_foot_d_body->block<3, 3>(3, 0) = Mat3::Identity();
    d_foot_d_body->block<3, 3>(3, 3) = -T_w_b.R * so3::hat(kin.position);
  }
  return foot;
}

FootFactor::FootFactor(const FootPreintegration& pre, const FootKinematics& kin_i, const FootKinematics& kin_j,
                       double joint_angle_sigma, const Pose& T_w_bi, const Pose& T_w_bj,
                       const Mat3& body_velocity_cov)
    : pre_(pre), kin_i_(kin_i), kin_j_(kin_j) {
  const FootFactorResidual r =
      footFactorResidual(pre_, footPoseFromBody(T_w_bi, kin_i_), footPoseFromBody(T_w_bj, kin_j_));
  const Mat6x Gi = r.wrt_foot_i * footWrtJoints(T_w_bi.R, kin_i_);
  const Mat6x Gj = r.wrt_foot_j * footWrtJoints(T_w_bj.R, kin_j_);
  const double var = joint_angle_sigma * joint_angle_sigma;
  const Mat3 J_v = pre_.positionWrtParams().rightCols<3>();  // ∂Δs/∂δv
  const Mat3 cov = (pre_.covariance() + var * (Gi * Gi.transpose() + Gj * Gj.transpose())).bottomRightCorner<3, 3>() +
                   J_v * body_velocity_cov * J_v.transpose();
  const Eigen::LLT<Mat3> llt(cov.inverse());
  if (!cov.allFinite() || llt.info() != Eigen::Success) {
    throw std::invalid_argument("FootFactor: the covariance is not positive definite");
  }
  sqrt_info_ = llt.matrixU();
}

bool FootFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const PoseBlock bi(parameters[0]), bj(parameters[1]);
  Mat6 Di, Dj;
  const FootPose fi = footPoseFromBody({bi.R, bi.p}, kin_i_, &Di);
  const FootPose fj = footPoseFromBody({bj.R, bj.p}, kin_j_, &Dj);
  const FootFactorResidual r = footFactorResidual(pre_, fi, fj);
  Eigen::Map<Vec3> res(residuals);
  res = sqrt_info_ * r.residual.tail<3>();
  if (jacobians) {
    using Out = Eigen::Matrix<double, 3, 7, Eigen::RowMajor>;
    using Tangent = Eigen::Matrix<double, 3, 6>;
    if (jacobians[0]) {
      Eigen::Map<Out> J(jacobians[0]);
      J = liftPoseJacobian<3>(Tangent(sqrt_info_ * r.wrt_foot_i.bottomRows<3>() * Di), bi.q);
    }
    if (jacobians[1]) {
      Eigen::Map<Out> J(jacobians[1]);
      J = liftPoseJacobian<3>(Tangent(sqrt_info_ * r.wrt_foot_j.bottomRows<3>() * Dj), bj.q);
    }
  }
  return true;
}

// ---- FootFactorManager ----

FootFactorManager::FootFactorManager(const RobotModel& robot, const FootVelocityNoise& noise)
    : robot_(robot), noise_(noise) {
  int n = 0;
  for (const LegChain& leg : robot.legs()) {
    offsets_.push_back(n);
    n += leg.numJoints();
  }
}

void FootFactorManager::addJoints(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& dq) {
  if (q.size() != robot_.numJoints() || dq.size() != q.size() || !q.allFinite() || !dq.allFinite()) return;
  if (!t_.empty() && t <= t_.back()) return;
  t_.push_back(t);
  q_.push_back(q);
  dq_.push_back(dq);
  while (t_.size() > 4000) {  // ~10 s at 400 Hz: far more than a window spans
    t_.pop_front();
    q_.pop_front();
    dq_.pop_front();
  }
}

bool FootFactorManager::jointsAt(double t, Eigen::VectorXd* q, Eigen::VectorXd* dq) const {
  if (t_.empty() || t < t_.front() || t > t_.back() + 0.05) return false;
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  if (it == t_.end()) {
    *q = q_.back() + dq_.back() * (t - t_.back());  // held rate over a short gap
    *dq = dq_.back();
    return true;
  }
  const size_t k = static_cast<size_t>(it - t_.begin());  // t_[k-1] <= t < t_[k]
  const double s = (t - t_[k - 1]) / (t_[k] - t_[k - 1]);
  *q = q_[k - 1] + s * (q_[k] - q_[k - 1]);
  *dq = dq_[k - 1] + s * (dq_[k] - dq_[k - 1]);
  return true;
}

WindowFactor FootFactorManager::makeFactor(SlidingWindow& window, Link& link) const {
  const LegChain& leg = robot_.leg(link.leg);
  const auto& fi = window.frameById(link.i);
  const auto& fj = window.frameById(link.j);
  const Eigen::Map<const Eigen::Matrix<double, 9, 1>> sb(fi.speed_bias.data());
  // The body velocity's error is the error of the estimate it was carried from: the factor
  // takes it whole (FootFactor), the preintegration's per-sample noise leaves it out.
  FootVelocityNoise noise = noise_;
  noise.body_velocity_cov = Mat3::Zero();
  const FootPreintegration pre = preintegrateFoot(leg, link.samples, sb.segment<3>(6), noise);
  auto cost = std::make_shared<FootFactor>(pre, leg.evaluate(link.q_i), leg.evaluate(link.q_j), noise_.joint_angle,
                                           window.bodyPose(fi), window.bodyPose(fj), link.body_velocity_cov);
  ComposedFactor on_window =
      window.bodyFrameFactor(cost, {const_cast<double*>(fi.pose.data()), const_cast<double*>(fj.pose.data())});
  return {std::move(on_window.cost), nullptr, std::move(on_window.stored)};
}

int FootFactorManager::addInterval(SlidingWindow& window, long i, long j, const std::function<Vec3(double)>& gyro,
                                   const std::function<Vec3(double)>& body_velocity, const Mat3& body_velocity_cov) {
  const auto& fi = window.frameById(i);
  const double t_i = fi.t, t_j = window.frameById(j).t;
  std::vector<double> times = {t_i};
  for (double t : t_) {
    if (t > t_i && t < t_j) times.push_back(t);
  }
  times.push_back(t_j);
  std::vector<std::vector<LegSample>> samples(robot_.numLegs());
  Eigen::VectorXd q, dq, q_i, q_j, dq_j;
  if (!jointsAt(t_i, &q_i, &dq) || !jointsAt(t_j, &q_j, &dq_j)) return 0;
  for (size_t k = 0; k + 1 < times.size(); ++k) {
    jointsAt(times[k], &q, &dq);
    for (int l = 0; l < robot_.numLegs(); ++l) {
      const int n = robot_.leg(l).numJoints();
      samples[l].push_back({times[k + 1] - times[k], q.segment(offsets_[l], n), dq.segment(offsets_[l], n),
                            gyro(times[k]), body_velocity(times[k])});
    }
  }
  for (int l = 0; l < robot_.numLegs(); ++l) {
    const int n = robot_.leg(l).numJoints();
    Link link{i, j, l, t_i, t_j, std::move(samples[l]), q_i.segment(offsets_[l], n), q_j.segment(offsets_[l], n),
              body_velocity_cov + noise_.body_velocity_cov, {}};
    link.factor = makeFactor(window, link);
    window.addFactor(link.factor.cost, link.factor.loss, link.factor.blocks);
    links_.push_back(std::move(link));
  }
  return robot_.numLegs();
}

void FootFactorManager::beforeMarginalizeOldest(const SlidingWindow& window) {
  const long oldest = window.frame(0).id;
  links_.erase(std::remove_if(links_.begin(), links_.end(), [&](const Link& l) { return l.i == oldest; }),
               links_.end());
}

void FootFactorManager::afterDropSecondNewest(SlidingWindow& window, long gone) {
  std::vector<Link> before, after, kept;
  for (Link& l : links_) (l.j == gone ? before : l.i == gone ? after : kept).push_back(std::move(l));
  for (Link& a : before) {
    for (Link& b : after) {
      if (a.leg != b.leg) continue;
      const Mat3& cov = (a.body_velocity_cov.trace() >= b.body_velocity_cov.trace() ? a : b).body_velocity_cov;
      Link merged{a.i, b.j, a.leg, a.t_i, b.t_j, a.samples, a.q_i, b.q_j, cov, {}};
      merged.samples.insert(merged.samples.end(), b.samples.begin(), b.samples.end());
      merged.factor = makeFactor(window, merged);
      window.addFactor(merged.factor.cost, merged.factor.loss, merged.factor.blocks);
      kept.push_back(std::move(merged));
    }
  }
  links_ = std::move(kept);
}

}  // namespace lviq
