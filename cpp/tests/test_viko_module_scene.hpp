#pragma once
// A synthetic stereo scene for the VIKO module tests: a slow analytic body trajectory with
// exact IMU (plus white noise and constant biases), a forward-looking stereo rig and landmarks
// on two planes (a wall and a box face in front of it), projected into both cameras to give
// StereoFrameTracks without images; LiDAR points sampled on the same planes.
#include <cmath>
#include <random>
#include <vector>

#include <opencv2/core.hpp>

#include "lviq/imu/imu_sample.hpp"
#include "lviq/math/se3.hpp"
#include "lviq/state/state.hpp"
#include "lviq/vision/camera_model.hpp"
#include "lviq/vision/feature_tracker.hpp"

namespace lviq::testing {

struct SlowTrajectory {
  Vec3 gravity{0.0, 0.0, -9.81};
  double a = 1.0;  ///< scales the motion (positions and angles)
  Vec3 position(double t) const { return a * Vec3(0.4 * std::sin(0.6 * t), 0.3 * std::cos(0.5 * t) - 0.3, 0.1 * std::sin(0.8 * t)); }
  Vec3 velocity(double t) const { return a * Vec3(0.24 * std::cos(0.6 * t), -0.15 * std::sin(0.5 * t), 0.08 * std::cos(0.8 * t)); }
  Vec3 acceleration(double t) const {
    return a * Vec3(-0.144 * std::sin(0.6 * t), -0.075 * std::cos(0.5 * t), -0.064 * std::sin(0.8 * t));
  }
  Vec3 theta(double t) const { return a * Vec3(0.05 * std::sin(0.7 * t), 0.04 * std::cos(0.9 * t) - 0.04, 0.15 * std::sin(0.4 * t)); }
  Vec3 thetaDot(double t) const { return a * Vec3(0.035 * std::cos(0.7 * t), -0.036 * std::sin(0.9 * t), 0.06 * std::cos(0.4 * t)); }
  Mat3 rotation(double t) const { return so3::Exp(theta(t)); }
  Vec3 gyro(double t) const { return so3::rightJacobian(theta(t)) * thetaDot(t); }
  Vec3 accel(double t) const { return rotation(t).transpose() * (acceleration(t) - gravity); }
};

struct StereoScene {
  SlowTrajectory traj;
  PinholeRadtanCamera cam{752, 480, 460.0, 460.0, 376.0, 240.0, {0.0, 0.0, 0.0, 0.0}};
  Pose T_b_cl, T_b_cr;
  std::vector<Vec3> landmarks;
  Vec3 ba{0.03, -0.02, 0.04}, bg{0.002, -0.003, 0.001};
  double pixel_noise = 0.3;  // px

