#include "lviq/voxelmap/voxel_map.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace lviq {
namespace {

void fail(const std::string& what) { throw std::invalid_argument("VoxelMapConfig: " + what); }

// Points per chunk of match(): small enough that a helper descheduled mid-chunk delays the
// caller little, large enough that taking a chunk costs nothing beside matching it.
constexpr std::size_t kMatchChunk = 128;

}  // namespace

void VoxelMapConfig::validate() const {
  if (!(voxel_size > 0.0)) fail("voxel_size must be > 0, got " + std::to_string(voxel_size));
  if (max_layer < 0 || max_layer > 8) fail("max_layer must be in [0, 8], got " + std::to_string(max_layer));
  if (min_points_to_fit < 3) fail("min_points_to_fit must be >= 3, got " + std::to_string(min_points_to_fit));
  if (max_points_per_leaf < min_points_to_fit) fail("max_points_per_leaf must be >= min_points_to_fit");
  if (refit_min_new_points < 1) fail("refit_min_new_points must be >= 1");
  if (!(planarity.max_thickness_var > 0.0) || !(planarity.noise_ratio > 0.0) || !(planarity.min_aspect >= 0.0)) {
    fail("planarity bounds must be positive");
  }
  if (num_threads < 1) fail("num_threads must be >= 1, got " + std::to_string(num_threads));
  if (!(match_sigma_num > 0.0) || !(match_radius_factor > 0.0)) fail("match factors must be > 0");
  if (!(noise.range_sigma > 0.0) || !(noise.bearing_sigma >= 0.0)) fail("noise sigmas must be positive");
  if (!(eviction_slack >= 0.0)) fail("eviction_slack must be >= 0, got " + std::to_string(eviction_slack));
}

VoxelMap::Voxel::Voxel(const VoxelKey& k, double size) : key(k), tree(0, k.center(size), 0.5 * size) {}

VoxelMap::VoxelMap(VoxelMapConfig config)
    : config_((config.validate(), std::move(config))),
      match_radius_factor2_(config_.match_radius_factor * config_.match_radius_factor),
      shards_(kNumShards),
      dirty_(kNumShards),
      by_shard_(kNumShards),
      pool_(config_.num_threads - 1, "lviq-map-match"),
      background_("lviq-map-refit") {}

VoxelMap::~VoxelMap() {
  try {
    background_.wait();
  } catch (...) {
    // A failed job has nothing left to report to once the map is going away.
  }
}

std::size_t VoxelMap::shardOf(const VoxelKey& key) const {
  // The top bits: the buckets inside a shard use the low ones.
  return static_cast<std::size_t>(static_cast<std::uint64_t>(VoxelKeyHash{}(key)) >> 58) % kNumShards;
}

void VoxelMap::insert(std::vector<Vec3> points, std::vector<Mat3> covs) {
  if (points.size() != covs.size()) {
    throw std::invalid_argument("VoxelMap::insert: " + std::to_string(points.size()) + " points but " +
                                std::to_string(covs.size()) + " covariances");
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite() || !covs[i].allFinite()) {
      throw std::invalid_argument("VoxelMap::insert: point " + std::to_string(i) + " is not finite");
    }
  }
  waitForBackgroundWork();  // the last insert's planes become visible, its buffers free
  input_points_ = std::move(points);
  input_covs_ = std::move(covs);
  // The keys here, on the caller's thread: removeFarFrom's bound must include this insert.
  input_keys_.resize(input_points_.size());
  double reach2 = 0.0;
  for (std::size_t i = 0; i < input_points_.size(); ++i) {
    input_keys_[i] = VoxelKey::of(input_points_[i], config_.voxel_size);
    if (swept_) reach2 = std::max(reach2, (input_keys_[i].center(config_.voxel_size) - sweep_center_).squaredNorm());
  }
  sweep_reach_ = std::max(sweep_reach_, std::sqrt(reach2));
  if (config_.background_refit) {
    shards_ready_.store(false, std::memory_order_relaxed);  // until the job has bucketed the input
    background_.submit([this] { addAndRefit(); });
  } else {
    addAndRefit();
    publish();
  }
}

void VoxelMap::addAndRefit() {
  // Bucket by shard in input order, so each voxel receives its points in the same order
  // whatever the number of workers.
  for (auto& list : by_shard_) list.clear();
  for (std::size_t i = 0; i < input_keys_.size(); ++i) {
    by_shard_[shardOf(input_keys_[i])].push_back(static_cast<std::uint32_t>(i));
  }
  // Shard by shard, each on whichever worker takes it: a voxel lives in one shard, so each
  // gets its points in input order and its refit alone, whatever the worker.
  if (!config_.background_refit) {
    pool_.run(kNumShards, 1, [this](std::size_t first, std::size_t last) {
      for (std::size_t s = first; s < last; ++s) addAndRefitShard(s);
    });
    return;
  }
  // In the background the job's thread works alone (beside it the caller has its own work on a
  // 2-core machine; a third thread would only preempt it) until the caller waits: then the
  // caller takes the shards left (waitForBackgroundWork).
  next_shard_.store(0, std::memory_order_relaxed);
  shards_ready_.store(true, std::memory_order_release);
  takeShards();
}

