#include "lviq/estimator/estimator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "lviq/liko/pose_history.hpp"
#include "lviq/threading/opencv_serial.hpp"

namespace lviq {
namespace {
using Clock = std::chrono::steady_clock;
using I = StateIndex;

double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

/// Inserts keeping the deque sorted by key (stable: equal keys keep arrival order).
template <typename T, typename Key>
void insertSorted(std::deque<T>& queue, T item, Key key) {
  const double k = key(item);
  auto it = queue.end();
  while (it != queue.begin() && key(*(it - 1)) > k) --it;
  queue.insert(it, std::move(item));
}

const EstimatorConfig& checked(const EstimatorConfig& c) {
  c.validate();
  return c;
}

LidarPreprocessorConfig lidarConfig(const EstimatorConfig& c) {
  LidarPreprocessorConfig l = c.lidar;
  l.T_imu_lidar = c.T_imu_lidar;
  l.output_frame = DeskewFrame::kImu;
  return l;
}

LikoConfig likoConfig(const EstimatorConfig& c) {
  LikoConfig l = c.liko;
  l.point_noise = c.map.noise;  // one LiDAR noise model for the map and the residuals
  return l;
}

}  // namespace

Estimator::Estimator(EstimatorConfig config, std::optional<RobotModel> robot, std::optional<StereoCameras> cameras)
    : config_(checked(config)),
      robot_(std::move(robot)),
      propagator_(config_.filterImuNoise(), config_.propagator),
      imu_only_(config_.filterImuNoise(), ImuPropagatorConfig{config_.propagator.max_dt, false}),
      static_init_(config_.static_init),
      preprocessor_(lidarConfig(config_)),
      map_(config_.map),
      liko_(likoConfig(config_)) {
  if (config_.mode == EstimatorMode::kLegs && !robot_) {
    throw std::invalid_argument("mode legs needs a robot model (the URDF of the robot)");
  }
  if (robot_) joints_history_ = std::make_unique<JointHistory>(*robot_);
  if (modeUsesCamera(config_.mode)) {
    if (!cameras) {
      if (!modeUsesLidar(config_.mode)) {
        throw std::invalid_argument(std::string("mode ") + toString(config_.mode) +
                                    " needs the stereo camera calibration (intrinsics of cam0 and cam1)");
      }
      viko_off_reason_ = "no camera calibration: VIKO not used";
    } else {
      VikoConfig v = config_.viko;
      v.use_legs = config_.viko_foot_factors && modeUsesLegs(config_.mode) && robot_.has_value();
      v.use_depth_consistency = modeUsesDepthConsistency(config_.mode);
      v.max_imu_gap = std::max(v.max_imu_gap, config_.max_latency);
      viko_ = std::make_unique<VikoModule>(v, cameras->left, cameras->right, config_.filterImuNoise(),
                                           v.use_legs ? &*robot_ : nullptr);
      front_end_worker_ = std::make_unique<BackgroundWorker>("lviq-front-end");
      image_width_ = cameras->left.width();
      image_height_ = cameras->left.height();
    }
  }
}

// front_end_worker_, the last member, is destroyed first: its queued frames are tracked
// while viko_ is still there.
Estimator::~Estimator() = default;

void Estimator::noteTime(double t) { newest_time_ = std::max(newest_time_, t); }

void Estimator::addImu(const ImuSample& sample) {
  ++counters_.imu;
  if (!sample.allFinite()) {
    ++counters_.imu_rejected;
    return;
  }
  if (sample.t < processed_time_) {
    ++counters_.late;
    return;
  }
  insertSorted(imu_queue_, sample, [](const ImuSample& s) { return s.t; });
  noteTime(sample.t);
  process(newest_time_ - config_.max_latency);
}

void Estimator::addJoints(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& dq) {
  ++counters_.joints;
  if (!robot_ || q.size() != robot_->numJoints() || dq.size() != robot_->numJoints() || !std::isfinite(t) ||
      !q.allFinite() || !dq.allFinite()) {
    ++counters_.joints_rejected;
    return;
  }
  if (t < processed_time_) {
    ++counters_.late;
    return;
  }
  insertSorted(joint_queue_, JointSample{t, q, dq}, [](const JointSample& s) { return s.t; });
  noteTime(t);
  process(newest_time_ - config_.max_latency);
}

void Estimator::addScan(PointCloud scan) {
  scan.checkConsistent();
  ++counters_.scans;
  if (!modeUsesLidar(config_.mode)) return;
  if (!std::isfinite(scan.stamp)) throw std::invalid_argument("scan stamp is not finite");
  const double t_end = scanEndTime(scan);
  if (!std::isfinite(t_end)) throw std::invalid_argument("scan point times are not finite");
  if (t_end < processed_time_) {
    ++counters_.late;
    return;
  }
  insertSorted(scan_queue_, QueuedScan{t_end, std::move(scan)}, [](const QueuedScan& s) { return s.t_end; });
  noteTime(t_end);
  process(newest_time_ - config_.max_latency);
}

void Estimator::addStereo(double t, const cv::Mat& left, const cv::Mat& right) {
  ++counters_.stereo;
  if (left.empty() || right.empty()) throw std::invalid_argument("addStereo: an image is empty");
  if (left.size() != right.size()) throw std::invalid_argument("addStereo: left and right differ in size");
  if (!viko_) {
    ++counters_.stereo_ignored;
    return;
  }
  if (left.type() != CV_8UC1 || right.type() != CV_8UC1) throw std::invalid_argument("addStereo: images must be CV_8UC1");
  if (left.cols != image_width_ || left.rows != image_height_) {
    throw std::invalid_argument("addStereo: images are " + std::to_string(left.cols) + "x" + std::to_string(left.rows) +
                                ", the camera calibration " + std::to_string(image_width_) + "x" +
                                std::to_string(image_height_));
  }
  if (!std::isfinite(t)) throw std::invalid_argument("addStereo: time is not finite");
  if (t < processed_time_ || t <= last_front_end_time_) {
    ++counters_.late;
    return;
  }
  last_front_end_time_ = t;
  const cv::Mat l = left.clone(), r = right.clone();
  const Pose T_left_right = config_.T_imu_cam0.inverse() * config_.T_imu_cam1;
  VikoModule* viko = viko_.get();
  // The front end's thread takes the frames in arrival order, so each is tracked from the one before.
  auto job = std::make_shared<std::packaged_task<TrackedFrame()>>(
      [viko, t, l, r, T_left_right]() { return viko->track(t, l, r, T_left_right); });
  frame_queue_.push_back(QueuedFrame{t, job->get_future().share()});  // in time order: later than the last one
  if (config_.front_end_opencv_threads) {
    front_end_worker_->submit([job]() { (*job)(); });
  } else {  // OpenCV's loops inside stay on the front end's thread
    front_end_worker_->submit([job]() { runOpenCvSerially([&job]() { (*job)(); }); });
  }
  noteTime(t);
  process(newest_time_ - config_.max_latency);
}

void Estimator::finish() { process(std::numeric_limits<double>::infinity()); }

void Estimator::process(double watermark) {
  constexpr double kNone = std::numeric_limits<double>::infinity();
  while (true) {
    const double t_imu = imu_queue_.empty() ? kNone : imu_queue_.front().t;
    const double t_joint = joint_queue_.empty() ? kNone : joint_queue_.front().t;
    const double t_scan = scan_queue_.empty() ? kNone : scan_queue_.front().t_end;
    const double t_frame = frame_queue_.empty() ? kNone : frame_queue_.front().t;
    const double t = std::min({t_imu, t_joint, t_scan, t_frame});
    if (t == kNone || t > watermark) return;
    processed_time_ = t;
    // Ties: IMU first (it brings the state to t), then joints, then the scan, then the frame
    // (whose window then starts from the scan's update).
    if (t_imu == t) {
      const ImuSample s = imu_queue_.front();
      imu_queue_.pop_front();
      handleImu(s);
    } else if (t_joint == t) {
      JointSample s = std::move(joint_queue_.front());
      joint_queue_.pop_front();
      handleJoints(std::move(s));
    } else if (t_scan == t) {
      const QueuedScan s = std::move(scan_queue_.front());
      scan_queue_.pop_front();
      handleScan(s);
    } else {
      const QueuedFrame f = std::move(frame_queue_.front());
      frame_queue_.pop_front();
      handleStereo(f);
    }
  }
}

void Estimator::handleImu(const ImuSample& s) {
  const auto start = Clock::now();
  if (!propagator_.initialized()) {
    if (static_init_.add(s) == StaticInitStatus::kDroppedSample) ++counters_.imu_rejected;
    if (static_init_.done()) initialize(s);
    return;
  }
  const PropagationStatus status = propagator_.propagate(s);
  if (status != PropagationStatus::kOk) ++counters_.imu_rejected;
  if (viko_) {
    viko_->addImu(s);
    imu_only_.propagate(s);
  }
  addTiming("imu", msSince(start));
}

void Estimator::initialize(const ImuSample& s) {
  State x = static_init_.result()->initialState();
  x.T_imu_lidar = config_.T_imu_lidar;
  x.T_imu_cam0 = config_.T_imu_cam0;
  x.T_imu_cam1 = config_.T_imu_cam1;
  const InitialUncertainty& u = config_.initial;
  StateVector sigma = StateVector::Zero();
  sigma.segment<3>(I::kP).setConstant(u.position);
  sigma.segment<3>(I::kR).setConstant(u.attitude);
  sigma.segment<3>(I::kV).setConstant(u.velocity);
  sigma.segment<3>(I::kBg).setConstant(u.gyro_bias);
  sigma.segment<3>(I::kBa).setConstant(u.accel_bias);
  sigma.segment<2>(I::kG).setConstant(u.gravity);
  if (config_.liko.estimate_extrinsic) {
    sigma.segment<3>(I::kRLidar).setConstant(u.extrinsic_rotation);
    sigma.segment<3>(I::kTLidar).setConstant(u.extrinsic_translation);
  }
  if (viko_ && config_.viko.estimate_extrinsics) {
    for (int b : {I::kRCam0, I::kRCam1}) sigma.segment<3>(b).setConstant(u.camera_rotation);
    for (int b : {I::kTCam0, I::kTCam1}) sigma.segment<3>(b).setConstant(u.camera_translation);
  }
  const StateCovariance P = sigma.cwiseProduct(sigma).asDiagonal();
  propagator_.initialize(x, P, s);
  if (viko_) {
    viko_->addImu(s);
    imu_only_.initialize(x, P, s);
  }
  next_legs_update_ = s.t + config_.legs_update_period;
  Estimate e = makeEstimate("imu");
  e.health["event"] = std::string("initialized");
  e.health["init_samples"] = static_cast<std::int64_t>(static_init_.result()->samples);
  estimates_.push_back(std::move(e));
}

void Estimator::handleJoints(JointSample s) {
  const double t = s.t;
  if (viko_ && viko_->config().use_legs) viko_->addJoints(s.t, s.q, s.dq);
  if (joints_history_) joints_history_->add(std::move(s), config_.liko.legs.window + 0.1);
  const bool filter_legs = config_.mode == EstimatorMode::kLegs || (config_.mode == EstimatorMode::kViko && robot_);
  if (!filter_legs || !propagator_.initialized() || t < next_legs_update_) return;
  next_legs_update_ = t + config_.legs_update_period;
  legsUpdate(t);
}

void Estimator::legsUpdate(double t) {
  const auto start = Clock::now();
  if (propagator_.propagateTo(t) != PropagationStatus::kOk) return;
  const State prior = propagator_.state();
  const std::vector<LegVelocityMeasurement> legs =
      joints_history_->measurements(t, propagator_.history(), prior, config_.liko.legs);
  const LikoResult r = liko_.update(prior, propagator_.covariance(), {}, nullptr, legs);
  propagator_.setState(r.state, r.covariance);
  propagator_.resetHistory();
  addTiming("legs", msSince(start));
  Estimate e = makeEstimate("legs");
  addLikoHealth(e.health, r);
  estimates_.push_back(std::move(e));
}

void Estimator::handleScan(const QueuedScan& scan) {
  if (!propagator_.initialized()) {
    ++counters_.scans_before_init;
    return;
  }
  if (propagator_.propagateTo(scan.t_end) != PropagationStatus::kOk) {
    ++counters_.scans_without_imu;
    return;
  }
  auto start = Clock::now();
  const PoseTimeline timeline = poseTimeline(propagator_.history());
  const PreprocessResult pre = preprocessor_.process(scan.cloud, &timeline, scan.t_end);
  const State prior = propagator_.state();
  const bool use_legs = modeUsesLegs(config_.mode) && joints_history_;
  const std::vector<LegVelocityMeasurement> legs =
      use_legs ? joints_history_->measurements(scan.t_end, propagator_.history(), prior, config_.liko.legs)
               : std::vector<LegVelocityMeasurement>{};
  addTiming("preprocess", msSince(start));

  start = Clock::now();
  map_.waitForBackgroundWork();  // the refit of the last insertion ran during the above
  const LikoResult r = liko_.update(prior, propagator_.covariance(), pre.cloud.points, &map_, legs);
  propagator_.setState(r.state, r.covariance);
  propagator_.resetHistory();
  lidar_constrained_time_ = r.lidar_used && r.degenerate_dims == 0 ? scan.t_end : -1e300;
  addTiming("liko_update", msSince(start));

  start = Clock::now();
  liko_.insertIntoMap(map_, pre.cloud.points, r.state, r.covariance);
  const std::size_t evicted = map_.removeFarFrom(r.state.p, config_.map_radius);
  addTiming("map_insert", msSince(start));

  last_scan_world_.resize(pre.cloud.size());
  for (std::size_t i = 0; i < pre.cloud.size(); ++i) last_scan_world_[i] = r.state.R * pre.cloud.points[i] + r.state.p;
  if (viko_ && viko_->config().use_depth_consistency && r.lidar_used) {
    viko_->addLidarPointsWorld(scan.t_end, last_scan_world_);
  }

  const bool lidar_ok = r.lidar_used;
  Estimate e = makeEstimate(lidar_ok ? (use_legs ? "liko" : "lio") : (r.iterations > 0 ? "legs" : "imu"));
  addLikoHealth(e.health, r);
  e.health["raw_points"] = static_cast<std::int64_t>(pre.stats.input);
  e.health["non_finite_points"] = static_cast<std::int64_t>(pre.stats.non_finite);
  e.health["extrapolated_points"] = static_cast<std::int64_t>(pre.stats.extrapolated);
  e.health["map_planes"] = static_cast<std::int64_t>(map_.numPlanes());
  e.health["evicted_voxels"] = static_cast<std::int64_t>(evicted);
  if (!lidar_ok) e.health["reason"] = std::string(map_.numPlanes() == 0 ? "map empty (first scan)" : "too few matches");
  estimates_.push_back(std::move(e));
}

Estimate Estimator::makeEstimate(const std::string& module) const {
  Estimate e;
  e.t = propagator_.time();
  e.T_world_imu = propagator_.state().pose();
  e.velocity = propagator_.state().v;
  e.module = module;
  addCommonHealth(e.health);
  return e;
}

void Estimator::addCommonHealth(Health& h) const {
  h["n_dropped"] = counters_.dropped();
  h["n_late"] = counters_.late;
  h["n_imu_rejected"] = counters_.imu_rejected;
  h["n_scans_before_init"] = counters_.scans_before_init;
  h["n_scans_without_imu"] = counters_.scans_without_imu;
  if (modeUsesCamera(config_.mode) && !viko_) {
    h["viko"] = viko_off_reason_;
    h["n_stereo_ignored"] = counters_.stereo_ignored;
  }
  if (viko_) h["n_stereo_before_init"] = counters_.stereo_before_init;
  if (modeUsesLegs(config_.mode) && !robot_) h["legs"] = std::string("no robot model: legs not used");
}

void Estimator::addLikoHealth(Health& h, const LikoResult& r) const {
  h["iterations"] = static_cast<std::int64_t>(r.iterations);
  h["converged"] = static_cast<std::int64_t>(r.converged);
  h["scan_points"] = static_cast<std::int64_t>(r.scan_points);
  h["matched_points"] = static_cast<std::int64_t>(r.matched_points);
  h["degeneracy"] = r.degeneracy();
  h["degenerate_dims"] = static_cast<std::int64_t>(r.degenerate_dims);
  for (int k = 0; k < 3; ++k) h[std::string("degenerate_direction_") + "xyz"[k]] = r.degenerate_direction(k);
  std::int64_t used = 0;
  for (const LegHealth& leg : r.legs) {
    const std::string name = robot_ ? robot_->leg(leg.leg).name() : std::to_string(leg.leg);
    h["foot_residual_" + name] = leg.residual_norm;
    h["foot_weight_" + name] = leg.weight;
    used += leg.used ? 1 : 0;
  }
  h["legs_used"] = used;
}

std::vector<Estimate> Estimator::takeEstimates() {
  std::vector<Estimate> out;
  out.swap(estimates_);
  return out;
}

std::vector<Vec3> Estimator::mapPoints() const {
  std::vector<Vec3> out;
  for (const Plane& p : map_.planes()) out.push_back(p.center);
  return out;
}

}  // namespace lviq
