#include "lviq/viko/viko_module.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <stdexcept>

#include <opencv2/core.hpp>

#include "lviq/viko/composed_pose_factor.hpp"
#include "lviq/viko/pose_manifold.hpp"
#include "lviq/viko/window_covariance.hpp"

namespace lviq {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

ImuSample interpolate(const ImuSample& a, const ImuSample& b, double t) {
  const double s = (t - a.t) / (b.t - a.t);
  return {t, a.gyro + s * (b.gyro - a.gyro), a.accel + s * (b.accel - a.accel)};
}

}  // namespace

VikoModule::VikoModule(const VikoConfig& config, const PinholeRadtanCamera& cam0, const PinholeRadtanCamera& cam1,
                       const ImuNoise& noise, const RobotModel* robot)
    : config_(config), cam0_(cam0), cam1_(cam1), noise_(noise), robot_(robot), grouper_(cam0, config.superpixels),
      track_grouper_(cam0, config.superpixels) {
  if (config.use_legs) {
    if (robot == nullptr) throw std::invalid_argument("VikoConfig.use_legs: the foot factors need a robot model");
    feet_ = std::make_unique<FootFactorManager>(*robot, config.foot_noise);
  }
  if (config.window_size < 3) throw std::invalid_argument("VikoConfig.window_size must be at least 3");
  if (config.min_feature_observations < 1 || config.min_feature_observations > config.window_size) {
    throw std::invalid_argument("VikoConfig.min_feature_observations must be in [1, window_size]");
  }
  if (!(config.pixel_sigma > 0.0) || !(config.huber_px > 0.0)) {
    throw std::invalid_argument("VikoConfig: pixel_sigma and huber_px must be positive");
  }
}

void VikoModule::addImu(const ImuSample& sample) {
  if (!sample.allFinite() || (!imu_.empty() && sample.t <= imu_.back().t)) return;  // dropped
  imu_.push_back(sample);
}

void VikoModule::addJoints(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& dq) {
  if (feet_) feet_->addJoints(t, q, dq);
}

void VikoModule::addLidarPointsWorld(double, const std::vector<Vec3>& points_world) {
  std::vector<Vec3> finite;
  finite.reserve(points_world.size());
  for (const Vec3& p : points_world) {
    if (p.allFinite()) finite.push_back(p);
  }
  lidar_.push_back(std::move(finite));
  while (static_cast<int>(lidar_.size()) > std::max(1, config_.lidar_scans)) lidar_.pop_front();
}

void VikoModule::reset() {
  window_.reset();
  features_.reset();
  keyframe_.clear();
  if (feet_) feet_->reset();
  filter_factors_.clear();
}

std::optional<Vec3> VikoModule::featurePoint(int64_t track) const {
  if (!features_) return std::nullopt;
  return features_->pointWorld(*window_, track);
}

VikoResult VikoModule::fail(VikoResult result, const std::string& why) {
  reset();
  result.updated = false;
  result.failure = why;
  return result;
}

bool VikoModule::imuAt(double t, ImuSample* out) const {
  if (imu_.empty() || t < imu_.front().t) return false;
  if (t >= imu_.back().t) {
    if (t - imu_.back().t > config_.max_imu_gap) return false;
    *out = imu_.back();
    out->t = t;
    return true;
  }
  const auto it = std::lower_bound(imu_.begin(), imu_.end(), t, [](const ImuSample& s, double x) { return s.t < x; });
  *out = it->t == t ? *it : interpolate(*(it - 1), *it, t);
  return true;
}

std::shared_ptr<ImuPreintegration> VikoModule::preintegrate(double t0, double t1, const Vec3& ba, const Vec3& bg,
                                                            std::string* error) const {
  ImuSample first, last;
  if (!imuAt(t0, &first) || !imuAt(t1, &last)) {
    *error = "no IMU samples covering the interval since the previous frame";
    return nullptr;
  }
  auto pre = std::make_shared<ImuPreintegration>(first, ba, bg, noise_);
  for (const ImuSample& s : imu_) {
    if (s.t > t0 + 1e-9 && s.t < t1 - 1e-9) pre->integrate(s);
  }
  pre->integrate(last);
  return pre;
}

