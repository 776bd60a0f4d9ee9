// Preprocessing: stride, non-finite and range filters with counts that add up, voxel
// downsampling that keeps real measurements, and deskew through the same entry point.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>

#include "lviq/lidar/preprocessor.hpp"
#include "lviq/voxelmap/voxel_key.hpp"

namespace lviq {
namespace {

PointCloud randomCloud(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-30.0, 30.0);
  PointCloud c;
  c.stamp = 5.0;
  for (int i = 0; i < n; ++i) {
    c.points.push_back(Vec3(u(rng), u(rng), 0.1 * u(rng)));
    c.time.push_back(0.1 * i / n);
    c.intensity.push_back(static_cast<float>(i % 255));
  }
  return c;
}

TEST(LidarPreprocessor, FiltersAndAccountsForEveryPoint) {
  PointCloud c;
  c.points = {Vec3(0.1, 0, 0),    Vec3(5, 0, 0),  Vec3(NAN, 0, 0), Vec3(200, 0, 0),
              Vec3(0, 7, 0),      Vec3(0, 0, 9),  Vec3(3, 3, 3),   Vec3(INFINITY, 1, 1)};
  c.time = {0.0, 0.01, 0.02, 0.03, 0.04, NAN, 0.06, 0.07};
  LidarPreprocessorConfig cfg;
  cfg.blind = 0.5;
  cfg.max_range = 100.0;
  cfg.voxel_size = 0.0;
  cfg.output_frame = DeskewFrame::kLidar;
  const PreprocessResult r = LidarPreprocessor(cfg).process(c);
  EXPECT_EQ(r.stats.input, 8u);
  EXPECT_EQ(r.stats.non_finite, 3u);   // NaN x, NaN time, inf
  EXPECT_EQ(r.stats.out_of_range, 2u); // 0.1 m and 200 m
  EXPECT_EQ(r.stats.output, 3u);
  EXPECT_FALSE(r.stats.deskewed);
  EXPECT_EQ(r.cloud.points, (std::vector<Vec3>{Vec3(5, 0, 0), Vec3(0, 7, 0), Vec3(3, 3, 3)}));
  EXPECT_EQ(r.cloud.time, (std::vector<double>{0.01, 0.04, 0.06}));
  EXPECT_DOUBLE_EQ(r.scan_end, 0.06);

  cfg.point_stride = 2;
  const PreprocessResult s = LidarPreprocessor(cfg).process(c);
  EXPECT_EQ(s.stats.stride_skipped, 4u);
  EXPECT_EQ(s.stats.stride_skipped + s.stats.non_finite + s.stats.out_of_range + s.stats.output, 8u);
}

TEST(LidarPreprocessor, AStrideKeepsEveryNthReturnCountedFromTheFirst) {
  std::mt19937 rng(3);
  const PointCloud c = randomCloud(100, rng);
  LidarPreprocessorConfig cfg;
  cfg.voxel_size = 0.0;
  cfg.blind = 0.0;
  cfg.output_frame = DeskewFrame::kLidar;
  for (const int stride : {1, 3, 7}) {
    cfg.point_stride = stride;
    const PreprocessResult r = LidarPreprocessor(cfg).process(c);
    std::vector<Vec3> expected;
    for (std::size_t i = 0; i < c.size(); i += stride) expected.push_back(c.points[i]);
    EXPECT_EQ(r.cloud.points, expected) << "stride " << stride;
    EXPECT_EQ(r.stats.stride_skipped, c.size() - expected.size());
  }
}

TEST(LidarPreprocessor, DownsamplingKeepsOneMeasuredPointPerVoxelWhateverTheOrder) {
  std::mt19937 rng(4);
  PointCloud c = randomCloud(20000, rng);
  LidarPreprocessorConfig cfg;
  const double size = 3.0;
  cfg.voxel_size = size;
  cfg.output_frame = DeskewFrame::kLidar;
  const PreprocessResult r = LidarPreprocessor(cfg).process(c);
  EXPECT_EQ(r.stats.output + r.stats.downsampled + r.stats.out_of_range, 20000u);
  EXPECT_LT(r.stats.output, 2000u);
  std::vector<VoxelKey> keys;
  for (const Vec3& p : r.cloud.points) {
    keys.push_back(VoxelKey::of(p, size));
    // An input point, not a centroid.
    EXPECT_NE(std::find(c.points.begin(), c.points.end(), p), c.points.end());
  }
  std::sort(keys.begin(), keys.end());
  EXPECT_EQ(std::adjacent_find(keys.begin(), keys.end()), keys.end()) << "two points in one voxel";
  // The same points survive a shuffled scan.
  std::vector<std::size_t> perm(c.size());
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = i;
  std::shuffle(perm.begin(), perm.end(), rng);
  PointCloud shuffled = c;
  for (std::size_t i = 0; i < perm.size(); ++i) {
    shuffled.points[i] = c.points[perm[i]];
    shuffled.time[i] = c.time[perm[i]];
    shuffled.intensity[i] = c.intensity[perm[i]];
  }
  std::vector<Vec3> a = r.cloud.points, b = LidarPreprocessor(cfg).process(shuffled).cloud.points;
  auto lex = [](const Vec3& x, const Vec3& y) { return std::lexicographical_compare(x.data(), x.data() + 3, y.data(), y.data() + 3); };
  std::sort(a.begin(), a.end(), lex);
  std::sort(b.begin(), b.end(), lex);
  EXPECT_EQ(a, b);
  // Every kept point is the input point of its voxel nearest the voxel centre.
  for (std::size_t i = 0; i < r.cloud.size(); i += 50) {
    const VoxelKey k = VoxelKey::of(r.cloud.points[i], size);
    const double d = (r.cloud.points[i] - k.center(size)).norm();
    for (const Vec3& p : c.points) {
      if (VoxelKey::of(p, size) == k) {
        EXPECT_GE((p - k.center(size)).norm(), d);
      }
    }
  }
}

// A plain ordered-map reference of voxelDownsampleIndices.
std::vector<std::size_t> referenceDownsample(const std::vector<Vec3>& points, double size) {
  std::map<VoxelKey, std::size_t> best;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const VoxelKey k = VoxelKey::of(points[i], size);
    const auto it = best.find(k);
    if (it == best.end() || (points[i] - k.center(size)).squaredNorm() < (points[it->second] - k.center(size)).squaredNorm()) {
      best[k] = i;
    }
  }
  std::vector<std::size_t> expected;
  for (const auto& [k, i] : best) expected.push_back(i);
  std::sort(expected.begin(), expected.end());
  return expected;
}

