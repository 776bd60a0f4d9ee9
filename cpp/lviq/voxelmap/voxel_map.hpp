#pragma once
// The map of the LIKO module: a hash of root voxels, each an octree of PCA planes, matched
// point by point for the point-to-plane residual of eq. 8 with its variance.
//
// Concurrency (paper Fig. 5 and Sec. III-C-1): with background_refit, insert() only checks
// its input and hands it to one background job, which adds the points to the voxels and
// refits their planes; the caller goes on (the estimator preprocesses the next scan meanwhile).
// The voxels live in a fixed number of shards, taken whole from a counter by the job's thread
// and, once the caller waits for the job, by the caller and match()'s helpers too
// (waitForBackgroundWork helps with the shards left), so a scan is inserted in parallel by
// spatial division without a lock per voxel. Matching reads only the *published* planes, a separate index that changes only
// inside insert(), waitForBackgroundWork() and removeFarFrom(), all on the caller's thread: a
// job still running never shows a half-inserted voxel or a half-updated plane, and the same
// sequence of calls gives the same matches whatever the thread count or timing.
// The planes of insert k are published by the next insert (or by waitForBackgroundWork);
// without background_refit, insert adds, refits (in parallel) and publishes before returning.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

#include "lviq/lidar/deskew.hpp"
#include "lviq/threading/background_worker.hpp"
#include "lviq/threading/chunk_pool.hpp"
#include "lviq/voxelmap/voxel_key.hpp"
#include "lviq/voxelmap/voxel_octree.hpp"

namespace lviq {

struct PlaneMatch {
  bool found = false;
  Vec3 normal = Vec3::Zero();
  Vec3 center = Vec3::Zero();
  double residual = 0.0;  ///< nᵀ(p − c)
  double variance = 0.0;  ///< of the residual, from the point's and the plane's covariances
};

/// Where match() found a point's voxel, kept by a caller that matches the same points again
/// (LIKO's next iterate, where most points stay in their voxel, or the next point of a scan):
/// passed back, it spares the hash lookup when the point is still in that voxel. A lookup
/// made before the published planes changed is not used (it carries their version).
struct VoxelLookup {
  VoxelKey key;
  const std::vector<Plane>* planes = nullptr;  ///< the voxel's published planes (null: none)
  std::uint64_t version = 0;                   ///< 0: empty
};

class VoxelMap {
 public:
  explicit VoxelMap(VoxelMapConfig config);
  ~VoxelMap();
  VoxelMap(const VoxelMap&) = delete;
  VoxelMap& operator=(const VoxelMap&) = delete;

  /// Inserts world points with their world covariances (see worldPointCovariance). Throws
  /// std::invalid_argument (and changes nothing) on mismatched sizes or a non-finite value.
  void insert(std::vector<Vec3> points_world, std::vector<Mat3> covs_world);
  /// Inserts points given in the LiDAR frame with the LiDAR pose, the covariances from the
  /// range-bearing model of config.noise (pose uncertainty not included).
  void insertScan(const std::vector<Vec3>& points_lidar, const Pose& T_world_lidar);

  /// The most probable plane for a world point among its voxel's planes (then, if none fits,
  /// the neighbouring voxel on each side the point lies close to), as in VoxelMap.
  PlaneMatch match(const Vec3& point_world, const Mat3& cov_world) const;
  /// The same match, reading and updating `lookup` (see VoxelLookup); the result is the same
  /// whatever `lookup` held.
  PlaneMatch match(const Vec3& point_world, const Mat3& cov_world, VoxelLookup& lookup) const;
  /// match() for many points, in chunks shared by the caller and config.num_threads − 1 helpers.
  std::vector<PlaneMatch> match(const std::vector<Vec3>& points_world, const std::vector<Mat3>& covs_world) const;
  /// body(begin, end) on chunks covering [0, n), on match()'s threads (the caller and its
  /// helpers), for a caller whose per-point work includes matching (LIKO's residual rows). A
  /// body that writes only its own indices gives the same result whatever the thread count.
  void forEachChunk(std::size_t n, const ChunkPool::Body& body) const;