std::function<Vec3(double)> VikoModule::bodyVelocityFrom(const SlidingWindow::Frame& from, double t_end) const {
  // Strapdown from the frame's estimate (bias-corrected IMU, the window's gravity): the
  // velocity at each IMU sample time, in the body frame.
  const Eigen::Map<const Vec9> sb(from.speed_bias.data());
  Mat3 R = window_->bodyPose(from).R;
  Vec3 v = sb.head<3>();
  const Vec3 ba = sb.segment<3>(3), bg = sb.segment<3>(6), g = window_->config().gravity;
  std::vector<std::pair<double, Vec3>> table = {{from.t, R.transpose() * v}};
  ImuSample prev;
  if (!imuAt(from.t, &prev)) return [v0 = table.front().second](double) { return v0; };
  for (const ImuSample& s : imu_) {
    if (s.t <= from.t) continue;
    const double dt = std::min(s.t, t_end) - prev.t;
    if (dt <= 0.0) break;
    v += (R * (prev.accel - ba) + g) * dt;
    R = R * so3::Exp((prev.gyro - bg) * dt);
    prev = s;
    prev.t = std::min(s.t, t_end);
    table.emplace_back(prev.t, R.transpose() * v);
    if (s.t >= t_end) break;
  }
  return [table = std::move(table)](double t) {
    auto it = std::lower_bound(table.begin(), table.end(), t, [](const auto& e, double x) { return e.first < x; });
    if (it == table.end()) return table.back().second;
    if (it == table.begin() || it->first == t) return it->second;
    const auto& a = *(it - 1);
    const double w = (t - a.first) / (it->first - a.first);
    return Vec3(a.second + w * (it->second - a.second));
  };
}

TrackedFrame VikoModule::track(double t, const cv::Mat& left, const cv::Mat& right, const Pose& T_left_right) {
  if (left.empty() || left.type() != CV_8UC1) throw std::invalid_argument("VikoModule::track: left must be CV_8UC1");
  const auto t0 = Clock::now();
  if (!tracker_) {
    Eigen::Isometry3d iso = Eigen::Isometry3d::Identity();
    iso.linear() = T_left_right.R;
    iso.translation() = T_left_right.t;
    tracker_ = std::make_unique<StereoFeatureTracker>(cam0_, cam1_, iso, config_.tracker);
  }
  TrackedFrame f;
  f.t = t;
  f.mean_intensity = cv::mean(left)[0];
  if (f.mean_intensity < config_.min_mean_intensity) {
    tracker_->reset();
    f.tracks.timestamp = t;
    f.front_end_ms = msSince(t0);
    return f;
  }
  f.tracks = tracker_->track(t, left, right);
  f.front_end_ms = msSince(t0);
  if (config_.use_depth_consistency) {
    const auto ts = Clock::now();
    f.superpixel_labels = track_grouper_.segment(left);
    f.superpixels_ms = msSince(ts);
  }
  return f;
}

VikoResult VikoModule::processTracked(const TrackedFrame& frame, const State& prior, const StateCovariance& P_prior,
                                      const ImuOnlyPrior* imu_only, bool lidar_constrained) {
  VikoResult r =
      process(frame.t, frame.tracks, prior, P_prior, cv::Mat(), frame.superpixel_labels, imu_only, lidar_constrained);
  dropImuBefore(frame.t);
  r.health.front_end_ms = frame.front_end_ms;
  r.health.superpixels_ms = frame.superpixels_ms;
  r.health.mean_intensity = frame.mean_intensity;
  if (!r.updated && frame.mean_intensity < config_.dark_mean_intensity &&
      r.health.tracked_features < config_.min_features) {
    r.failure = "dark image (mean grey level " + std::to_string(static_cast<int>(frame.mean_intensity)) + "): " +
                r.failure;
  }
  return r;
}

