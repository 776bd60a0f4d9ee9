#include "lviq/viko/feature_manager.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "lviq/viko/pose_manifold.hpp"

namespace lviq {
namespace {

Eigen::Isometry3d isometry(const Pose& T) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = T.R;
  out.translation() = T.t;
  return out;
}

Vec3 bearing(const Vec2& xy) { return Vec3(xy.x(), xy.y(), 1.0); }

}  // namespace

FeatureManager::FeatureManager(const FeatureManagerConfig& config, double* T_cl_cr)
    : config_(config), T_cl_cr_(T_cl_cr) {}

Pose FeatureManager::cameraPose(const SlidingWindow& window, long frame) {
  return readPose(window.frameById(frame).pose.data());
}

FeatureFrameStats FeatureManager::addFrame(SlidingWindow& window, long frame, const StereoFrameTracks& tracks) {
  if (window.cameraExtrinsic() == nullptr) {
    throw std::invalid_argument("FeatureManager: the window's frames must store camera poses (setCameraFrame)");
  }
  FeatureFrameStats stats;
  const Eigen::Isometry3d T_l_r = isometry(readPose(T_cl_cr_));
  for (size_t k = 0; k < tracks.size(); ++k) {
    const int64_t id = tracks.ids[k];
    if (rejected_.count(id)) continue;
    StereoObservation obs{tracks.left_normalized[k], std::nullopt};
    if (tracks.has_right[k] && tracks.right_normalized[k].allFinite()) obs.right = tracks.right_normalized[k];
    const auto it = features_.find(id);
    if (it != features_.end()) {
      Feature& f = it->second;
      f.observations[frame] = obs;
      if (f.inverse_depth != nullptr) {
        addObservationFactor(window, f, frame);
      } else {
        enterIfObservedEnough(window, f);
      }
      ++stats.observations;
      continue;
    }
    // A new feature needs a depth: the stereo pair of this frame.
    const auto point = obs.right ? triangulateStereo(T_l_r, obs.left, *obs.right, config_.triangulation) : std::nullopt;
    if (!point) {
      ++stats.unmatched_new;
      continue;
    }
    Feature& f = features_[id];
    f.anchor = frame;
    f.anchor_left = obs.left;
    f.pending_inverse_depth = 1.0 / point->z();
    f.observations[frame] = obs;
    enterIfObservedEnough(window, f);
    ++stats.new_features;
  }
  return stats;
}

bool FeatureManager::enterIfObservedEnough(SlidingWindow& window, Feature& f) {
  if (f.inverse_depth != nullptr) return true;
  // A young window cannot hold min_observations frames yet: its first frames' features enter
  // with what it has (else a window restarted after a failure could never solve).
  const int needed = std::min(config_.min_observations, window.numFrames());
  if (static_cast<int>(f.observations.size()) < needed) return false;
  f.key = next_key_++;
  f.inverse_depth = window.addFeature(f.key, f.anchor, f.pending_inverse_depth);
  for (const auto& [frame, o] : f.observations) addObservationFactor(window, f, frame);
  return true;
}

bool FeatureManager::inWindow(int64_t track) const {
  const auto it = features_.find(track);
  return it != features_.end() && it->second.inverse_depth != nullptr;
}

int FeatureManager::numFeatures() const {
  return static_cast<int>(
      std::count_if(features_.begin(), features_.end(), [](const auto& x) { return x.second.inverse_depth != nullptr; }));
}

