#include "lviq/liko/liko.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "lviq/voxelmap/point_to_plane.hpp"

namespace lviq {
namespace {
using I = StateIndex;

void fail(const std::string& what) { throw std::invalid_argument(what); }

Vec3 canonicalSign(Vec3 v) {
  Eigen::Index k;
  v.cwiseAbs().maxCoeff(&k);
  return v(k) < 0.0 ? Vec3(-v) : v;
}

/// body(begin, end) over [0, n): on the map's matching threads when there is a map.
void forEachChunk(const VoxelMap* map, std::size_t n, const ChunkPool::Body& body) {
  if (map != nullptr) {
    map->forEachChunk(n, body);
  } else if (n > 0) {
    body(0, n);
  }
}

/// One point's residual row at an iterate (unused: no plane matched, or no variance left).
struct PointRow {
  VoxelLookup lookup;  ///< where the last iterate found the point's voxel
  bool used = false;
  double variance = 0.0;
  Vec3 normal = Vec3::Zero();
  PointToPlaneJacobian J;
};

}  // namespace

void LegVelocityConfig::validate() const {
  if (!(window > 0.0)) fail("LegVelocityConfig: window must be > 0, got " + std::to_string(window));
  if (!(stance_velocity_sigma > 0.0)) fail("LegVelocityConfig: stance_velocity_sigma must be > 0");
  if (!(gate_chi2 > 0.0)) fail("LegVelocityConfig: gate_chi2 must be > 0");
  if (!(cauchy_scale > 0.0)) fail("LegVelocityConfig: cauchy_scale must be > 0");
  if (!(noise.joint_angle >= 0.0) || !(noise.joint_rate >= 0.0) || !(noise.body_rate >= 0.0)) {
    fail("LegVelocityConfig: noise sigmas must be >= 0");
  }
}

void LikoConfig::validate() const {
  if (max_iterations < 1) fail("LikoConfig: max_iterations must be >= 1, got " + std::to_string(max_iterations));
  if (!(convergence_eps > 0.0)) fail("LikoConfig: convergence_eps must be > 0");
  if (min_matches < 1) fail("LikoConfig: min_matches must be >= 1");
  if (max_points < 0) fail("LikoConfig: max_points must be >= 0 (0: all), got " + std::to_string(max_points));
  if (!(degeneracy_ratio >= 0.0 && degeneracy_ratio < 1.0)) fail("LikoConfig: degeneracy_ratio must be in [0, 1)");
  if (!(point_noise.range_sigma > 0.0) || !(point_noise.bearing_sigma >= 0.0)) {
    fail("LikoConfig: point noise sigmas must be positive");
  }
  legs.validate();
}

Liko::Liko(LikoConfig config) : config_((config.validate(), std::move(config))) {}

LikoResult Liko::update(const State& prior, const StateCovariance& P, const std::vector<Vec3>& scan_imu,
                        const VoxelMap* map, const std::vector<LegVelocityMeasurement>& legs) const {
  // At most max_points of the scan, every (n / max_points)-th: evenly spread over the sweep.
  std::vector<Vec3> budget;
  const std::size_t n_scan = scan_imu.size(), n_max = static_cast<std::size_t>(config_.max_points);
  if (n_max > 0 && n_scan > n_max) {
    budget.reserve(n_max);
    for (std::size_t k = 0; k < n_max; ++k) budget.push_back(scan_imu[k * n_scan / n_max]);
  }
  const std::vector<Vec3>& points_imu = budget.empty() ? scan_imu : budget;
  const ReducedLayout layout = ReducedLayout::motion(config_.estimate_extrinsic);
  const int m = layout.dim();
  const int kp = layout.find(I::kP), kr = layout.find(I::kR), kv = layout.find(I::kV), kbg = layout.find(I::kBg);
  const int kel = layout.find(I::kRLidar), ket = layout.find(I::kTLidar);

  LikoResult result;
  result.state = prior;
  result.covariance = P;
  result.scan_points = static_cast<int>(n_scan);
  result.update_points = static_cast<int>(points_imu.size());
  const bool have_map = map != nullptr && map->numPlanes() > 0 && !points_imu.empty();
  if (!have_map && legs.empty()) return result;

  // Per point, once: the LiDAR-frame coordinates and the IMU-frame noise of the return. This
  // and each iterate's rows are computed in chunks on the map's matching threads, each point
  // into its own slot; the sums over points below run serially in point order, so the result
  // does not depend on the thread count or timing.
  const VoxelMap* pool = have_map ? map : nullptr;
  const Pose T_lidar_imu = prior.T_imu_lidar.inverse();
  std::vector<Vec3> p_lidar(have_map ? points_imu.size() : 0);
  std::vector<Mat3> cov_imu(p_lidar.size());
  forEachChunk(pool, p_lidar.size(), [&](std::size_t begin, std::size_t end) {
    const Mat3& Rbl = prior.T_imu_lidar.R;
    for (std::size_t i = begin; i < end; ++i) {
      p_lidar[i] = T_lidar_imu * points_imu[i];
      cov_imu[i] = Rbl * rangeBearingCovariance(p_lidar[i], config_.point_noise) * Rbl.transpose();
    }
  });
  // The pose uncertainty matching tolerates: the prior's at the first iterate, then the
  // posterior of the last step (a far point would otherwise accept planes metres away).
  Mat3 P_rot = P.block<3, 3>(I::kR, I::kR), P_pos = P.block<3, 3>(I::kP, I::kP);

  // Leg weights from the innovation at the prior (iterate = prior, so e' = 0), kept for all
  // iterations: a swing leg stays out however the iterate moves.
  const Eigen::MatrixXd P_rr = reducedPriorAt(prior, P, prior, layout);
  std::vector<double> leg_weight(legs.size(), 0.0);
  for (std::size_t l = 0; l < legs.size(); ++l) {
    const LegVelocityResidual r = legs[l].evaluate(prior);
    Eigen::MatrixXd h = Eigen::MatrixXd::Zero(3, m);
    h.middleCols<3>(kr) = r.d_rotation;
    h.middleCols<3>(kv) = r.d_velocity;
    h.middleCols<3>(kbg) = r.d_gyro_bias;
    const Mat3 S = h * P_rr * h.transpose() + r.covariance;
    const double d2 = r.residual.dot(S.ldlt().solve(r.residual));
    LegHealth health;
    health.leg = legs[l].leg();
    health.residual_norm = r.residual.norm();
    health.mahalanobis2 = d2;
    health.used = d2 <= config_.legs.gate_chi2;
    const double c2 = config_.legs.cauchy_scale * config_.legs.cauchy_scale;
    health.weight = health.used ? 1.0 / (1.0 + d2 / c2) : 0.0;
    leg_weight[l] = health.weight;
    result.legs.push_back(health);
  }

  std::vector<PointRow> rows(p_lidar.size());  // per iterate, allocated once
  State x = prior;
  for (int iter = 0; iter < config_.max_iterations; ++iter) {
    ReducedInformation info(m);
    if (have_map) {
      // Transform with the current iterate and re-associate (the planes near the new pose).
      const Pose T_wi = x.pose();
      forEachChunk(pool, rows.size(), [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) {
          PointRow& row = rows[i];
          row.used = false;
          const Vec3 p_b = x.T_imu_lidar * p_lidar[i];
          // Matching tolerates the pose uncertainty (as VoxelMap, worldPointCovariance): the
          // point's own noise plus the pose part. The residual's variance does not include the
          // pose part (the state carries it), so it is kept apart to be taken off again.
          const Mat3 cov_pose = poseUncertaintyCovariance(x.R, p_b, P_rot, P_pos);
          Mat3 cov_match = cov_pose;
          cov_match.noalias() += x.R * cov_imu[i] * x.R.transpose();
          // The point's voxel at the last iterate, or else its neighbour's in the scan.
          if (row.lookup.version == 0 && i > begin) row.lookup = rows[i - 1].lookup;
          const PlaneMatch match = map->match(T_wi * p_b, cov_match, row.lookup);
          if (!match.found) continue;
          const Vec3& n = match.normal;
          const double var = match.variance - n.dot(cov_pose * n);
          if (!(var > 1e-12)) continue;
          row.used = true;
          row.variance = var;
          row.normal = n;
          row.J = pointToPlane(p_lidar[i], T_wi, x.T_imu_lidar, n, match.center);
        }
      });
      // Pass 1: the LiDAR position information H_pᵀR⁻¹H_p of the matched rows.
      Mat3 info_p = Mat3::Zero();
      int matched = 0;
      for (const PointRow& row : rows) {
        if (!row.used) continue;
        info_p.noalias() += row.normal * row.normal.transpose() / row.variance;
        ++matched;
      }
      const Eigen::SelfAdjointEigenSolver<Mat3> eig(info_p);
      result.position_information = eig.eigenvalues();
      result.degenerate_direction = canonicalSign(eig.eigenvectors().col(0));
      // Directions the scan barely sees (a corridor's axis) are left to the prior and the legs:
      // what little the LiDAR says there comes from the map's own small normal errors, and the
      // map was built from the estimate, so it would only lock in the drift (docs/liko.md).
      Mat3 keep = Mat3::Identity();
      result.degenerate_dims = 0;
      for (int k = 0; k < 3; ++k) {
        if (result.position_information(k) < config_.degeneracy_ratio * result.position_information(2)) {
          keep -= eig.eigenvectors().col(k) * eig.eigenvectors().col(k).transpose();
          ++result.degenerate_dims;
        }
      }
      // Pass 2: the information on the reduced blocks. A point touches only (p, R) and the
      // extrinsic: accumulate those in fixed size, then place them.
      Eigen::MatrixXd A_l = Eigen::MatrixXd::Zero(m, m);
      Eigen::VectorXd b_l = Eigen::VectorXd::Zero(m);
      Eigen::Matrix<double, 12, 12> A_pt = Eigen::Matrix<double, 12, 12>::Zero();
      Eigen::Matrix<double, 12, 1> b_pt = Eigen::Matrix<double, 12, 1>::Zero();
      Eigen::Matrix<double, 1, 12> h = Eigen::Matrix<double, 1, 12>::Zero();
      for (const PointRow& row : rows) {
        if (!row.used) continue;
        const PointToPlaneJacobian& J = row.J;
        const double var = row.variance;
        h.head<3>() = J.d_position * keep;
        h.segment<3>(3) = J.d_rotation;
        if (kel >= 0) {
          h.segment<3>(6) = J.d_extrinsic_rotation;
          h.tail<3>() = J.d_extrinsic_position;
          A_pt.noalias() += h.transpose() * (h / var);
        } else {
          A_pt.topLeftCorner<6, 6>().noalias() += h.head<6>().transpose() * (h.head<6>() / var);
        }
        b_pt.noalias() += h.transpose() * (J.residual / var);
      }
      const int blocks[4] = {kp, kr, kel, ket};
      for (int i = 0; i < 4; ++i) {
        if (blocks[i] < 0) continue;
        b_l.segment<3>(blocks[i]) = b_pt.segment<3>(3 * i);
        for (int j = 0; j < 4; ++j) {
          if (blocks[j] >= 0) A_l.block<3, 3>(blocks[i], blocks[j]) = A_pt.block<3, 3>(3 * i, 3 * j);
        }
      }
      result.matched_points = matched;
      result.lidar_used = result.matched_points >= config_.min_matches;
      if (result.lidar_used) {
        info.A += A_l;
        info.b += b_l;
      }
    }
    for (std::size_t l = 0; l < legs.size(); ++l) {
      if (leg_weight[l] <= 0.0) continue;
      const LegVelocityResidual r = legs[l].evaluate(x);
      Eigen::MatrixXd h = Eigen::MatrixXd::Zero(3, m);
      h.middleCols<3>(kr) = r.d_rotation;
      h.middleCols<3>(kv) = r.d_velocity;
      h.middleCols<3>(kbg) = r.d_gyro_bias;
      info.add(h, r.residual, leg_weight[l] * Mat3(r.covariance.inverse()));
    }
    if (!result.lidar_used && std::none_of(leg_weight.begin(), leg_weight.end(), [](double w) { return w > 0.0; })) {
      break;  // nothing to update with: the prior stands
    }
    const IteratedStep step = iteratedStep(prior, P, x, layout, info);
    x = x.boxplus(step.delta);
    result.iterations = iter + 1;
    result.covariance = step.covariance;
    P_rot = step.covariance.block<3, 3>(I::kR, I::kR);
    P_pos = step.covariance.block<3, 3>(I::kP, I::kP);
    if (step.delta.cwiseAbs().maxCoeff() < config_.convergence_eps) {
      result.converged = true;
      break;
    }
  }
  result.state = x;
  return result;
}

void Liko::insertIntoMap(VoxelMap& map, const std::vector<Vec3>& points_imu, const State& x,
                         const StateCovariance& P) const {
  const Pose T_lidar_imu = x.T_imu_lidar.inverse();
  const Mat3 P_rot = P.block<3, 3>(I::kR, I::kR), P_pos = P.block<3, 3>(I::kP, I::kP);
  std::vector<Vec3> points(points_imu.size());
  std::vector<Mat3> covs(points_imu.size());
  // On the map's matching threads (idle now), each point into its own slot.
  map.forEachChunk(points_imu.size(), [&](std::size_t begin, std::size_t end) {
    const Mat3& Rbl = x.T_imu_lidar.R;
    for (std::size_t i = begin; i < end; ++i) {
      const Mat3 cov_b = Rbl * rangeBearingCovariance(T_lidar_imu * points_imu[i], config_.point_noise) * Rbl.transpose();
      points[i] = x.R * points_imu[i] + x.p;
      covs[i] = worldPointCovariance(x.R, points_imu[i], cov_b, P_rot, P_pos);
    }
  });
  map.insert(std::move(points), std::move(covs));
}

}  // namespace lviq
