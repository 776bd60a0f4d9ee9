#include "lviq/lidar/preprocessor.hpp"

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

#include "lviq/voxelmap/voxel_key.hpp"

namespace lviq {
namespace {

void fail(const std::string& what) { throw std::invalid_argument("LidarPreprocessorConfig: " + what); }

bool finite(const Vec3& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }

}  // namespace

void LidarPreprocessorConfig::validate() const {
  if (!(blind >= 0.0)) fail("blind must be >= 0, got " + std::to_string(blind));
  if (!(max_range > blind)) fail("max_range must exceed blind, got " + std::to_string(max_range));
  if (!(voxel_size >= 0.0)) fail("voxel_size must be >= 0, got " + std::to_string(voxel_size));
  if (point_stride < 1) fail("point_stride must be >= 1, got " + std::to_string(point_stride));
  if (!T_imu_lidar.R.allFinite() || !T_imu_lidar.t.allFinite() ||
      (T_imu_lidar.R.transpose() * T_imu_lidar.R - Mat3::Identity()).norm() > 1e-6) {
    fail("T_imu_lidar rotation is not a rotation matrix");
  }
}

std::vector<std::size_t> voxelDownsampleIndices(const std::vector<Vec3>& points, double voxel_size) {
  std::vector<std::size_t> kept;
  if (voxel_size <= 0.0) {
    kept.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) kept[i] = i;
    return kept;
  }
  // An open-addressing table (linear probing, at most half full, grown if voxels fill it) of
  // voxel -> the best point so far: a few allocations per scan instead of a node per voxel.
  constexpr std::uint32_t kEmpty = std::numeric_limits<std::uint32_t>::max();
  if (points.size() >= kEmpty) throw std::invalid_argument("voxelDownsampleIndices: too many points");
  struct Slot {
    VoxelKey key;
    std::uint32_t index = kEmpty;
    double dist2 = 0.0;
  };
  // Sized for a voxel per two points (scans hold more), so growing is rare.
  std::size_t capacity = 1024;
  while (capacity < points.size() / 2) capacity *= 2;
  std::vector<Slot> table(capacity);
  std::size_t used = 0;
  const auto slotOf = [](std::vector<Slot>& t, const VoxelKey& key) -> Slot& {
    const std::size_t mask = t.size() - 1;
    std::size_t h = VoxelKeyHash{}(key) & mask;
    while (t[h].index != kEmpty && t[h].key != key) h = (h + 1) & mask;
    return t[h];
  };
  // Consecutive returns of a scan often share a voxel: the last slot is tried before the hash.
  Slot* last = nullptr;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const VoxelKey key = VoxelKey::of(points[i], voxel_size);
    const double d2 = (points[i] - key.center(voxel_size)).squaredNorm();
    Slot* slot = last != nullptr && last->key == key ? last : &slotOf(table, key);
    last = slot;
    if (slot->index == kEmpty) {
      *slot = {key, static_cast<std::uint32_t>(i), d2};
      if (2 * ++used > table.size()) {
        std::vector<Slot> bigger(2 * table.size());
        for (const Slot& s : table) {
          if (s.index != kEmpty) slotOf(bigger, s.key) = s;
        }
        table.swap(bigger);
        last = nullptr;
      }
    } else if (d2 < slot->dist2) {
      // Strictly nearer wins, so ties keep the lower index whatever the table order.
      slot->index = static_cast<std::uint32_t>(i);
      slot->dist2 = d2;
    }
  }
  std::vector<char> keep(points.size(), 0);
  for (const Slot& slot : table) {
    if (slot.index != kEmpty) keep[slot.index] = 1;
  }
  kept.reserve(used);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (keep[i]) kept.push_back(i);
  }
  return kept;
}

LidarPreprocessor::LidarPreprocessor(LidarPreprocessorConfig config) : config_(std::move(config)) {
  config_.validate();
}

PreprocessResult LidarPreprocessor::process(const PointCloud& raw, const PoseTimeline* poses,
                                            std::optional<double> scan_end) const {
  raw.checkConsistent();
  PreprocessResult result;
  PreprocessStats& stats = result.stats;
  stats.input = raw.size();

  // 1. Stride, finiteness and range, in the LiDAR frame where range has its meaning.
  PointCloud kept;
  kept.stamp = raw.stamp;
  kept.points.reserve(raw.size());
  if (!raw.time.empty()) kept.time.reserve(raw.size());
  if (!raw.intensity.empty()) kept.intensity.reserve(raw.size());
  const double blind2 = config_.blind * config_.blind;
  const double max2 = config_.max_range * config_.max_range;
  // The stride by a countdown: a division per return cost more than the rest of this loop.
  const std::size_t stride = static_cast<std::size_t>(config_.point_stride);
  std::size_t to_next = 0;  // returns to skip before the next kept one
  for (std::size_t i = 0; i < raw.size(); ++i) {
    if (to_next > 0) {
      --to_next;
      ++stats.stride_skipped;
      continue;
    }
    to_next = stride - 1;
    const Vec3& p = raw.points[i];
    const double offset = raw.time.empty() ? 0.0 : raw.time[i];
    if (!finite(p) || !std::isfinite(offset)) {
      ++stats.non_finite;
      continue;
    }
    const double r2 = p.squaredNorm();
    if (r2 < blind2 || r2 > max2) {
      ++stats.out_of_range;
      continue;
    }
    kept.points.push_back(p);
    if (!raw.time.empty()) kept.time.push_back(offset);
    if (!raw.intensity.empty()) kept.intensity.push_back(raw.intensity[i]);
  }

  // 2. Motion compensation to the scan end (eq. 7), or only the change of frame.
  result.scan_end = scan_end.value_or(scanEndTime(kept.empty() ? raw : kept));
  if (poses != nullptr) {
    DeskewResult deskewed =
        deskewToScanEnd(std::move(kept), *poses, config_.T_imu_lidar, result.scan_end, config_.output_frame);
    kept = std::move(deskewed.cloud);
    stats.deskewed = true;
    stats.extrapolated = deskewed.extrapolated;
  } else if (config_.output_frame == DeskewFrame::kImu) {
    for (Vec3& p : kept.points) p = config_.T_imu_lidar * p;
  }

  // 3. Downsampling, after deskew so that the cells are cut in one consistent frame.
  const std::vector<std::size_t> idx = voxelDownsampleIndices(kept.points, config_.voxel_size);
  PointCloud& out = result.cloud;
  out.stamp = kept.stamp;
  out.points.reserve(idx.size());
  if (!kept.time.empty()) out.time.reserve(idx.size());
  if (!kept.intensity.empty()) out.intensity.reserve(idx.size());
  for (std::size_t i : idx) {
    out.points.push_back(kept.points[i]);
    if (!kept.time.empty()) out.time.push_back(kept.time[i]);
    if (!kept.intensity.empty()) out.intensity.push_back(kept.intensity[i]);
  }
  stats.downsampled = kept.size() - out.size();
  stats.output = out.size();
  if (stats.deskewed && stats.extrapolated > 0) {
    // Count only the survivors, so the figure describes the points the filter will use.
    std::size_t n = 0;
    for (std::size_t i = 0; i < out.size(); ++i) n += poses->covers(out.pointTime(i)) ? 0 : 1;
    stats.extrapolated = n;
  }
  return result;
}

}  // namespace lviq
