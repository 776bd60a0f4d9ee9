// The Estimator's stereo step: VIKO on a frame, its result adopted by the filter (Fig. 7).
// See estimator.hpp for the alternation as a whole.
#include <chrono>
#include <optional>

#include "lviq/estimator/estimator.hpp"

namespace lviq {
namespace {

// How long a LIKO update that constrained the position in every direction speaks for the frames
// after it: three scans of a 10 Hz LiDAR. A LiDAR that stops, or scans dropped, leave the frames
// after that to vision, which then converges to viko.function_tolerance again.
constexpr double kLidarConstraintSeconds = 0.3;

}  // namespace

void Estimator::handleStereo(const QueuedFrame& frame) {
  if (!propagator_.initialized()) {
    ++counters_.stereo_before_init;
    return;
  }
  if (propagator_.propagateTo(frame.t) != PropagationStatus::kOk) {
    ++counters_.stereo_without_imu;
    return;
  }
  // The window interpolates the IMU at the frame time: give it the next sample if it is queued.
  if (!imu_queue_.empty()) viko_->addImu(imu_queue_.front());
  const auto start = std::chrono::steady_clock::now();
  const TrackedFrame& tracked = frame.tracked.get();
  // With a window running, the IMU-only propagator holds its newest frame's result carried here.
  const bool carried = imu_only_.propagateTo(frame.t) == PropagationStatus::kOk;
  std::optional<ImuOnlyPrior> imu_only;
  if (carried && viko_->numFrames() > 0) imu_only = ImuOnlyPrior{imu_only_.state(), imu_only_.covariance()};
  // The frame's superpixel labels came with its tracks: the image is not needed here.
  const VikoResult r =
      viko_->processTracked(tracked, propagator_.state(), propagator_.covariance(), imu_only ? &*imu_only : nullptr,
                            frame.t - lidar_constrained_time_ <= kLidarConstraintSeconds);
  if (r.updated) {
    propagator_.setStateKeepingHistory(r.state, r.covariance);
    ++counters_.viko_updates;
  } else {
    ++counters_.viko_failures;
  }
  if (r.in_window && carried) imu_only_.setState(r.state, r.covariance);
  last_tracks_ = tracked.tracks;
  const VikoHealth& vh = r.health;
  addTiming("viko", std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  addTiming("viko_front_end", vh.front_end_ms);
  if (viko_->config().use_depth_consistency) {
    addTiming("viko_superpixels", vh.superpixels_ms);
    addTiming("viko_depth", vh.depth_ms);
  }
  addTiming("viko_solve", vh.solve_ms + vh.covariance_ms + vh.slide_ms);
  Estimate e = makeEstimate(r.updated ? (viko_->config().use_legs ? "viko" : "vio") : "imu");
  addVikoHealth(e.health, r);
  estimates_.push_back(std::move(e));
}

void Estimator::addVikoHealth(Health& h, const VikoResult& r) const {
  const VikoHealth& v = r.health;
  using N = std::int64_t;
  h["viko_updated"] = static_cast<N>(r.updated);
  if (!r.updated) h["reason"] = r.failure;
  h["tracked_features"] = static_cast<N>(v.tracked_features);
  h["stereo_matches"] = static_cast<N>(v.stereo_matches);
  h["new_features"] = static_cast<N>(v.new_features);
  h["constraining_features"] = static_cast<N>(v.constraining_features);
  h["window_frames"] = static_cast<N>(v.window_frames);
  h["window_features"] = static_cast<N>(v.window_features);
  h["depth_factors"] = static_cast<N>(v.depth_factors);
  h["ndt_cells"] = static_cast<N>(v.ndt_cells);
  h["foot_factors"] = static_cast<N>(v.foot_factors);
  h["outliers_removed"] = static_cast<N>(v.outliers_removed);
  h["solve_iterations"] = static_cast<N>(v.solve_iterations);
  h["solve_linear_solves"] = static_cast<N>(v.solve_linear_solves);
  h["solve_function_tolerance"] = v.function_tolerance;
  h["solve_model_error_tolerance"] = v.model_error_tolerance;
  h["solve_ms"] = v.solve_ms;
  h["solve_setup_ms"] = v.solve_setup_ms;
  h["solve_jacobian_ms"] = v.solve_jacobian_ms;
  h["solve_linear_ms"] = v.solve_linear_ms;
  h["covariance_ms"] = v.covariance_ms;
  h["slide_ms"] = v.slide_ms;
  h["keyframe"] = static_cast<N>(v.keyframe);
  h["prior_chi2"] = v.prior_chi2;
  h["mean_intensity"] = v.mean_intensity;
  h["n_viko_updates"] = counters_.viko_updates;
  h["n_viko_failures"] = counters_.viko_failures;
}

}  // namespace lviq