  /// Finishes the insertion in flight (taking the shards its job has not begun) and publishes its planes.
  void waitForBackgroundWork();
  /// Drops the voxels whose centre is farther than `radius` from `position`; returns how many.
  /// The sweep over all voxels runs only once some voxel may be farther than
  /// radius·(1 + config.eviction_slack) (see sweep_reach_); otherwise it returns 0 at once,
  /// without waiting for the background job.
  std::size_t removeFarFrom(const Vec3& position, double radius);

  std::size_t numVoxels() const;  ///< waits for the background job
  std::size_t numPlanes() const { return num_published_; }  ///< published
  std::size_t numStoredPoints();  ///< waits for the refit; for memory checks
  std::vector<Plane> planes() const;  ///< published, in a deterministic order (sorted by voxel key)
  const VoxelMapConfig& config() const { return config_; }

 private:
  struct Voxel {
    explicit Voxel(const VoxelKey& key, double size);
    VoxelKey key;
    VoxelOctree tree;
    std::vector<Plane> pending;    ///< written by the refit, moved to published_ by publish()
    std::vector<Plane>* published = nullptr;  ///< its entry in published_ (node-stable), or null
    bool queued = false;           ///< already in dirty_ for this insert
  };
  using Shard = std::unordered_map<VoxelKey, std::unique_ptr<Voxel>, VoxelKeyHash>;
  static constexpr std::size_t kNumShards = 64;

  std::size_t shardOf(const VoxelKey& key) const;
  void addAndRefit();  ///< the job: input_ into the voxels, then their refits
  void takeShards();                    ///< addAndRefitShard on the shards not taken yet
  void addAndRefitShard(std::size_t s);
  void publish();
  const std::vector<Plane>* publishedPlanes(const VoxelKey& key) const;  ///< null: none
  void bestOf(const std::vector<Plane>* planes, const Vec3& p, const Mat3& cov, PlaneMatch& best,
              double& best_prob) const;
  PlaneMatch matchOne(const Vec3& point_world, const Mat3& cov_world, VoxelLookup* lookup) const;

  VoxelMapConfig config_;
  double match_radius_factor2_;
  /// The planes match() reads, per voxel: changed only on the caller's thread.
  std::unordered_map<VoxelKey, std::vector<Plane>, VoxelKeyHash> published_;
  std::size_t num_published_ = 0;  ///< Σ published_ sizes, kept by publish() and removeFarFrom()
  std::uint64_t published_version_ = 1;  ///< changed with published_ (VoxelLookup::version)
  // A bound on the distance of every voxel centre from the position of the last full eviction
  // sweep (grown by each insert): while the robot stays within radius·(1 + eviction_slack) −
  // bound of it, no voxel can be farther than radius·(1 + eviction_slack) and the sweep is
  // skipped (with eviction_slack = 0, with the same result as a sweep).
  bool swept_ = false;
  Vec3 sweep_center_ = Vec3::Zero();
  double sweep_reach_ = 0.0;
  std::vector<Shard> shards_;                  ///< written by the job
  std::vector<std::vector<Voxel*>> dirty_;     ///< per shard, voxels touched by the last insert
  std::vector<Vec3> input_points_;             ///< the insert the job works on
  std::vector<Mat3> input_covs_;
  std::vector<VoxelKey> input_keys_;
  std::vector<std::vector<std::uint32_t>> by_shard_;
  std::atomic<bool> shards_ready_{false};      ///< the job's input is bucketed: its shards may be taken
  std::atomic<std::size_t> next_shard_{0};
  mutable ChunkPool pool_;                     ///< match()'s helpers (and the insertion's once waited for)
  mutable BackgroundWorker background_;        ///< waited for by const readers of the voxels; destroyed first
};

}  // namespace lviq