void VoxelMap::takeShards() {
  for (std::size_t s; (s = next_shard_.fetch_add(1, std::memory_order_relaxed)) < kNumShards;) addAndRefitShard(s);
}

void VoxelMap::addAndRefitShard(std::size_t s) {
  Shard& shard = shards_[s];
  // Neighbouring returns of a scan often share a voxel: the last one is tried before the hash.
  Voxel* voxel = nullptr;
  for (std::uint32_t i : by_shard_[s]) {
    const VoxelKey& key = input_keys_[i];
    if (voxel == nullptr || voxel->key != key) {
      auto& slot = shard[key];
      if (!slot) slot = std::make_unique<Voxel>(key, config_.voxel_size);
      voxel = slot.get();
    }
    if (voxel->tree.add(input_points_[i], input_covs_[i], config_) && !voxel->queued) {
      voxel->queued = true;
      dirty_[s].push_back(voxel);
    }
  }
  for (Voxel* voxel : dirty_[s]) {
    voxel->tree.refit(config_);
    voxel->pending.clear();
    voxel->tree.collectPlanes(voxel->pending);
  }
}

void VoxelMap::insertScan(const std::vector<Vec3>& points_lidar, const Pose& T_world_lidar) {
  std::vector<Vec3> points(points_lidar.size());
  std::vector<Mat3> covs(points_lidar.size());
  for (std::size_t i = 0; i < points_lidar.size(); ++i) {
    points[i] = T_world_lidar * points_lidar[i];
    covs[i] = T_world_lidar.R * rangeBearingCovariance(points_lidar[i], config_.noise) * T_world_lidar.R.transpose();
  }
  insert(std::move(points), std::move(covs));
}

void VoxelMap::publish() {
  ++published_version_;
  for (auto& list : dirty_) {
    for (Voxel* voxel : list) {
      voxel->queued = false;
      // Through the voxel's own pointer to its entry: no lookup for the thousands of voxels a
      // scan touches (this runs on the caller's thread, before the next match).
      if (voxel->published != nullptr) num_published_ -= voxel->published->size();
      if (voxel->pending.empty()) {
        if (voxel->published != nullptr) published_.erase(voxel->key);
        voxel->published = nullptr;
        continue;
      }
      num_published_ += voxel->pending.size();
      if (voxel->published == nullptr) voxel->published = &published_[voxel->key];
      voxel->published->swap(voxel->pending);  // the old planes' storage is reused by the next refit
    }
    list.clear();
  }
}

void VoxelMap::waitForBackgroundWork() {
  // Help rather than block: the shards the job has not taken yet are done here, by the caller
  // and the pool's helpers (idle now), each taking shards until none is left.
  if (shards_ready_.load(std::memory_order_acquire)) {
    pool_.run(pool_.helpers() + 1, 1, [this](std::size_t, std::size_t) { takeShards(); });
  }
  background_.wait();
  publish();
}

std::size_t VoxelMap::removeFarFrom(const Vec3& position, double radius) {
  // Every centre c has |c − p| ≤ |c − sweep_center_| + |sweep_center_ − p| ≤ sweep_reach_ + moved;
  // the margin keeps rounding from skipping a voxel the sweep's own test would drop.
  const double moved = (position - sweep_center_).norm();
  const double reach = radius * (1.0 + config_.eviction_slack);
  if (swept_ && sweep_reach_ + moved <= reach * (1.0 - 1e-9) - 1e-9) return 0;
  waitForBackgroundWork();
  ++published_version_;
  std::size_t removed = 0;
  const double r2 = radius * radius;
  double reach2 = 0.0;
  for (Shard& shard : shards_) {
    for (auto it = shard.begin(); it != shard.end();) {
      const double d2 = (it->first.center(config_.voxel_size) - position).squaredNorm();
      if (d2 > r2) {
        if (it->second->published != nullptr) {
          num_published_ -= it->second->published->size();
          published_.erase(it->first);
        }
        it = shard.erase(it);
        ++removed;
      } else {
        reach2 = std::max(reach2, d2);
        ++it;
      }
    }
  }
  swept_ = true;
  sweep_center_ = position;
  sweep_reach_ = std::sqrt(reach2);
  return removed;
}

