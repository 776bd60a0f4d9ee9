#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>
#include <random>

#include "lviq/math/so3.hpp"
#include "lviq/vision/superpixel_depth.hpp"

namespace lviq {
namespace {

PinholeRadtanCamera camera() {
  return PinholeRadtanCamera(640, 480, 400, 400, 320, 240, {-0.05, 0.01, 0.0005, -0.0003, 0.0});
}

TEST(DepthNdt, PlanePatchGivesItsCentreNormalAndSpread) {
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> side(-0.5, 0.5);
  std::normal_distribution<double> noise(0.0, 0.003);
  const Mat3 R = so3::Exp(Vec3(0.4, -0.3, 0.2));  // plane axes: columns 0, 1 in-plane, 2 normal
  const Vec3 centre(1.0, -2.0, 5.0);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 4000; ++i) points.push_back(centre + R * Vec3(side(rng), side(rng), noise(rng)));
  SuperpixelDepthOptions options;
  const auto cell = fitNdtCell(points, options);
  ASSERT_TRUE(cell.has_value());
  EXPECT_EQ(cell->num_points, 4000);
  EXPECT_LT((cell->mean - centre).norm(), 0.02);
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(cell->covariance);
  // Uniform over 1 m: variance 1/12 in the plane; across it the noise (9e-6 m²) is raised
  // to 1% of the largest eigenvalue.
  EXPECT_NEAR(eig.eigenvalues()(2), 1.0 / 12.0, 0.005);
  EXPECT_NEAR(eig.eigenvalues()(1), 1.0 / 12.0, 0.005);
  EXPECT_NEAR(eig.eigenvalues()(0), 0.01 * eig.eigenvalues()(2), 1e-9);
  EXPECT_GT(std::abs(eig.eigenvectors().col(0).dot(R.col(2))), 0.9999);
  EXPECT_LT((cell->covariance * cell->information - Mat3::Identity()).norm(), 1e-9);
  points.resize(options.min_points - 1);
  EXPECT_FALSE(fitNdtCell(points, options).has_value());
}

// Three vertical bands of different grey levels and textures, each the image of its own plane.
struct BandScene {
  cv::Mat image;
  std::vector<Vec3> normals;
  std::vector<double> offsets;  // plane k: normal·X = offset (camera frame)
  int band(double u) const { return u < 213 ? 0 : (u < 426 ? 1 : 2); }
};

BandScene bandScene() {
  BandScene s;
  s.image = cv::Mat(480, 640, CV_8UC1);
  cv::RNG rng(42);
  const int base[3] = {40, 130, 220};
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      const int b = s.band(u);
      s.image.at<uint8_t>(v, u) = cv::saturate_cast<uint8_t>(base[b] + rng.uniform(-12, 13));
    }
  }
  s.normals = {Vec3(0, 0, 1), Vec3(0.3, 0.0, 1.0).normalized(), Vec3(-0.4, 0.2, 1.0).normalized()};
  s.offsets = {3.0, 4.0, 6.0};
  return s;
}