VikoResult VikoModule::processFrame(double t, const cv::Mat& left, const cv::Mat& right, const State& prior,
                                    const StateCovariance& P_prior, const ImuOnlyPrior* imu_only) {
  return processTracked(track(t, left, right, prior.T_imu_cam0.inverse() * prior.T_imu_cam1), prior, P_prior, imu_only);
}

VikoResult VikoModule::processTracks(double t, const StereoFrameTracks& tracks, const State& prior,
                                     const StateCovariance& P_prior, const cv::Mat& image,
                                     const ImuOnlyPrior* imu_only, bool lidar_constrained) {
  VikoResult r = process(t, tracks, prior, P_prior, image, cv::Mat(), imu_only, lidar_constrained);
  dropImuBefore(t);
  return r;
}

void VikoModule::dropImuBefore(double t) {
  while (imu_.size() > 1 && imu_[1].t <= t) imu_.pop_front();
}

VikoResult VikoModule::process(double t, const StereoFrameTracks& tracks, const State& prior,
                               const StateCovariance& P_prior, const cv::Mat& image, const cv::Mat& labels,
                               const ImuOnlyPrior* imu_only, bool lidar_constrained) {
  VikoResult result;
  result.t = t;
  result.state = prior;
  result.covariance = P_prior;
  VikoHealth& h = result.health;
  h.tracked_features = static_cast<int>(tracks.size());
  h.stereo_matches = static_cast<int>(std::count(tracks.has_right.begin(), tracks.has_right.end(), 1));
  h.keyframe = tracks.is_keyframe;
  if (!prior.allFinite() || !P_prior.allFinite()) return fail(result, "the prior is not finite");
  if (h.tracked_features < config_.min_features) {
    return fail(result, "too few tracked features (" + std::to_string(h.tracked_features) + " < " +
                            std::to_string(config_.min_features) + ")");
  }
  if (window_ && t <= window_->frame(window_->numFrames() - 1).t) {
    result.failure = "frame not later than the previous one";  // ignored, the window is kept
    return result;
  }

  // The IMU since the previous frame, about the bias estimate of that frame.
  std::shared_ptr<ImuPreintegration> imu;
  if (window_) {
    const auto& prev = window_->frame(window_->numFrames() - 1);
    const Eigen::Map<const Vec9> sb(prev.speed_bias.data());
    std::string error;
    imu = preintegrate(prev.t, t, sb.segment<3>(3), sb.segment<3>(6), &error);
    if (!imu) return fail(result, error);
  } else {
    SlidingWindowConfig wc;
    wc.size = config_.window_size;
    wc.max_iterations = config_.max_iterations;
    wc.max_solver_time = config_.max_solver_time;
    wc.function_tolerance = config_.function_tolerance;
    wc.gradient_tolerance = config_.gradient_tolerance;
    wc.model_error_tolerance = config_.model_error_tolerance;
    wc.gravity = prior.g;
    window_ = std::make_unique<SlidingWindow>(wc);
    const double var = std::min(P_prior.diagonal().segment<6>(StateIndex::kRCam0).minCoeff(),
                                P_prior.diagonal().segment<6>(StateIndex::kRCam1).minCoeff());
    extrinsics_free_ = config_.estimate_extrinsics && var > config_.min_extrinsic_variance;
    stereo_free_ = extrinsics_free_ && config_.estimate_stereo_extrinsic;
    auto manifold = std::make_shared<PoseManifold>();
    window_->addExternalBlock(T_b_cl_.data(), 7, manifold, !extrinsics_free_);
    window_->addExternalBlock(T_cl_cr_.data(), 7, manifold, !stereo_free_);
    window_->setCameraFrame(T_b_cl_.data());
    FeatureManagerConfig fc;
    fc.factor.pixel_sigma = config_.pixel_sigma;
    fc.factor.huber_delta = config_.huber_px / config_.pixel_sigma;
    fc.factor.left_focal = Vec2(cam0_.fx(), cam0_.fy());
    fc.factor.right_focal = Vec2(cam1_.fx(), cam1_.fy());
    fc.triangulation = config_.triangulation;
    fc.max_reprojection_error = config_.max_reprojection_error;
    fc.min_observations = config_.min_feature_observations;
    features_ = std::make_unique<FeatureManager>(fc, T_cl_cr_.data());
  }
  // Held extrinsics follow the filter's; estimated ones are the window's own after its first
  // frame (the filter only holds the window's last result of them).
  if (window_->numFrames() == 0 || !extrinsics_free_) {
    const Pose T_cl_cr = prior.T_imu_cam0.inverse() * prior.T_imu_cam1;
    storePose(prior.T_imu_cam0.t, prior.T_imu_cam0.R, T_b_cl_.data());
    storePose(T_cl_cr.t, T_cl_cr.R, T_cl_cr_.data());
  }
  Vec9 sb0;
  sb0 << prior.v, prior.ba, prior.bg;
  const long frame = window_->addFrame(t, prior.p, prior.R, sb0, imu);
  auto& newest = window_->frameById(frame);

  const std::vector<int> idx = windowStateIndices(estimatedCameras());
  Eigen::MatrixXd P_u = selectBlock(P_prior, idx, idx);
  P_u.diagonal().array() += config_.prior_variance_floor;
  std::string error;
  const bool filter_factor = addFilterFactor(newest, prior, idx, P_u, imu_only, &error);
  if (!error.empty()) return fail(result, error);
  // A frame holding filter updates is never dropped (that would discard them): it is
  // marginalised like a keyframe.
  keyframe_.push_back(window_->numFrames() == 1 || tracks.is_keyframe || filter_factor);

  const FeatureFrameStats stats = features_->addFrame(*window_, frame, tracks);
  h.new_features = stats.new_features;
  h.observations = stats.observations;
  h.window_frames = window_->numFrames();
  if (window_->numFrames() == 1) {
    result.failure = "first frame of the window: nothing to estimate yet";
    result.in_window = true;
    return result;
  }
  if (feet_) {
    auto gyro = [&](double tg) {
      ImuSample s;
      return imuAt(tg, &s) ? s.gyro : imu_.back().gyro;
    };
    const auto& previous = window_->frame(window_->numFrames() - 2);
    // The velocity the foot factors use is the filter's (data here): its covariance, in the body frame.
    const Mat3 P_vv = P_prior.block<3, 3>(StateIndex::kV, StateIndex::kV);
    h.foot_factors = feet_->addInterval(*window_, previous.id, frame, gyro, bodyVelocityFrom(previous, t),
                                        prior.R.transpose() * P_vv * prior.R);
  }
  h.constraining_features = features_->numConstraining(frame);
  if (h.constraining_features < config_.min_constraining) {
    return fail(result, "too few features tracked from earlier frames (" + std::to_string(h.constraining_features) +
                            " < " + std::to_string(config_.min_constraining) + ")");
  }
  if (config_.use_depth_consistency && !lidar_.empty()) {
    const auto td = Clock::now();
    h.depth_factors = addDepthFactors(tracks, image, labels, prior, &h.ndt_cells);
    h.depth_ms = msSince(td);
  }

  const auto ts = Clock::now();
  auto account = [&h](const ceres::Solver::Summary& s) {
    h.solve_iterations += static_cast<int>(s.iterations.size());
    h.solve_linear_solves += s.num_linear_solves;
    h.solve_setup_ms += 1e3 * s.preprocessor_time_in_seconds;
    h.solve_jacobian_ms += 1e3 * s.jacobian_evaluation_time_in_seconds;
    h.solve_linear_ms += 1e3 * s.linear_solver_time_in_seconds;
  };
  // A window without a marginalisation prior is still starting: its biases, extrinsics and
  // depths rest on few frames, so it converges to the tight tolerance whatever the LiDAR says.
  const bool pinned = lidar_constrained && window_->hasPrior();
  h.function_tolerance = pinned ? config_.function_tolerance_lidar : config_.function_tolerance;
  h.model_error_tolerance = pinned ? config_.model_error_tolerance_lidar : config_.model_error_tolerance;
  ceres::Solver::Summary summary = window_->solve(-1, h.function_tolerance, h.model_error_tolerance);
  h.initial_cost = summary.initial_cost;
  account(summary);
  h.outliers_removed = features_->removeOutliers(*window_);
  if (h.outliers_removed > 0 && h.outliers_removed >= config_.polish_min_outliers && config_.polish_iterations > 0 &&
      summary.IsSolutionUsable()) {
    // Polishing after dropping outliers: the solution has only moved by what they pulled.
    summary = window_->solve(config_.polish_iterations, h.function_tolerance, h.model_error_tolerance);
    account(summary);
  }
  h.final_cost = summary.final_cost;
  h.solve_ms = msSince(ts);
  h.window_features = features_->numFeatures();
  h.pending_features = features_->numPending();
  if (!summary.IsSolutionUsable() || !std::isfinite(summary.final_cost)) {
    return fail(result, "the window solve failed: " + summary.message);
  }

  // The solution must be consistent with the prior (χ² on the 15 motion blocks).
  const Pose pose = window_->bodyPose(newest);
  const Eigen::Map<const Vec9> sb(newest.speed_bias.data());
  Eigen::Matrix<double, 15, 1> d;
  d << pose.t - prior.p, so3::Log(prior.R.transpose() * pose.R), sb.head<3>() - prior.v, sb.segment<3>(3) - prior.ba,
      sb.segment<3>(6) - prior.bg;
  h.prior_chi2 = d.dot(P_u.topLeftCorner<15, 15>().llt().solve(d));
  if (!(h.prior_chi2 <= config_.max_prior_chi2)) {
    return fail(result, "solution inconsistent with the prior (chi2 " + std::to_string(h.prior_chi2) + " > " +
                            std::to_string(config_.max_prior_chi2) + ")");
  }

  const auto tc = Clock::now();
  Eigen::MatrixXd C;
  const WindowFactors factors{window_.get(), features_.get(), feet_.get(), &filter_factors_, T_b_cl_.data(),
                              T_cl_cr_.data()};
  if (!newestFrameCovariance(factors, estimatedCameras(), &C)) return fail(result, "the window's information matrix is singular");
  h.covariance_ms = msSince(tc);

  State& x = result.state;
  x.p = pose.t;
  x.R = pose.R;
  x.v = sb.head<3>();
  x.ba = sb.segment<3>(3);
  x.bg = sb.segment<3>(6);
  if (extrinsics_free_) {
    x.T_imu_cam0 = readPose(T_b_cl_.data());
    x.T_imu_cam1 = rightExtrinsic();
  }
  // C is on the body pose and both cameras whenever an extrinsic is estimated (the rig's right
  // camera through the left's): conditioned on the prior's blocks for those.
  const std::vector<int> out = windowStateIndices(estimatedCameras() == 0 ? 0 : 2);
  Eigen::MatrixXd P_out = selectBlock(P_prior, out, out);
  P_out.diagonal().array() += config_.prior_variance_floor;
  result.covariance = conditionedCovariance(P_prior, out, P_out, C);
  result.updated = true;
  result.in_window = true;

  // Slide: keep keyframes, drop a non-keyframe second-newest frame.
  const auto tm = Clock::now();
  if (window_->numFrames() >= config_.window_size) {
    if (keyframe_[keyframe_.size() - 2]) {
      if (feet_) feet_->beforeMarginalizeOldest(*window_);
      features_->marginalizeOldest(*window_);
      keyframe_.erase(keyframe_.begin());
    } else {
      const long gone = window_->frame(window_->numFrames() - 2).id;
      features_->dropSecondNewest(*window_);
      if (feet_) feet_->afterDropSecondNewest(*window_, gone);
      keyframe_.erase(keyframe_.end() - 2);
    }
    pruneFilterFactors();
  }
  h.slide_ms = msSince(tm);
  return result;
}