const std::vector<Plane>* VoxelMap::publishedPlanes(const VoxelKey& key) const {
  const auto it = published_.find(key);
  return it == published_.end() ? nullptr : &it->second;
}

void VoxelMap::bestOf(const std::vector<Plane>* planes, const Vec3& p, const Mat3& cov, PlaneMatch& best,
                      double& best_prob) const {
  if (planes == nullptr) return;
  for (const Plane& plane : *planes) {
    const double dist = plane.signedDistance(p);
    const double in_plane2 = (p - plane.center).squaredNorm() - dist * dist;
    // The plane's extent is √λ2 (Plane::radius), compared squared.
    if (in_plane2 > match_radius_factor2_ * std::max(plane.eigenvalues(2), 0.0)) continue;
    const double var = plane.distanceVariance(p, cov);
    if (!(var > 0.0) || std::abs(dist) > config_.match_sigma_num * std::sqrt(var)) continue;
    const double prob = std::exp(-0.5 * dist * dist / var) / std::sqrt(var);
    if (prob > best_prob) {
      best_prob = prob;
      best = {true, plane.normal, plane.center, dist, var};
    }
  }
}

PlaneMatch VoxelMap::match(const Vec3& p, const Mat3& cov) const { return matchOne(p, cov, nullptr); }

PlaneMatch VoxelMap::match(const Vec3& p, const Mat3& cov, VoxelLookup& lookup) const {
  return matchOne(p, cov, &lookup);
}

PlaneMatch VoxelMap::matchOne(const Vec3& p, const Mat3& cov, VoxelLookup* lookup) const {
  PlaneMatch best;
  if (!p.allFinite() || !cov.allFinite()) return best;
  double best_prob = 0.0;
  const VoxelKey key = VoxelKey::of(p, config_.voxel_size);
  const std::vector<Plane>* planes;
  if (lookup != nullptr && lookup->version == published_version_ && lookup->key == key) {
    planes = lookup->planes;
  } else {
    planes = publishedPlanes(key);
    if (lookup != nullptr) *lookup = {key, planes, published_version_};
  }
  bestOf(planes, p, cov, best, best_prob);
  if (best.found) return best;
  // A point near a face may belong to the plane of the voxel beyond it.
  const Vec3 frac = p / config_.voxel_size - Vec3(key.x, key.y, key.z);
  for (int axis = 0; axis < 3; ++axis) {
    const int step = frac(axis) < 0.25 ? -1 : (frac(axis) > 0.75 ? 1 : 0);
    if (step == 0) continue;
    VoxelKey near = key;
    (axis == 0 ? near.x : axis == 1 ? near.y : near.z) += step;
    bestOf(publishedPlanes(near), p, cov, best, best_prob);
  }
  return best;
}

std::vector<PlaneMatch> VoxelMap::match(const std::vector<Vec3>& points, const std::vector<Mat3>& covs) const {
  if (points.size() != covs.size()) {
    throw std::invalid_argument("VoxelMap::match: " + std::to_string(points.size()) + " points but " +
                                std::to_string(covs.size()) + " covariances");
  }
  std::vector<PlaneMatch> out(points.size());
  // Each point's match is its own (published planes only): the same whoever computes it.
  forEachChunk(points.size(), [&](std::size_t begin, std::size_t end) {
    VoxelLookup lookup;  // neighbouring points often share a voxel
    for (std::size_t i = begin; i < end; ++i) out[i] = matchOne(points[i], covs[i], &lookup);
  });
  return out;
}

void VoxelMap::forEachChunk(std::size_t n, const ChunkPool::Body& body) const { pool_.run(n, kMatchChunk, body); }

std::size_t VoxelMap::numVoxels() const {
  background_.wait();  // the job may be adding voxels
  std::size_t n = 0;
  for (const Shard& shard : shards_) n += shard.size();
  return n;
}

std::size_t VoxelMap::numStoredPoints() {
  waitForBackgroundWork();
  std::size_t n = 0;
  for (const Shard& shard : shards_) {
    for (const auto& [key, voxel] : shard) n += voxel->tree.numStoredPoints();
  }
  return n;
}

std::vector<Plane> VoxelMap::planes() const {
  std::vector<const std::pair<const VoxelKey, std::vector<Plane>>*> voxels;
  voxels.reserve(published_.size());
  for (const auto& entry : published_) voxels.push_back(&entry);
  std::sort(voxels.begin(), voxels.end(), [](const auto* a, const auto* b) { return a->first < b->first; });
  std::vector<Plane> out;
  out.reserve(num_published_);
  for (const auto* v : voxels) out.insert(out.end(), v->second.begin(), v->second.end());
  return out;
}

}  // namespace lviq
