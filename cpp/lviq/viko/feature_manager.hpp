#pragma once
// The features of the VIKO window (paper eq. 2's inverse depths λ_k and eq. 14's observations):
// the tracks of the StereoFeatureTracker become features anchored in the left camera of the
// first window frame that saw them with a stereo match, their inverse depth initialised by
// stereo triangulation there. Every later observation adds a reprojection factor (eq. 14,
// Huber) to the SlidingWindow. The manager mirrors what the window holds (it cannot be
// asked): per feature the factors on its λ and the frame each one belongs to, so that the
// module can rebuild the linearised system (covariance) and drop what a leaving frame takes.
//
// Anchors: when the anchor frame leaves the window (marginalised or dropped) the window takes
// the feature's λ with it; the feature is re-anchored in its earliest remaining observation
// at the depth its solved 3D point has there, and its remaining observations are re-added.
// A feature whose reprojection error after a solve exceeds the gate is removed for good.
//
// Selection (VINS-Fusion's rule of optimising only features seen often enough): a feature
// enters the window (its λ block and the factors of all its observations) once it has been
// observed in `min_observations` window frames (or in every frame of a window that holds
// fewer, so that a new window can start); until then it is pending, its observations
// recorded and its stereo depth kept. A feature seen in one or two frames adds a block and
// residuals that constrain little (none the pose, when seen once) and cost a solve as much as
// any other. Re-anchoring applies the same rule to the remaining observations.
#include <ceres/ceres.h>

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <vector>

#include "lviq/math/se3.hpp"
#include "lviq/viko/sliding_window.hpp"
#include "lviq/viko/stereo_reprojection_factor.hpp"
#include "lviq/vision/feature_tracker.hpp"
#include "lviq/vision/triangulation.hpp"

namespace lviq {

struct FeatureManagerConfig {
  VisualFactorOptions factor;          ///< pixel σ, Huber δ (in σ), focal lengths
  TriangulationOptions triangulation;  ///< depth range and ray angle of a stereo initialisation
  double max_reprojection_error = 3.0;  ///< px (left or right image): larger after a solve = outlier
  /// Window frames that must have observed a feature before it enters the window (1: at once).
  int min_observations = 1;
};

/// A factor added to the window, as the manager remembers it.
struct WindowFactor {
  std::shared_ptr<ceres::CostFunction> cost;
  std::shared_ptr<ceres::LossFunction> loss;
  std::vector<double*> blocks;
};

struct FeatureFrameStats {
  int new_features = 0;       ///< anchored in this frame
  int observations = 0;       ///< reprojection factors to an earlier anchor
  int unmatched_new = 0;      ///< new tracks without a usable stereo depth (not added)
};

class FeatureManager {
 public:
  /// T_cl_cr: the window's stereo extrinsic block (7: p, q xyzw), read for triangulation and
  /// the outlier gate; it must outlive the manager.
  FeatureManager(const FeatureManagerConfig& config, double* T_cl_cr);

  /// Records the tracks of window frame `frame` (just added to the window) and adds their
  /// factors: new stereo tracks become features anchored here, known ones get an observation.
  FeatureFrameStats addFrame(SlidingWindow& window, long frame, const StereoFrameTracks& tracks);
  /// Attaches an extra factor on a feature (e.g. depth consistency), owned by `frame`.
  void addFeatureFactor(SlidingWindow& window, int64_t track, long frame, WindowFactor factor);

  /// Removes features whose reprojection error exceeds the gate in any observation; returns
  /// how many were removed.
  int removeOutliers(SlidingWindow& window);
  /// window.marginalizeOldest() / dropSecondNewest() with the features' bookkeeping and re-anchoring.
  void marginalizeOldest(SlidingWindow& window);
  void dropSecondNewest(SlidingWindow& window);
  void reset();

  /// Calls fn on every factor the manager added that is still in the window (no copies: the
  /// covariance visits them on every frame).
  template <typename Fn>
  void forEachFactor(Fn&& fn) const {
    for (const auto& [id, f] : features_) {
      for (const auto& [frame, w] : f.factors) fn(w);
    }
  }
  /// The inverse-depth blocks of the features in the window.
  std::vector<double*> inverseDepthBlocks() const;

  /// Whether the feature is in the window (not pending, not rejected).
  bool inWindow(int64_t track) const;
  /// Features in the window (pending ones not counted).
  int numFeatures() const;
  /// Features waiting for their min_observations-th observation.
  int numPending() const { return static_cast<int>(features_.size()) - numFeatures(); }
  /// Features in the window seen in `frame` and in at least one other window frame (they
  /// constrain its pose).
  int numConstraining(long frame) const;
  /// Whether the feature already has an extra factor (depth consistency).
  bool hasExtraFactor(int64_t track) const;
  /// The feature's point in the world from its anchor pose and inverse depth.
  std::optional<Vec3> pointWorld(const SlidingWindow& window, int64_t track) const;
  /// Left normalized observation in the anchor and the anchor frame id.
  std::optional<std::pair<Vec2, long>> anchorOf(int64_t track) const;
  double* inverseDepthBlock(int64_t track) const;

 private:
  struct Feature {
    long key = 0;           ///< the window's feature id (new at each re-anchoring)
    long anchor = 0;        ///< window frame id
    Vec2 anchor_left;       ///< undistorted normalized left observation in the anchor
    double* inverse_depth = nullptr;  ///< the window's block; null while pending
    double pending_inverse_depth = 0.0;  ///< the anchor's inverse depth while pending
    std::map<long, StereoObservation> observations;  ///< by frame id, the anchor's included
    std::vector<std::pair<long, WindowFactor>> factors;  ///< (owning frame, factor)
    bool has_extra = false;
  };

  /// Puts a pending feature with enough observations into the window (its λ and every
  /// observation's factor). Returns whether it is in the window.
  bool enterIfObservedEnough(SlidingWindow& window, Feature& f);
  /// The feature's point in the world (from its λ, or its pending depth).
  Vec3 pointWorld(const SlidingWindow& window, const Feature& f) const;
  // The same with the anchor frame's left camera pose T_w_cl given.
  static Vec3 pointWorld(const Pose& T_w_anchor_cl, const Feature& f);
  static Pose cameraPose(const SlidingWindow& window, long frame);
  /// Adds the reprojection factor of observation `frame` of `f`.
  void addObservationFactor(SlidingWindow& window, Feature& f, long frame);
  /// Re-anchors features whose λ the window removed, from their world points.
  void reanchor(SlidingWindow& window, const std::map<int64_t, Vec3>& points);
  /// Forgets frame `frame`'s observations and factors (the window dropped them).
  void forgetFrame(long frame);
  FeatureManagerConfig config_;
  double* T_cl_cr_;
  std::map<int64_t, Feature> features_;  ///< by tracker id
  std::set<int64_t> rejected_;           ///< outliers, never taken back
  long next_key_ = 0;
};

}  // namespace lviq
