// One LIKO update on a ray-cast scan: it pulls a perturbed prior back to the true pose in a
// box room, and in a corridor the LiDAR position information is degenerate along the axis.
#include <gtest/gtest.h>

#include "lviq/liko/liko.hpp"
#include "test_liko_world.hpp"

namespace lviq {
namespace {
using I = StateIndex;
using namespace lviq::testing;

VoxelMapConfig mapConfig(int threads) {
  VoxelMapConfig c;
  c.voxel_size = 1.0;
  c.background_refit = false;
  c.num_threads = threads;
  return c;
}

struct ScanCase {
  VoxelMap map;
  Liko liko{LikoConfig{}};
  std::vector<Vec3> points_imu;
  Pose truth;

  /// `threads`: the map's matching threads (the caller included), which also compute the
  /// update's per-point rows and the insertion's point covariances.
  explicit ScanCase(const std::vector<ScenePlane>& scene, int threads = 2) : map(mapConfig(threads)) {
    truth = Pose(so3::Exp(Vec3(0.02, -0.01, 0.3)), Vec3(0.3, 0.2, 0.1));
    std::mt19937 rng(7);
    ScanPattern pattern;
    pattern.columns = 450;
    // Map from two static scans at the truth (a second pose fills the rings' gaps).
    for (const Pose& T : {truth, Pose(truth.R * so3::Exp(Vec3(0.05, 0.08, 0.0)), truth.t + Vec3(0.2, -0.1, 0.05))}) {
      const PointCloud c = sweep(scene, pattern, staticPose(T), 0.0, 0.01, &rng, 40.0);
      std::vector<Vec3> w, pts;
      for (std::size_t i = 0; i < c.size(); i += 1) pts.push_back(c.points[i]);
      State s;
      s.R = T.R;
      s.p = T.t;
      liko.insertIntoMap(map, pts, s, StateCovariance::Zero());
    }
    const PointCloud scan = sweep(scene, pattern, staticPose(truth), 0.0, 0.01, &rng, 40.0);
    for (std::size_t i = 0; i < scan.size(); i += 4) points_imu.push_back(scan.points[i]);
  }