bool VikoModule::addFilterFactor(SlidingWindow::Frame& frame, const State& prior, const std::vector<int>& idx,
                                 const Eigen::MatrixXd& P_u, const ImuOnlyPrior* imu_only, std::string* error) {
  const int n = static_cast<int>(P_u.rows());
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  const Eigen::LLT<Eigen::MatrixXd> llt(P_u);
  if (llt.info() != Eigen::Success) {
    *error = "the prior covariance is not positive definite";
    return false;
  }
  const Eigen::MatrixXd Y_f = llt.solve(I);
  // The filter speaks of the body pose and T_b_cr: the prior is built on their values now
  // (its linearisation point, copied) and evaluated on the window's blocks through them.
  auto manifold = std::make_shared<PoseManifold>();
  std::array<double, 7> body{}, right{};
  const Pose T_w_b = window_->bodyPose(frame), T_b_cr = rightExtrinsic();
  storePose(T_w_b.t, T_w_b.R, body.data());
  storePose(T_b_cr.t, T_b_cr.R, right.data());
  std::vector<MarginalizationPrior::Block> blocks = {{body.data(), 7, 0, 0, manifold, {}},
                                                     {frame.speed_bias.data(), 9, 0, 0, nullptr, {}}};
  std::vector<FactorBlock> on_window = {window_->bodyPoseBlock(frame), frame.speed_bias.data()};
  if (extrinsics_free_) {
    blocks.push_back({T_b_cl_.data(), 7, 0, 0, manifold, {}});
    on_window.push_back(T_b_cl_.data());
    if (stereo_free_) {
      blocks.push_back({right.data(), 7, 0, 0, manifold, {}});
      on_window.push_back(ComposedPose{T_b_cl_.data(), T_cl_cr_.data(), false});
    }
  }
  std::shared_ptr<MarginalizationPrior> q;
  if (window_->numFrames() == 1) {
    q = gaussianPrior(blocks, Y_f);  // the window starts from the filter (Fig. 7)
  } else {
    if (!imu_only) return false;
    // The window's belief about this frame before the factor is about N(x_0, P_0), the IMU
    // carrying the previous frame's result; the filter's is N(x_f, P_f). The factor that turns
    // the one into the other, on δ = x ⊟ x_0 (first order): information Λ = Y_f − Y_0 and
    // minimum z with Λz = Y_f (x_f ⊟ x_0); at the blocks' values x_lin its gradient is
    // g = Λ (x_lin ⊟ x_0) − Y_f (x_f ⊟ x_0).
    Eigen::MatrixXd P_0 = selectBlock(imu_only->covariance, idx, idx);
    P_0.diagonal().array() += config_.prior_variance_floor;
    const Eigen::LLT<Eigen::MatrixXd> llt0(P_0);
    if (llt0.info() != Eigen::Success) {
      *error = "the IMU-only prior covariance is not positive definite";
      return false;
    }
    const Eigen::MatrixXd Lambda = Y_f - llt0.solve(I);
    State x_lin = prior;
    x_lin.T_imu_cam0 = readPose(T_b_cl_.data());
    x_lin.T_imu_cam1 = T_b_cr;
    const StateVector d_f = prior.boxminus(imu_only->state), d_lin = x_lin.boxminus(imu_only->state);
    const Eigen::VectorXd g = Lambda * d_lin(idx) - Y_f * d_f(idx);
    // What the filter's cancellation leaves below this is rounding, not information.
    const double threshold = 1e-9 * Y_f.diagonal().maxCoeff();
    if (!(Lambda.diagonal().maxCoeff() > threshold)) return false;  // no update since
    q = quadraticFactor(blocks, Lambda, g, threshold);
    if (q->J0.rows() == 0) return false;
  }
  const ComposedFactor factor = composePoseBlocks(std::make_shared<MarginalizationFactor>(q), on_window);
  window_->addFactor(factor.cost, nullptr, factor.stored);
  filter_factors_.push_back({factor.cost, nullptr, factor.stored});
  return true;
}