void FeatureManager::addObservationFactor(SlidingWindow& window, Feature& f, long frame) {
  const StereoObservation& obs = f.observations.at(frame);
  const auto& o = config_.factor;
  const Eigen::Matrix2d info_l = reprojectionSqrtInformation(o.left_focal, o.pixel_sigma);
  const Eigen::Matrix2d info_r = reprojectionSqrtInformation(o.right_focal, o.pixel_sigma);
  auto loss = std::make_shared<ceres::HuberLoss>(o.huber_delta);
  double* pose_i = window.frameById(f.anchor).pose.data();
  WindowFactor w;
  if (frame == f.anchor) {
    if (!obs.right) return;  // the anchor's left ray is the parametrisation itself
    w = {std::make_shared<AnchorStereoFactor>(f.anchor_left, *obs.right, info_r), loss, {T_cl_cr_, f.inverse_depth}};
  } else {
    double* pose_j = window.frameById(frame).pose.data();
    if (obs.right) {
      w = {std::make_shared<StereoReprojectionFactor>(f.anchor_left, obs.left, *obs.right, info_l, info_r), loss,
           {pose_i, pose_j, T_cl_cr_, f.inverse_depth}};
    } else {
      w = {std::make_shared<MonoReprojectionFactor>(f.anchor_left, obs.left, info_l), loss,
           {pose_i, pose_j, f.inverse_depth}};
    }
  }
  window.addFactor(w.cost, w.loss, w.blocks);
  f.factors.emplace_back(frame, std::move(w));
}

void FeatureManager::addFeatureFactor(SlidingWindow& window, int64_t track, long frame, WindowFactor factor) {
  Feature& f = features_.at(track);
  window.addFactor(factor.cost, factor.loss, factor.blocks);
  f.factors.emplace_back(frame, std::move(factor));
  f.has_extra = true;
}

Vec3 FeatureManager::pointWorld(const SlidingWindow& window, const Feature& f) const {
  return pointWorld(cameraPose(window, f.anchor), f);
}

Vec3 FeatureManager::pointWorld(const Pose& T_w_anchor_cl, const Feature& f) {
  const double lambda = f.inverse_depth != nullptr ? *f.inverse_depth : f.pending_inverse_depth;
  return T_w_anchor_cl * (bearing(f.anchor_left) / lambda);
}

std::optional<Vec3> FeatureManager::pointWorld(const SlidingWindow& window, int64_t track) const {
  if (!inWindow(track)) return std::nullopt;
  return pointWorld(window, features_.at(track));
}

std::optional<std::pair<Vec2, long>> FeatureManager::anchorOf(int64_t track) const {
  const auto it = features_.find(track);
  if (it == features_.end() || it->second.inverse_depth == nullptr) return std::nullopt;
  return std::make_pair(it->second.anchor_left, it->second.anchor);
}

double* FeatureManager::inverseDepthBlock(int64_t track) const {
  const auto it = features_.find(track);
  return it == features_.end() ? nullptr : it->second.inverse_depth;
}

bool FeatureManager::hasExtraFactor(int64_t track) const {
  const auto it = features_.find(track);
  return it != features_.end() && it->second.has_extra;
}

int FeatureManager::numConstraining(long frame) const {
  int n = 0;
  for (const auto& [id, f] : features_) {
    if (f.inverse_depth != nullptr && f.observations.size() >= 2 && f.observations.count(frame)) ++n;
  }
  return n;
}