  static StateCovariance prior(double sp, double sr) {
    StateVector s = StateVector::Constant(1e-3);
    s.segment<3>(I::kP).setConstant(sp);
    s.segment<3>(I::kR).setConstant(sr);
    s.segment<3>(I::kV).setConstant(0.1);
    s.segment<6>(I::kRLidar).setZero();
    return s.cwiseProduct(s).asDiagonal();
  }
};

TEST(LikoScan, PullsAPerturbedPriorToTheTruthInABoxRoom) {
  ScanCase c(boxRoom(Vec3(-5, -4, -1.2), Vec3(7, 5, 2.5)));
  State prior;
  prior.R = c.truth.R * so3::Exp(Vec3(0.01, -0.015, 0.03));
  prior.p = c.truth.t + Vec3(0.08, -0.06, 0.04);
  const LikoResult r = c.liko.update(prior, ScanCase::prior(0.1, 0.05), c.points_imu, &c.map, {});
  EXPECT_TRUE(r.lidar_used);
  EXPECT_GT(r.matched_points, 0.8 * r.scan_points);
  EXPECT_TRUE(r.converged) << r.iterations << " iterations";
  EXPECT_LT((r.state.p - c.truth.t).norm(), 0.005);
  EXPECT_LT(so3::Log(c.truth.R.transpose() * r.state.R).norm(), 0.002);
  // Every direction is seen by some wall: no degeneracy.
  EXPECT_GT(r.degeneracy(), 1e4);
  // The posterior is tighter than the prior on position.
  const double trace = r.covariance.block<3, 3>(I::kP, I::kP).trace();
  EXPECT_LT(trace, 0.01 * 3 * 0.1 * 0.1);
}

TEST(LikoScan, APointBudgetUsesThatManyPointsSpreadOverTheScanAndStillConverges) {
  ScanCase c(boxRoom(Vec3(-5, -4, -1.2), Vec3(7, 5, 2.5)));
  State prior;
  prior.R = c.truth.R * so3::Exp(Vec3(0.01, -0.015, 0.03));
  prior.p = c.truth.t + Vec3(0.08, -0.06, 0.04);
  LikoConfig cfg;
  cfg.max_points = 0;
  const LikoResult all = Liko(cfg).update(prior, ScanCase::prior(0.1, 0.05), c.points_imu, &c.map, {});
  cfg.max_points = static_cast<int>(c.points_imu.size() / 5);
  const LikoResult few = Liko(cfg).update(prior, ScanCase::prior(0.1, 0.05), c.points_imu, &c.map, {});
  EXPECT_EQ(all.update_points, all.scan_points);
  EXPECT_EQ(few.scan_points, all.scan_points);
  EXPECT_EQ(few.update_points, cfg.max_points);
  EXPECT_LE(few.matched_points, cfg.max_points);
  EXPECT_GT(few.matched_points, 0.8 * cfg.max_points);
  EXPECT_TRUE(few.converged);
  EXPECT_LT((few.state.p - c.truth.t).norm(), 0.005);
  EXPECT_LT(so3::Log(c.truth.R.transpose() * few.state.R).norm(), 0.002);
  // A fifth of the points: about five times less position information, not a different one.
  const double ratio = all.position_information.sum() / few.position_information.sum();
  EXPECT_GT(ratio, 3.5);
  EXPECT_LT(ratio, 7.0);
  // A budget above the scan size changes nothing.
  cfg.max_points = static_cast<int>(c.points_imu.size() + 1);
  const LikoResult same = Liko(cfg).update(prior, ScanCase::prior(0.1, 0.05), c.points_imu, &c.map, {});
  EXPECT_EQ(same.state.p, all.state.p);
  cfg.max_points = -1;
  EXPECT_THROW(Liko{cfg}, std::invalid_argument);
}

TEST(LikoScan, TheUpdateAndTheMapDoNotDependOnTheThreadCount) {
  // The per-point work (insertion covariances, each iterate's transform, match and residual
  // row) runs in chunks on whichever thread takes them; the sums run in point order. One
  // thread (all rows on the caller) and four (more than this machine's cores) must agree
  // bit for bit, with the extrinsic estimated (18-dim rows) or not (12).
  const std::vector<ScenePlane> room = boxRoom(Vec3(-5, -4, -1.2), Vec3(7, 5, 2.5));
  ScanCase serial(room, 1), parallel(room, 4);
  ASSERT_GT(serial.points_imu.size(), 1000u);  // many chunks of the pool's 128 points
  const std::vector<Plane> a = serial.map.planes(), b = parallel.map.planes();
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 10u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].normal, b[i].normal);
    EXPECT_EQ(a[i].center, b[i].center);
    EXPECT_EQ(a[i].covariance, b[i].covariance);
  }
  State prior;
  prior.R = serial.truth.R * so3::Exp(Vec3(0.01, -0.015, 0.03));
  prior.p = serial.truth.t + Vec3(0.08, -0.06, 0.04);
  for (const bool extrinsic : {false, true}) {
    LikoConfig cfg;
    cfg.max_points = 0;
    cfg.estimate_extrinsic = extrinsic;
    StateCovariance P = ScanCase::prior(0.1, 0.05);
    if (extrinsic) P.block<6, 6>(I::kRLidar, I::kRLidar) = 1e-4 * Mat6::Identity();
    const Liko liko(cfg);
    const LikoResult r1 = liko.update(prior, P, serial.points_imu, &serial.map, {});
    const LikoResult r4 = liko.update(prior, P, parallel.points_imu, &parallel.map, {});
    const LikoResult again = liko.update(prior, P, parallel.points_imu, &parallel.map, {});
    ASSERT_TRUE(r1.lidar_used);
    EXPECT_GT(r1.iterations, 1);  // re-association on a moved iterate is covered too
    for (const LikoResult* r : {&r4, &again}) {
      EXPECT_EQ(r->iterations, r1.iterations);
      EXPECT_EQ(r->matched_points, r1.matched_points);
      EXPECT_EQ(r->position_information, r1.position_information);
      EXPECT_EQ(r->state.p, r1.state.p);
      EXPECT_EQ(r->state.R, r1.state.R);
      EXPECT_EQ(r->state.T_imu_lidar.t, r1.state.T_imu_lidar.t);
      EXPECT_EQ(r->covariance, r1.covariance);
    }
  }
}

TEST(LikoScan, ACorridorIsDegenerateAlongItsAxis) {
  ScanCase c(corridor());
  State prior;
  prior.R = c.truth.R;
  prior.p = c.truth.t + Vec3(0.3, -0.05, 0.03);
  const LikoResult r = c.liko.update(prior, ScanCase::prior(0.5, 0.02), c.points_imu, &c.map, {});
  EXPECT_TRUE(r.lidar_used);
  // Across the corridor the LiDAR corrects the error; along it, nothing can.
  EXPECT_LT(std::abs(r.state.p.y() - c.truth.t.y()), 0.01)
      << r.iterations << " it, converged " << r.converged << ", rotation error "
      << so3::Log(c.truth.R.transpose() * r.state.R).transpose() << ", matched " << r.matched_points << "/"
      << r.scan_points << ", p " << (r.state.p - c.truth.t).transpose();
  EXPECT_LT(std::abs(r.state.p.z() - c.truth.t.z()), 0.01);
  EXPECT_GT(std::abs(r.state.p.x() - c.truth.t.x()), 0.2);
  EXPECT_LT(r.degeneracy(), 1e-3 * r.position_information.z());
  EXPECT_GT(std::abs(r.degenerate_direction.x()), 0.999);
}

}  // namespace
}  // namespace lviq