TEST(DepthSuperpixel, GroupsPointsPerSuperpixelAndEachCellFitsItsPlane) {
  const BandScene scene = bandScene();
  const PinholeRadtanCamera cam = camera();
  // A world frame away from the camera: the cells come out in the frame of the points.
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
  T_world_cam.linear() = so3::Exp(Vec3(0.1, -0.5, 0.3));
  T_world_cam.translation() = Vec3(10.0, -3.0, 1.5);
  // LiDAR-like points: every 6th pixel, at least 6 px from band borders, on the band's plane.
  std::vector<Vec3> points_world;
  std::vector<int> truth;
  for (int v = 3; v < 480; v += 6) {
    for (int u = 3; u < 640; u += 6) {
      if (std::abs(u - 213) < 6 || std::abs(u - 426) < 6) continue;
      const int b = scene.band(u);
      const Vec3 ray = cam.unproject(Vec2(u, v));
      const Vec3 p = ray * scene.offsets[b] / scene.normals[b].dot(ray);
      points_world.push_back(T_world_cam * p);
      truth.push_back(b);
    }
  }
  points_world.push_back(T_world_cam * Vec3(0.0, 0.0, -2.0));  // behind the camera
  points_world.push_back(T_world_cam * Vec3(50.0, 0.0, 1.0));  // far outside the field of view
  Eigen::Matrix3Xd points(3, points_world.size());
  for (size_t i = 0; i < points_world.size(); ++i) points.col(static_cast<Eigen::Index>(i)) = points_world[i];

  SuperpixelDepthGrouper grouper(cam);
  const SuperpixelDepthMap map = grouper.compute(scene.image, T_world_cam.inverse(), points);
  EXPECT_EQ(map.point_labels[points_world.size() - 2], -1);
  EXPECT_EQ(map.point_labels[points_world.size() - 1], -1);
  EXPECT_GT(map.num_superpixels, 50);
  ASSERT_GT(map.cells.size(), 50u);
  // SEEDS follows the band edges: (nearly) every cell holds points of one plane, and its
  // mean lies on that plane (exactly: a mean of coplanar points).
  int pure = 0;
  for (const NdtCell& cell : map.cells) {
    int counts[3] = {0, 0, 0};
    for (size_t i = 0; i < truth.size(); ++i) {
      if (map.point_labels[i] == cell.superpixel) ++counts[truth[i]];
    }
    const int b = static_cast<int>(std::max_element(counts, counts + 3) - counts);
    EXPECT_EQ(counts[0] + counts[1] + counts[2], cell.num_points);
    if (counts[b] != cell.num_points) continue;
    ++pure;
    const Vec3 mean_cam = T_world_cam.inverse() * cell.mean;
    EXPECT_NEAR(scene.normals[b].dot(mean_cam), scene.offsets[b], 1e-9 * scene.offsets[b]);
    // The thinnest direction of a pure cell is the plane's normal.
    const Eigen::SelfAdjointEigenSolver<Mat3> eig(T_world_cam.linear().transpose() * cell.covariance *
                                                  T_world_cam.linear());
    EXPECT_GT(std::abs(eig.eigenvectors().col(0).dot(scene.normals[b])), 0.95);
  }
  EXPECT_GE(pure, static_cast<int>(0.95 * map.cells.size()));
  // A feature in the middle of a band finds a cell of that band's plane.
  for (int b = 0; b < 3; ++b) {
    const Vec2 pixel(106 + 213 * b, 240);
    const int index = map.cellAt(pixel);
    ASSERT_GE(index, 0);
    const Vec3 mean_cam = T_world_cam.inverse() * map.cells[static_cast<size_t>(index)].mean;
    EXPECT_NEAR(scene.normals[b].dot(mean_cam), scene.offsets[b], 1e-9 * scene.offsets[b]);
  }
  EXPECT_EQ(map.cellAt(Vec2(-5, 10)), -1);
}

TEST(DepthSuperpixel, SegmentationIsDeterministicAndChecksItsInput) {
  const BandScene scene = bandScene();
  SuperpixelDepthGrouper a(camera()), b(camera());
  const cv::Mat la = a.segment(scene.image), lb = b.segment(scene.image);
  EXPECT_EQ(cv::countNonZero(la != lb), 0);
  EXPECT_EQ(la.cols, 320);
  EXPECT_THROW(a.segment(cv::Mat(100, 100, CV_8UC1)), std::invalid_argument);
  EXPECT_THROW(a.group(cv::Mat(240, 320, CV_8UC1), Eigen::Isometry3d::Identity(), Eigen::Matrix3Xd(3, 0)),
               std::invalid_argument);
}

// The labels step may run ahead, on another thread (VikoModule::track): its labels must stay
// the caller's after the next image, and must not depend on the images segmented before.
TEST(DepthSuperpixel, LabelsAreTheCallersAndIndependentOfEarlierImages) {
  const BandScene scene = bandScene();
  cv::Mat other;
  cv::flip(scene.image, other, 1);
  SuperpixelDepthGrouper a(camera()), fresh(camera());
  const cv::Mat first = a.segment(scene.image);
  const cv::Mat kept = first.clone();
  const cv::Mat second = a.segment(other);
  EXPECT_GT(cv::countNonZero(first != second), 0);  // different images, different labels
  EXPECT_EQ(cv::countNonZero(first != kept), 0);    // the second segmentation left the first alone
  EXPECT_EQ(cv::countNonZero(a.segment(scene.image) != fresh.segment(scene.image)), 0);
}

// compute() is segment() then group(): the same cells, bit for bit.
TEST(DepthSuperpixel, ComputeIsGroupOfSegment) {
  const BandScene scene = bandScene();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0), z(1.0, 8.0);
  Eigen::Matrix3Xd points(3, 5000);
  for (Eigen::Index i = 0; i < points.cols(); ++i) points.col(i) = Vec3(u(rng), u(rng), z(rng));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = so3::Exp(Vec3(0.02, -0.03, 0.01));
  SuperpixelDepthGrouper one(camera()), two(camera());
  const SuperpixelDepthMap a = one.compute(scene.image, T, points);
  const SuperpixelDepthMap b = two.group(two.segment(scene.image), T, points);
  ASSERT_GT(a.cells.size(), 20u);
  ASSERT_EQ(a.cells.size(), b.cells.size());
  EXPECT_EQ(a.point_labels, b.point_labels);
  EXPECT_EQ(a.cell_of_label, b.cell_of_label);
  for (size_t k = 0; k < a.cells.size(); ++k) {
    EXPECT_EQ(a.cells[k].mean, b.cells[k].mean);
    EXPECT_EQ(a.cells[k].information, b.cells[k].information);
  }
}

}  // namespace
}  // namespace lviq