int FeatureManager::removeOutliers(SlidingWindow& window) {
  const Pose T_cl_cr = readPose(T_cl_cr_);
  const auto& o = config_.factor;
  auto pixelError = [](const Vec2& focal, const Vec2& obs, const Vec3& p) -> double {
    if (p.z() <= 1e-6) return INFINITY;
    return focal.cwiseProduct(obs - p.head<2>() / p.z()).norm();
  };
  // Each window frame's cameras once (world -> left, world -> right, left -> world), not per
  // observation: the same products, so the same numbers.
  struct FrameCameras {
    long id;
    Pose T_cl_w, T_cr_w, T_w_cl;
  };
  std::vector<FrameCameras> cameras;
  for (int k = 0; k < window.numFrames(); ++k) {
    const auto& frame = window.frame(k);
    const Pose T_w_cl = readPose(frame.pose.data());
    cameras.push_back({frame.id, T_w_cl.inverse(), (T_w_cl * T_cl_cr).inverse(), T_w_cl});
  }
  auto camerasOf = [&](long id) -> const FrameCameras& {
    for (const auto& c : cameras) {
      if (c.id == id) return c;
    }
    throw std::out_of_range("FeatureManager::removeOutliers: an observation's frame is not in the window");
  };
  std::vector<int64_t> outliers;
  for (const auto& [id, f] : features_) {
    if (f.inverse_depth == nullptr) continue;  // pending: not solved
    const Vec3 p_w = pointWorld(camerasOf(f.anchor).T_w_cl, f);
    double worst = *f.inverse_depth > 0.0 ? 0.0 : INFINITY;  // behind the anchor camera
    for (const auto& [frame, obs] : f.observations) {
      const FrameCameras& c = camerasOf(frame);
      if (frame != f.anchor) worst = std::max(worst, pixelError(o.left_focal, obs.left, c.T_cl_w * p_w));
      if (obs.right) worst = std::max(worst, pixelError(o.right_focal, *obs.right, c.T_cr_w * p_w));
    }
    if (!(worst <= config_.max_reprojection_error)) outliers.push_back(id);
  }
  std::vector<long> keys;
  for (int64_t id : outliers) keys.push_back(features_.at(id).key);
  window.removeFeatures(keys);  // one pass over the window's factors
  for (int64_t id : outliers) {
    features_.erase(id);
    rejected_.insert(id);
  }
  return static_cast<int>(outliers.size());
}

void FeatureManager::forgetFrame(long frame) {
  for (auto& [id, f] : features_) {
    f.observations.erase(frame);
    f.factors.erase(std::remove_if(f.factors.begin(), f.factors.end(), [&](const auto& x) { return x.first == frame; }),
                    f.factors.end());
  }
}

void FeatureManager::marginalizeOldest(SlidingWindow& window) {
  const long oldest = window.frame(0).id;
  std::map<int64_t, Vec3> points;
  for (const auto& [id, f] : features_) {
    if (f.anchor == oldest) points[id] = pointWorld(window, f);
  }
  window.marginalizeOldest();
  forgetFrame(oldest);
  reanchor(window, points);
}

void FeatureManager::dropSecondNewest(SlidingWindow& window) {
  const long second = window.frame(window.numFrames() - 2).id;
  std::map<int64_t, Vec3> points;
  for (const auto& [id, f] : features_) {
    if (f.anchor == second) points[id] = pointWorld(window, f);
  }
  window.dropSecondNewest();
  forgetFrame(second);
  reanchor(window, points);
}

void FeatureManager::reanchor(SlidingWindow& window, const std::map<int64_t, Vec3>& points) {
  for (const auto& [id, p_w] : points) {
    Feature& f = features_.at(id);
    f.factors.clear();  // the window took every factor on the old λ
    f.has_extra = false;
    bool kept = false;
    if (!f.observations.empty()) {
      const long anchor = f.observations.begin()->first;  // ids grow with time: the earliest
      const StereoObservation& obs = f.observations.begin()->second;
      const Vec3 p_c = cameraPose(window, anchor).inverse() * p_w;
      const bool constrained = obs.right || f.observations.size() >= 2;
      if (constrained && p_c.z() > config_.triangulation.min_depth) {
        f.anchor = anchor;
        f.anchor_left = obs.left;
        f.inverse_depth = nullptr;  // the window took the old λ
        f.pending_inverse_depth = 1.0 / p_c.z();
        enterIfObservedEnough(window, f);
        kept = true;
      }
    }
    if (!kept) features_.erase(id);
  }
}

void FeatureManager::reset() {
  features_.clear();
  rejected_.clear();
}

std::vector<double*> FeatureManager::inverseDepthBlocks() const {
  std::vector<double*> out;
  for (const auto& [id, f] : features_) {
    if (f.inverse_depth != nullptr) out.push_back(f.inverse_depth);
  }
  return out;
}

}  // namespace lviq