  StereoScene() {
    Mat3 R_b_c;  // camera z forward (body x), x right (body −y), y down (body −z)
    R_b_c << 0, 0, 1, -1, 0, 0, 0, -1, 0;
    T_b_cl = Pose(R_b_c, Vec3(0.1, 0.05, 0.0));
    T_b_cr = Pose(R_b_c, Vec3(0.1, -0.05, 0.0));
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    while (landmarks.size() < 400) {
      const Vec3 p = onPlane(landmarks.size() % 3 == 0, u(rng), u(rng));
      if (!hiddenByBox(p)) landmarks.push_back(p);
    }
  }
  /// The wall x = 3 (y ∈ ±3, z ∈ ±2) or the box face x = 1.8 (y ∈ ±0.6, z ∈ ±0.5), at (a, b) ∈ [−1, 1]².
  static Vec3 onPlane(bool box, double a, double b) {
    return box ? Vec3(1.8, 0.6 * a, 0.5 * b) : Vec3(3.0, 3.0 * a, 2.0 * b);
  }
  /// Wall points the box hides from the trajectory's viewpoints (with a margin): left out.
  static bool hiddenByBox(const Vec3& p) { return p.x() > 2.0 && std::abs(p.y()) <= 1.3 && std::abs(p.z()) <= 1.1; }
  static double planeDistance(const Vec3& p) {
    const double wall = std::abs(p.x() - 3.0);
    const bool in_box = std::abs(p.y()) <= 0.6 && std::abs(p.z()) <= 0.5;
    return in_box ? std::min(wall, std::abs(p.x() - 1.8)) : wall;
  }
  /// LiDAR-like points on the planes (the box occludes the wall behind it).
  std::vector<Vec3> lidarPoints(int n, std::mt19937& rng, double noise = 0.005) const {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::normal_distribution<double> g(0.0, noise);
    std::vector<Vec3> pts;
    while (static_cast<int>(pts.size()) < n) {
      const bool box = pts.size() % 4 == 0;
      Vec3 p = onPlane(box, u(rng), u(rng));
      if (hiddenByBox(p)) continue;
      pts.push_back(p + Vec3(g(rng), 0.0, 0.0));
    }
    return pts;
  }
  Pose body(double t) const { return Pose(traj.rotation(t), traj.position(t)); }
  State trueState(double t) const {
    State x;
    x.p = traj.position(t);
    x.R = traj.rotation(t);
    x.v = traj.velocity(t);
    x.ba = ba;
    x.bg = bg;
    x.g = traj.gravity;
    x.T_imu_cam0 = T_b_cl;
    x.T_imu_cam1 = T_b_cr;
    return x;
  }
  ImuSample imu(double t, const ImuNoise& n, double dt, std::mt19937& rng) const {
    std::normal_distribution<double> g(0.0, 1.0);
    auto white = [&](double density) -> Vec3 {
      Vec3 w;
      for (int i = 0; i < 3; ++i) w[i] = g(rng);  // in order: the same numbers with any compiler
      return w * (density / std::sqrt(dt));
    };
    return {t, traj.gyro(t) + bg + white(n.gyro_noise_density), traj.accel(t) + ba + white(n.accel_noise_density)};
  }
  /// Tracks of frame t: every landmark visible in the left image (20 px border), with the
  /// right match when visible there too; pixel noise on both.
  StereoFrameTracks tracks(double t, std::mt19937& rng, std::vector<int>* lengths) const {
    std::normal_distribution<double> g(0.0, pixel_noise);
    auto noise2 = [&]() -> Vec2 {
      const double a = g(rng);
      return Vec2(a, g(rng));
    };
    StereoFrameTracks out;
    out.timestamp = t;
    const Pose T_w_b = body(t);
    const Pose T_cl_w = (T_w_b * T_b_cl).inverse(), T_cr_w = (T_w_b * T_b_cr).inverse();
    lengths->resize(landmarks.size(), 0);
    for (size_t i = 0; i < landmarks.size(); ++i) {
      const Vec3 pl = T_cl_w * landmarks[i], pr = T_cr_w * landmarks[i];
      if (pl.z() < 0.3 || pr.z() < 0.3) continue;
      const Vec2 ul = cam.project(pl) + noise2();
      if (!cam.inImage(ul, 20.0)) {
        (*lengths)[i] = 0;
        continue;
      }
      const Vec2 ur = cam.project(pr) + noise2();
      const bool right = cam.inImage(ur, 20.0);
      out.ids.push_back(static_cast<int64_t>(i));
      out.track_lengths.push_back(++(*lengths)[i]);
      out.left_pixels.push_back(ul);
      out.left_normalized.push_back(cam.undistort(ul));
      out.has_right.push_back(right ? 1 : 0);
      out.right_pixels.push_back(right ? ur : Vec2::Constant(NAN));
      out.right_normalized.push_back(right ? cam.undistort(ur) : Vec2::Constant(NAN));
    }
    return out;
  }
};

/// The IMU noise the scene's tests give the VIKO module.
inline ImuNoise sceneNoise() {
  ImuNoise n;
  n.accel_noise_density = 0.01;
  n.gyro_noise_density = 1e-3;
  n.accel_random_walk = 1e-4;
  n.gyro_random_walk = 1e-5;
  return n;
}

/// The filter's covariance the scene's tests start from (the state near the truth).
inline StateCovariance initialCovariance() {
  StateCovariance P = StateCovariance::Zero();
  P.diagonal().segment<3>(StateIndex::kP).setConstant(1e-6);
  P.diagonal().segment<3>(StateIndex::kR).setConstant(1e-6);
  P.diagonal().segment<3>(StateIndex::kV).setConstant(1e-4);
  P.diagonal().segment<3>(StateIndex::kBg).setConstant(2.5e-5);  // 5 mrad/s
  P.diagonal().segment<3>(StateIndex::kBa).setConstant(2.5e-3);  // 0.05 m/s²
  return P;
}

/// A textured grey image of the scene camera's size: blocks of grey levels plus noise, which
/// SEEDS cuts into superpixels along the blocks and FAST finds corners in; `seed` changes it.
inline cv::Mat texturedImage(const PinholeRadtanCamera& cam, int seed) {
  cv::Mat image(cam.height(), cam.width(), CV_8UC1);
  cv::RNG rng(static_cast<uint64_t>(seed));
  for (int v = 0; v < image.rows; ++v) {
    for (int u = 0; u < image.cols; ++u) {
      const int block = ((u + 7 * seed) / 60 + 3 * ((v + 5 * seed) / 45)) % 5;
      image.at<uint8_t>(v, u) = cv::saturate_cast<uint8_t>(30 + 45 * block + rng.uniform(-10, 11));
    }
  }
  return image;
}

}  // namespace lviq::testing