TEST(LidarPreprocessor, DownsampleIndicesEqualAReferenceWithTiesToTheLowestIndex) {
  // Negative coordinates, exact duplicates (a tie: the lower index stays), many points per
  // voxel, more voxels than the table first holds; then runs of consecutive points in one
  // voxel and back, as a scan's neighbouring returns (the filter's last-slot shortcut).
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(-7.0, 7.0), jitter(-0.08, 0.08);
  std::vector<Vec3> points;
  for (int i = 0; i < 5000; ++i) points.push_back(Vec3(u(rng), u(rng), 0.3 * u(rng)));
  for (int i = 0; i < 500; ++i) points.push_back(points[static_cast<std::size_t>(i) * 7]);
  const double size = 0.5;
  EXPECT_EQ(voxelDownsampleIndices(points, size), referenceDownsample(points, size));
  std::vector<Vec3> runs;
  for (int i = 0; i < 3000; ++i) {
    const Vec3 base = points[static_cast<std::size_t>(i) % 40];
    for (int k = 0; k < 1 + i % 5; ++k) runs.push_back(base + Vec3(jitter(rng), jitter(rng), jitter(rng)));
    if (i % 3 == 0) runs.push_back(base);  // an exact repeat right after its neighbours
  }
  EXPECT_EQ(voxelDownsampleIndices(runs, size), referenceDownsample(runs, size));
  EXPECT_EQ(voxelDownsampleIndices(points, 0.0).size(), points.size());
  EXPECT_TRUE(voxelDownsampleIndices({}, size).empty());
}

TEST(LidarPreprocessor, DeskewsIntoTheImuFrame) {
  // A sensor turning at 2 rad/s: a point seen at t is rotated back by the turn left until the end.
  LidarPreprocessorConfig cfg;
  cfg.voxel_size = 0.0;
  cfg.T_imu_lidar = {so3::Exp(Vec3(0, 0, 0.3)), Vec3(0.2, 0, 0.1)};
  PointCloud c;
  c.stamp = 10.0;
  c.points = {Vec3(10, 0, 0), Vec3(0, 10, 0)};
  c.time = {0.0, 0.1};
  std::vector<TimedPose> samples;
  for (int k = 0; k <= 4; ++k) samples.push_back({10.0 + 0.05 * k, so3::Exp(Vec3(0, 0, 0.1 * k)), Vec3::Zero()});
  const PoseTimeline poses(samples);
  const PreprocessResult r = LidarPreprocessor(cfg).process(c, &poses);
  EXPECT_TRUE(r.stats.deskewed);
  EXPECT_DOUBLE_EQ(r.scan_end, 10.1);
  const Vec3 first_expected = so3::Exp(Vec3(0, 0, -0.2)) * (cfg.T_imu_lidar * c.points[0]);
  EXPECT_LT((r.cloud.points[0] - first_expected).norm(), 1e-9);
  EXPECT_LT((r.cloud.points[1] - cfg.T_imu_lidar * c.points[1]).norm(), 1e-9);
}

TEST(LidarPreprocessor, RejectsBadConfigAndMalformedClouds) {
  LidarPreprocessorConfig cfg;
  cfg.max_range = 0.1;
  EXPECT_THROW(LidarPreprocessor{cfg}, std::invalid_argument);
  cfg = {};
  cfg.point_stride = 0;
  EXPECT_THROW(LidarPreprocessor{cfg}, std::invalid_argument);
  cfg = {};
  cfg.T_imu_lidar.R(0, 0) = 2.0;
  EXPECT_THROW(LidarPreprocessor{cfg}, std::invalid_argument);
  PointCloud c;
  c.points = {Vec3(1, 2, 3)};
  c.intensity = {1.0f, 2.0f};
  EXPECT_THROW(LidarPreprocessor({}).process(c), std::invalid_argument);
  EXPECT_EQ(LidarPreprocessor({}).process(PointCloud{}).stats.output, 0u);
}

}  // namespace
}  // namespace lviq
