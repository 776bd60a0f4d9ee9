#pragma once
// Integer coordinates of a cubic voxel and their hash, shared by the map and the
// downsampling filter so both cut space along the same grid.
#include <cmath>
#include <cstdint>
#include <functional>

#include "lviq/math/so3.hpp"

namespace lviq {

struct VoxelKey {
  std::int32_t x = 0, y = 0, z = 0;

  static VoxelKey of(const Vec3& p, double voxel_size) {
    return {floorOf(p.x() / voxel_size), floorOf(p.y() / voxel_size), floorOf(p.z() / voxel_size)};
  }
  /// ⌊q⌋ for |q| < 2³¹: truncation, one down for a negative non-integer. The same value as
  /// std::floor, without its call or its emulation (x86-64 baseline has no SSE4.1 round).
  static std::int32_t floorOf(double q) {
    const auto t = static_cast<std::int32_t>(q);
    return q < static_cast<double>(t) ? t - 1 : t;
  }
  Vec3 center(double voxel_size) const { return (Vec3(x, y, z) + Vec3::Constant(0.5)) * voxel_size; }
  bool operator==(const VoxelKey& o) const { return x == o.x && y == o.y && z == o.z; }
  bool operator!=(const VoxelKey& o) const { return !(*this == o); }
  bool operator<(const VoxelKey& o) const {
    return x != o.x ? x < o.x : (y != o.y ? y < o.y : z < o.z);
  }
};

/// splitmix64 over the packed coordinates: neighbouring keys land in unrelated buckets
/// (the classic xor of three primes collides heavily on regular grids).
struct VoxelKeyHash {
  std::size_t operator()(const VoxelKey& k) const {
    // 21 bits per axis: an exact packing within ±2^20 voxels of the origin (hundreds of km).
    constexpr std::uint64_t kMask = (1ULL << 21) - 1;
    std::uint64_t h = ((static_cast<std::uint64_t>(k.x) & kMask) << 42) |
                      ((static_cast<std::uint64_t>(k.y) & kMask) << 21) |
                      (static_cast<std::uint64_t>(k.z) & kMask);
    h += 0x9e3779b97f4a7c15ULL;
    h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ULL;
    h = (h ^ (h >> 27)) * 0x94d049bb133111ebULL;
    return static_cast<std::size_t>(h ^ (h >> 31));
  }
};

}  // namespace lviq
