// The voxel map: matches recover the scene's planes with calibrated residual variances,
// non-planar voxels are cut, results do not depend on threads or background timing, and
// eviction keeps the map bounded on a long run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "lviq/voxelmap/voxel_map.hpp"
#include "test_lidar_scenes.hpp"

namespace lviq {
namespace {

const std::vector<testing::ScenePlane> kRoom = testing::boxRoom(Vec3(-8.3, -6.2, -1.1), Vec3(9.4, 7.3, 3.6));

Pose poseAt(double x, double y, double yaw) {
  return {so3::Exp(Vec3(0.05 * x, -0.03 * y, yaw)), Vec3(x, y, 0.4)};
}

PointCloud roomScan(const Pose& T, std::mt19937& rng, int columns = 900) {
  testing::ScanPattern pattern;
  pattern.columns = columns;
  return testing::sweep(kRoom, pattern, testing::staticPose(T), 0.0, 0.02, &rng);
}

// An endless corridor along x (walls at y = ±2, floor and ceiling), seen to max_range.
std::vector<Vec3> corridorScan(const Pose& T, std::mt19937& rng, double max_range) {
  static const std::vector<testing::ScenePlane> corridor = {
      {Vec3::UnitY(), -2.0}, {-Vec3::UnitY(), -2.0}, {Vec3::UnitZ(), -0.5}, {-Vec3::UnitZ(), -2.5}};
  testing::ScanPattern pattern;
  pattern.columns = 360;
  return testing::sweep(corridor, pattern, testing::staticPose(T), 0.0, 0.02, &rng, max_range).points;
}

VoxelMapConfig baseConfig() {
  VoxelMapConfig cfg;
  cfg.noise = {0.02, 0.002};
  return cfg;
}

void buildRoom(VoxelMap& map, int scans, std::uint32_t seed) {
  std::mt19937 rng(seed);
  for (int k = 0; k < scans; ++k) {
    const Pose T = poseAt(-2.0 + 1.3 * k, 1.0 - 0.7 * k, 0.4 * k);
    map.insertScan(roomScan(T, rng).points, T);
  }
}

struct Probe {
  std::vector<Vec3> points;
  std::vector<Mat3> covs;
};

Probe probeScan(const VoxelMapConfig& cfg, std::uint32_t seed) {
  std::mt19937 rng(seed);
  const Pose T = poseAt(0.7, -0.4, 2.0);
  const PointCloud scan = roomScan(T, rng, 300);
  Probe p;
  for (const Vec3& q : scan.points) {
    p.points.push_back(T * q);
    p.covs.push_back(T.R * rangeBearingCovariance(q, cfg.noise) * T.R.transpose());
  }
  return p;
}

const testing::ScenePlane& truePlaneOf(const Vec3& p) {
  const testing::ScenePlane* best = &kRoom[0];
  for (const auto& pl : kRoom) {
    if (std::abs(pl.normal.dot(p) - pl.offset) < std::abs(best->normal.dot(p) - best->offset)) best = &pl;
  }
  return *best;
}

TEST(VoxelMap, MatchesRecoverTheScenePlanesWithCalibratedVariance) {
  VoxelMapConfig cfg = baseConfig();
  cfg.background_refit = false;
  VoxelMap map(cfg);
  buildRoom(map, 3, 1);
  EXPECT_GT(map.numPlanes(), 200u);
  const Probe probe = probeScan(cfg, 99);
  const std::vector<PlaneMatch> matches = map.match(probe.points, probe.covs);
  std::size_t found = 0, right_normal = 0;
  double sum_z2 = 0.0;
  for (std::size_t i = 0; i < matches.size(); ++i) {
    if (!matches[i].found) continue;
    ++found;
    right_normal += std::abs(matches[i].normal.dot(truePlaneOf(probe.points[i]).normal)) > 0.98 ? 1 : 0;
    EXPECT_NEAR(matches[i].residual, matches[i].normal.dot(probe.points[i] - matches[i].center), 1e-12);
    sum_z2 += matches[i].residual * matches[i].residual / matches[i].variance;
  }
  EXPECT_GT(found, 0.85 * matches.size());
  // Points within a few σ of an edge may fairly match either face, and small leaves have
  // tilted but honestly uncertain normals (see the calibration test): most, not all.
  EXPECT_GT(right_normal, 0.95 * found);
  // The residuals normalised by their predicted σ have about unit variance (gated at 3σ,
  // which trims a normal's variance to 0.97).
  const double z_var = sum_z2 / found;
  EXPECT_GT(z_var, 0.6);
  EXPECT_LT(z_var, 1.4);
}

TEST(VoxelMap, CutsNonPlanarVoxelsIntoPlanarChildren) {
  // One voxel holding an edge: floor z = 0.1 and wall x = 0.7, 1 cm noise.
  std::mt19937 rng(12);
  std::normal_distribution<double> g(0.0, 0.01);
  std::vector<Vec3> pts;
  for (double a = 0.01; a < 1.0; a += 0.03) {
    for (double b = 0.01; b < 0.7; b += 0.03) pts.push_back(Vec3(b, a, 0.1 + g(rng)));
    for (double b = 0.12; b < 1.0; b += 0.03) pts.push_back(Vec3(0.7 + g(rng), a, b));
  }
  // Scan order inside a voxel is arbitrary; a grid order would feed leaves one row at a time.
  std::shuffle(pts.begin(), pts.end(), rng);
  const std::vector<Mat3> covs(pts.size(), 1e-4 * Mat3::Identity());
  std::vector<std::size_t> counts;
  for (int max_layer : {0, 1, 2}) {
    VoxelMapConfig cfg = baseConfig();
    cfg.max_layer = max_layer;
    cfg.background_refit = false;
    VoxelMap map(cfg);
    map.insert(pts, covs);
    EXPECT_EQ(map.numVoxels(), 1u);
    const std::vector<Plane> planes = map.planes();
    counts.push_back(planes.size());
    for (const Plane& pl : planes) {
      // Each plane is the floor or the wall, within its own predicted uncertainty.
      const double sigma = std::sqrt(pl.covariance.topLeftCorner<3, 3>().trace());
      const double angle = std::acos(std::min(1.0, std::max(std::abs(pl.normal.z()), std::abs(pl.normal.x()))));
      EXPECT_LT(angle, 4.0 * sigma + 1e-3) << "layer " << max_layer << " normal " << pl.normal.transpose();
      EXPECT_TRUE(std::abs(pl.center.z() - 0.1) < 0.03 || std::abs(pl.center.x() - 0.7) < 0.03)
          << pl.center.transpose();
    }
  }
  EXPECT_EQ(counts[0], 0u);  // the whole voxel is not a plane
  EXPECT_GE(counts[1], 4u);  // the four children away from the edge are
  EXPECT_GT(counts[2], counts[1]);
}

TEST(VoxelMap, PlaneNormalsAreCalibratedInAScannedRoom) {
  VoxelMapConfig cfg = baseConfig();
  cfg.background_refit = false;
  VoxelMap map(cfg);
  buildRoom(map, 3, 2);
  std::size_t outliers = 0;
  double z2 = 0.0;
  const std::vector<Plane> planes = map.planes();
  for (const Plane& pl : planes) {
    const double angle = std::acos(std::min(1.0, pl.normal.cwiseAbs().maxCoeff()));
    const double var = pl.covariance.topLeftCorner<3, 3>().trace();
    outliers += angle > 4.0 * std::sqrt(var) ? 1 : 0;
    z2 += angle * angle / var;
  }
  EXPECT_GT(planes.size(), 400u);
  EXPECT_LT(outliers, planes.size() / 50) << "normals off by more than 4σ";
  // Edges seen by a few points still bias some fits, hence the margin over the ideal 1.
  EXPECT_LT(z2 / planes.size(), 4.0);
}

TEST(VoxelMap, ResultsDoNotDependOnThreadsOrBackgroundTiming) {
  const Probe probe = probeScan(baseConfig(), 7);
  std::vector<Plane> reference_planes;
  std::vector<PlaneMatch> reference_matches;
  for (int threads : {1, 2, 3, 4}) {
    for (bool background : {false, true}) {
      VoxelMapConfig cfg = baseConfig();
      cfg.num_threads = threads;
      cfg.background_refit = background;
      VoxelMap map(cfg);
      buildRoom(map, 3, 5);
      map.waitForBackgroundWork();
      const std::vector<Plane> planes = map.planes();
      const std::vector<PlaneMatch> matches = map.match(probe.points, probe.covs);
      if (reference_planes.empty()) {
        reference_planes = planes;
        reference_matches = matches;
        continue;
      }
      ASSERT_EQ(planes.size(), reference_planes.size()) << threads << " threads";
      for (std::size_t i = 0; i < planes.size(); ++i) {
        ASSERT_EQ(planes[i].normal, reference_planes[i].normal);
        ASSERT_EQ(planes[i].center, reference_planes[i].center);
        ASSERT_EQ(planes[i].covariance, reference_planes[i].covariance);
      }
      for (std::size_t i = 0; i < matches.size(); ++i) {
        ASSERT_EQ(matches[i].found, reference_matches[i].found);
        ASSERT_EQ(matches[i].residual, reference_matches[i].residual);
        ASSERT_EQ(matches[i].variance, reference_matches[i].variance);
      }
    }
  }
}

TEST(VoxelMap, AKeptVoxelLookupGivesTheSameMatchesAndIsDroppedOnceThePlanesChange) {
  const Probe probe = probeScan(baseConfig(), 9);
  VoxelMapConfig cfg = baseConfig();
  cfg.background_refit = false;
  VoxelMap map(cfg);
  buildRoom(map, 2, 5);
  const auto same = [](const PlaneMatch& a, const PlaneMatch& b) {
    return a.found == b.found && a.normal == b.normal && a.center == b.center && a.residual == b.residual &&
           a.variance == b.variance;
  };
  // Each point with its own lookup, then again with it (kept), then with its neighbour's.
  std::vector<VoxelLookup> lookups(probe.points.size());
  std::size_t kept = 0;
  for (std::size_t i = 0; i < probe.points.size(); ++i) {
    const PlaneMatch plain = map.match(probe.points[i], probe.covs[i]);
    ASSERT_TRUE(same(map.match(probe.points[i], probe.covs[i], lookups[i]), plain)) << i;
    const VoxelLookup first = lookups[i];
    ASSERT_TRUE(same(map.match(probe.points[i], probe.covs[i], lookups[i]), plain)) << i;
    kept += first.planes != nullptr && lookups[i].planes == first.planes;
    VoxelLookup neighbours = lookups[i == 0 ? 0 : i - 1];
    ASSERT_TRUE(same(map.match(probe.points[i], probe.covs[i], neighbours), plain)) << i;
  }
  EXPECT_GT(kept, probe.points.size() / 2);
  // New planes: the old lookups are not used (their voxels' planes were replaced).
  buildRoom(map, 1, 11);
  const std::vector<PlaneMatch> fresh = map.match(probe.points, probe.covs);
  std::size_t changed = 0;
  for (std::size_t i = 0; i < probe.points.size(); ++i) {
    const VoxelLookup stale = lookups[i];
    ASSERT_TRUE(same(map.match(probe.points[i], probe.covs[i], lookups[i]), fresh[i])) << i;
    changed += stale.version != lookups[i].version;
  }
  EXPECT_EQ(changed, probe.points.size());
}

TEST(VoxelMap, MatchingDuringABackgroundRefitSeesOnlyPublishedPlanes) {
  const Probe probe = probeScan(baseConfig(), 8);
  VoxelMapConfig bg = baseConfig(), sync = baseConfig();
  sync.background_refit = false;
  VoxelMap background_map(bg), sync_map(sync);
  std::mt19937 rng_a(3), rng_b(3);
  const Pose T0 = poseAt(0, 0, 0), T1 = poseAt(1.5, 1.0, 0.8);
  const PointCloud s0 = roomScan(T0, rng_a), s1 = roomScan(T1, rng_a);
  background_map.insertScan(s0.points, T0);
  // Nothing is published until the refit is waited for.
  EXPECT_EQ(background_map.numPlanes(), 0u);
  background_map.insertScan(s1.points, T1);  // publishes s0's planes, refits s1 in the background
  sync_map.insertScan(roomScan(T0, rng_b).points, T0);
  EXPECT_EQ(background_map.numPlanes(), sync_map.numPlanes());
  for (int repeat = 0; repeat < 3; ++repeat) {
    const auto a = background_map.match(probe.points, probe.covs);
    const auto b = sync_map.match(probe.points, probe.covs);
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(a[i].found, b[i].found);
      ASSERT_EQ(a[i].residual, b[i].residual);
    }
  }
  background_map.waitForBackgroundWork();
  EXPECT_GT(background_map.numPlanes(), sync_map.numPlanes());
}

TEST(VoxelMap, EvictionKeepsMemoryFlatOnALongRun) {
  // An endless corridor: without eviction the map would grow with the distance driven.
  VoxelMapConfig cfg = baseConfig();
  VoxelMap map(cfg);
  std::mt19937 rng(9);
  const double radius = 15.0;
  std::vector<std::size_t> voxels, points;
  for (int step = 0; step < 60; ++step) {
    const Pose T{so3::Exp(Vec3(0, 0, 0.1 * std::sin(step))), Vec3(3.0 * step, 0.0, 0.0)};
    map.insertScan(corridorScan(T, rng, 30.0), T);
    map.removeFarFrom(T.t, radius);
    voxels.push_back(map.numVoxels());
    points.push_back(map.numStoredPoints());
  }
  const std::size_t mid_voxels = *std::max_element(voxels.begin() + 10, voxels.begin() + 30);
  const std::size_t late_voxels = *std::max_element(voxels.begin() + 30, voxels.end());
  EXPECT_LE(late_voxels, mid_voxels * 11 / 10);
  const std::size_t mid_points = *std::max_element(points.begin() + 10, points.begin() + 30);
  const std::size_t late_points = *std::max_element(points.begin() + 30, points.end());
  EXPECT_LE(late_points, mid_points * 11 / 10);
  // 180 m of corridor would need several times the voxels kept.
  EXPECT_LT(late_voxels, 4 * 2 * radius * 12);
  for (const Plane& pl : map.planes()) EXPECT_LT((pl.center - Vec3(177.0, 0, 0)).norm(), radius + 1.0);
}

TEST(VoxelMap, PlaneCountAndEvictionStayExactWhenSweepsAreSkipped) {
  // Small steps back and forth (most eviction sweeps are skipped: nothing can be out of reach),
  // then a jump (the sweep must run). After each call the kept planes lie within the radius
  // (plus a voxel's half diagonal: a plane's centre is inside its voxel) and the plane count
  // kept by insert/publish/evict equals the planes there are.
  VoxelMapConfig cfg = baseConfig();
  cfg.eviction_slack = 0.0;
  VoxelMap map(cfg);
  std::mt19937 rng(4);
  const double radius = 12.0, slack = 0.5 * std::sqrt(3.0) * cfg.voxel_size + 1e-9;
  auto check = [&](const Vec3& at) {
    const std::vector<Plane> planes = map.planes();
    EXPECT_EQ(map.numPlanes(), planes.size());
    for (const Plane& pl : planes) EXPECT_LE((pl.center - at).norm(), radius + slack);
  };
  for (int step = 0; step < 40; ++step) {
    const Pose T{so3::Exp(Vec3(0, 0, 0.05 * std::sin(step))), Vec3(0.3 * (step % 10), 0.0, 0.0)};
    map.insertScan(corridorScan(T, rng, 30.0), T);
    map.removeFarFrom(T.t, radius);
    check(T.t);
  }
  const std::size_t before = map.numVoxels();
  const Vec3 far(20.0, 0.0, 0.0);
  EXPECT_GT(map.removeFarFrom(far, radius), 0u);
  EXPECT_LT(map.numVoxels(), before);
  check(far);
  map.waitForBackgroundWork();
  check(far);
}

TEST(VoxelMap, EvictionSlackBoundsTheMapAndASweepCutsItToTheRadius) {
  // With a slack, voxels up to radius·(1 + slack) away may stay between sweeps (far fewer
  // sweeps), never farther; a sweep, when one runs, keeps only those within the radius.
  VoxelMapConfig cfg = baseConfig();
  cfg.eviction_slack = 0.5;
  VoxelMap map(cfg);
  std::mt19937 rng(6);
  const double radius = 10.0, half_diagonal = 0.5 * std::sqrt(3.0) * cfg.voxel_size + 1e-9;
  int sweeps_that_evicted = 0, calls_beyond_radius = 0;
  for (int step = 0; step < 30; ++step) {
    const Pose T{Mat3::Identity(), Vec3(1.0 * step, 0.0, 0.0)};
    // A range a little beyond the radius: each scan reaches past it, but not past the slack.
    map.insertScan(corridorScan(T, rng, 12.0), T);
    const std::size_t removed = map.removeFarFrom(T.t, radius);
    double farthest = 0.0;
    for (const Plane& pl : map.planes()) farthest = std::max(farthest, (pl.center - T.t).norm());
    EXPECT_LE(farthest, radius * (1.0 + cfg.eviction_slack) + half_diagonal) << "step " << step;
    if (removed > 0) {
      ++sweeps_that_evicted;
      EXPECT_LE(farthest, radius + half_diagonal) << "step " << step;
    }
    calls_beyond_radius += farthest > radius + half_diagonal ? 1 : 0;
  }
  EXPECT_GT(sweeps_that_evicted, 2);
  EXPECT_GT(calls_beyond_radius, 0) << "the slack never let a voxel stay: no sweep was skipped";
  cfg.eviction_slack = -0.1;
  EXPECT_THROW(VoxelMap{cfg}, std::invalid_argument);
}

TEST(VoxelMap, PublishedPlanesAreTheOctreesOwnAfterEveryInsert) {
  // The map republishes only the voxels whose refit changed their planes: after every insert its
  // planes must still be exactly those of octrees fed the same points (here, sparse scans
  // give most voxels a point or two per insert, below the refit threshold).
  const VoxelMapConfig cfg = baseConfig();
  VoxelMap map(cfg);
  std::map<VoxelKey, VoxelOctree> reference;
  std::mt19937 rng(21);
  for (int k = 0; k < 12; ++k) {
    const Pose T = poseAt(0.3 * k, -0.2 * k, 0.15 * k);
    const PointCloud scan = roomScan(T, rng, 120 + 10 * k);
    std::vector<Vec3> points;
    std::vector<Mat3> covs;
    for (const Vec3& q : scan.points) {
      points.push_back(T * q);
      covs.push_back(T.R * rangeBearingCovariance(q, cfg.noise) * T.R.transpose());
      const VoxelKey key = VoxelKey::of(points.back(), cfg.voxel_size);
      auto it = reference.find(key);
      if (it == reference.end()) {
        it = reference.emplace(key, VoxelOctree(0, key.center(cfg.voxel_size), 0.5 * cfg.voxel_size)).first;
      }
      it->second.add(points.back(), covs.back(), cfg);
    }
    map.insert(points, covs);
    map.waitForBackgroundWork();
    std::vector<Plane> expected;
    for (auto& [key, tree] : reference) {
      tree.refit(cfg);
      tree.collectPlanes(expected);
    }
    const std::vector<Plane> planes = map.planes();
    ASSERT_EQ(planes.size(), expected.size()) << "insert " << k;
    EXPECT_EQ(map.numPlanes(), expected.size());
    for (std::size_t i = 0; i < planes.size(); ++i) {
      ASSERT_EQ(planes[i].normal, expected[i].normal) << "insert " << k;
      ASSERT_EQ(planes[i].center, expected[i].center);
      ASSERT_EQ(planes[i].covariance, expected[i].covariance);
    }
  }
}

TEST(VoxelMap, KeysCutSpaceAsStdFloor) {
  // The map and the downsampling filter share VoxelKey::of; its floor must be std::floor's.
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-3e5, 3e5);
  std::vector<double> qs = {0.0, -0.0, 1.0, -1.0, 0.5, -0.5, 1e-300, -1e-300, 2147483647.0, -2147483648.0};
  for (double n = -5.0; n <= 5.0; n += 1.0) {
    qs.push_back(std::nextafter(n, -10.0));
    qs.push_back(std::nextafter(n, 10.0));
  }
  for (int i = 0; i < 10000; ++i) qs.push_back(u(rng));
  for (double q : qs) ASSERT_EQ(VoxelKey::floorOf(q), static_cast<std::int32_t>(std::floor(q))) << q;
  const VoxelKey k = VoxelKey::of(Vec3(-0.25, 0.75, -1.5), 0.5);
  EXPECT_EQ(k, (VoxelKey{-1, 1, -3}));
}

TEST(VoxelMap, RejectsBadInput) {
  VoxelMapConfig cfg = baseConfig();
  cfg.voxel_size = 0.0;
  EXPECT_THROW(VoxelMap{cfg}, std::invalid_argument);
  VoxelMap map(baseConfig());
  EXPECT_THROW(map.insert({Vec3(1, 2, 3)}, {}), std::invalid_argument);
  EXPECT_THROW(map.insert({Vec3(NAN, 2, 3)}, {Mat3::Identity()}), std::invalid_argument);
  EXPECT_EQ(map.numVoxels(), 0u);
  EXPECT_FALSE(map.match(Vec3(NAN, 0, 0), Mat3::Identity()).found);
  EXPECT_THROW(map.match(std::vector<Vec3>{Vec3::Zero()}, std::vector<Mat3>{}), std::invalid_argument);
}

}  // namespace
}  // namespace lviq