Pose VikoModule::rightExtrinsic() const { return readPose(T_b_cl_.data()) * readPose(T_cl_cr_.data()); }

void VikoModule::pruneFilterFactors() {
  // Run right after the slide, before any new frame can reuse a freed frame's address.
  std::vector<const double*> kept;
  for (int k = 0; k < window_->numFrames(); ++k) kept.push_back(window_->frame(k).pose.data());
  filter_factors_.erase(std::remove_if(filter_factors_.begin(), filter_factors_.end(),
                                       [&](const WindowFactor& w) {
                                         return std::find(kept.begin(), kept.end(), w.blocks.front()) == kept.end();
                                       }),
                        filter_factors_.end());
}

int VikoModule::addDepthFactors(const StereoFrameTracks& tracks, const cv::Mat& image, const cv::Mat& labels,
                                const State& prior, int* cells) {
  size_t n = 0;
  for (const auto& scan : lidar_) n += scan.size();
  Eigen::Matrix3Xd points(3, static_cast<Eigen::Index>(n));
  Eigen::Index c = 0;
  for (const auto& scan : lidar_) {
    for (const Vec3& p : scan) points.col(c++) = p;
  }
  // The cells are found with the predicted camera pose (the filter's), as in Fig. 8.
  const Pose T_c_w = (prior.pose() * readPose(T_b_cl_.data())).inverse();
  Eigen::Isometry3d iso = Eigen::Isometry3d::Identity();
  iso.linear() = T_c_w.R;
  iso.translation() = T_c_w.t;
  SuperpixelDepthMap map;
  if (!labels.empty()) {
    map = grouper_.group(labels, iso, points);
  } else if (!image.empty()) {
    map = grouper_.compute(image, iso, points);
  } else {  // no image: a regular grid of about num_superpixels blocks
    const int ds = config_.superpixels.downscale;
    const int w = cam0_.width() / ds, h = cam0_.height() / ds;
    const int side = std::max(1, static_cast<int>(std::sqrt(double(w) * h / config_.superpixels.num_superpixels)));
    cv::Mat labels(h, w, CV_32SC1);
    const int cols = (w + side - 1) / side;
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) labels.at<int>(v, u) = (v / side) * cols + u / side;
    }
    map = grouper_.group(labels, iso, points);
  }
  *cells = static_cast<int>(map.cells.size());
  DepthConsistencyOptions options;
  options.c1 = config_.ndt_c1;
  options.c2 = config_.ndt_c2;
  options.weight = config_.w_co;
  int added = 0;
  for (size_t k = 0; k < tracks.size(); ++k) {
    const int64_t id = tracks.ids[k];
    if (!features_->inWindow(id) || features_->hasExtraFactor(id)) continue;
    const int cell = map.cellAt(tracks.left_pixels[k]);
    if (cell < 0) continue;
    const auto anchor = features_->anchorOf(id);
    const NdtCell& ndt = map.cells[static_cast<size_t>(cell)];
    WindowFactor f{std::make_shared<DepthConsistencyFactor>(anchor->first, ndt.mean, ndt.information, options), nullptr,
                   {window_->frameById(anchor->second).pose.data(), features_->inverseDepthBlock(id)}};
    features_->addFeatureFactor(*window_, id, anchor->second, std::move(f));
    ++added;
  }
  return added;
}

}  // namespace lviq
