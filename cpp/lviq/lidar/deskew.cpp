#include "lviq/lidar/deskew.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

namespace lviq {
namespace {

Pose propagate(const TimedPose& s, double t) { return s.has_rates ? poseAt(s, t) : Pose(s.R, s.p); }

}  // namespace

PoseTimeline::PoseTimeline(std::vector<TimedPose> samples) : samples_(std::move(samples)) {
  if (samples_.empty()) throw std::invalid_argument("PoseTimeline: no pose samples");
  for (std::size_t i = 1; i < samples_.size(); ++i) {
    if (!(samples_[i].t > samples_[i - 1].t)) {
      throw std::invalid_argument("PoseTimeline: sample times must increase (sample " + std::to_string(i) +
                                  ")");
    }
  }
}

Pose PoseTimeline::at(double t) const {
  const TimedPose& first = samples_.front();
  if (t <= first.t) return propagate(first, t);
  // The sample that opens the interval holding t.
  const auto next = std::upper_bound(samples_.begin(), samples_.end(), t,
                                     [](double time, const TimedPose& s) { return time < s.t; });
  const TimedPose& s = *(next - 1);
  if (s.has_rates || next == samples_.end()) return propagate(s, t);
  const double alpha = (t - s.t) / (next->t - s.t);
  const Vec3 dtheta = so3::Log(s.R.transpose() * next->R);
  return {s.R * so3::Exp(alpha * dtheta), (1.0 - alpha) * s.p + alpha * next->p};
}

double scanEndTime(const PointCloud& cloud) {
  if (cloud.time.empty()) return cloud.stamp;
  return cloud.stamp + *std::max_element(cloud.time.begin(), cloud.time.end());
}

DeskewResult deskewToScanEnd(PointCloud cloud, const PoseTimeline& poses, const Pose& T_imu_lidar,
                             double scan_end, DeskewFrame frame) {
  cloud.checkConsistent();
  DeskewResult result;
  result.cloud = std::move(cloud);  // the points are moved in place
  PointCloud& out = result.cloud;
  const Pose T_end_world = poses.at(scan_end).inverse();
  const Pose T_lidar_imu = T_imu_lidar.inverse();
  // Points of one scan usually share few distinct times (a firing column): reuse the last pose.
  double last_time = 0.0;
  Pose T_end_lidar_at_tp;
  bool have_last = false;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const double tp = out.pointTime(i);
    if (!have_last || tp != last_time) {
      const Pose T_world_body = poses.at(tp);
      // T_end_body(tp) · T_imu_lidar: the LiDAR at t_p seen from the body at the scan end.
      T_end_lidar_at_tp.R = T_end_world.R * T_world_body.R * T_imu_lidar.R;
      T_end_lidar_at_tp.t = T_end_world.R * (T_world_body.R * T_imu_lidar.t + T_world_body.t) + T_end_world.t;
      last_time = tp;
      have_last = true;
    }
    if (!poses.covers(tp)) ++result.extrapolated;
    Vec3 q = T_end_lidar_at_tp * out.points[i];
    if (frame == DeskewFrame::kLidar) q = T_lidar_imu * q;
    out.points[i] = q;
  }
  return result;
}

}  // namespace lviq
