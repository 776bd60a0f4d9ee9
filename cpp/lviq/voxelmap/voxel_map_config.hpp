#pragma once
#include "lviq/lidar/point_noise.hpp"
#include "lviq/voxelmap/plane.hpp"

namespace lviq {

struct VoxelMapConfig {
  double voxel_size = 1.0;           ///< side of a root voxel [m]
  int max_layer = 2;                 ///< octree depth below the root (0: one plane per voxel)
  int min_points_to_fit = 5;         ///< points a node needs before its plane is fitted
  int refit_min_new_points = 5;      ///< a fitted leaf is refitted once this many points arrived (VoxelMap's update threshold)
  int max_points_per_leaf = 50;      ///< a planar leaf this full is converged: it keeps its plane, drops its points
  PlanarityTest planarity;           ///< when a leaf's fit is a plane (else it is cut)
  LidarNoise noise;                  ///< for insertScan, which builds the covariances itself
  int num_threads = 2;               ///< matching (and synchronous insertion) workers, the caller included (results do not depend on it)
  bool background_refit = true;      ///< refit planes in a background thread (see VoxelMap::insert)
  double match_sigma_num = 3.0;      ///< accept |r| < k·σ_r
  double match_radius_factor = 3.0;  ///< accept points within k·radius of the plane centre, in the plane
  /// removeFarFrom sweeps all voxels only once one may be farther than radius·(1 + this): with a
  /// LiDAR range as long as the radius, an exact bound would sweep at every scan. FAST-LIO2
  /// moves its local map likewise only when the robot nears the edge. 0: exact eviction.
  double eviction_slack = 0.1;
  /// Throws std::invalid_argument naming the field when a value makes no sense.
  void validate() const;
};

}  // namespace lviq
