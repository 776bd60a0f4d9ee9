#pragma once
// The odometry front door: IMU, joint states, LiDAR scans and stereo images in, poses out.
//
// Measurements may arrive slightly out of order across sensors. Each is queued and processed
// in timestamp order (a scan at its end time) once the newest time seen from any sensor is
// config.max_latency past it; one arriving after later data was processed is late, dropped
// and counted. Processing:
//   * IMU: the StaticInitializer until the first still interval, then ImuPropagator per sample.
//   * scan (lio, liko, full*): deskew with the propagated poses (eq. 7), LIKO update (eq. 5),
//     then insertion into the VoxelMap and eviction of far voxels. Scans before initialisation
//     are dropped (counted): nothing places them in the world yet.
//   * joints (liko, viko, legs, full, full_no_depth): kept for the leg velocity residual; in
//     modes legs and viko (no LiDAR) a leg-only update runs every legs_update_period of joint
//     data.
//   * stereo (vio, viko, full*): the VIKO window (eq. 6) on the frame, started from the filter
//     propagated to the frame time, and its result (the newest frame's state and marginal
//     covariance) becomes the filter's (Fig. 7). LIKO's updates enter the window as its prior:
//     a second propagator carries each frame's result by the IMU alone, and the window takes
//     as a factor only what the filter holds beyond it (ImuOnlyPrior), not again what the window
//     already has. The IMU history is carried
//     through the correction, so a scan spanning a frame still deskews with the IMU's motion.
//     The window gets every IMU sample, the registered scans (full, full_no_legs: depth
//     consistency) and, with viko_foot_factors, the joints. A frame VIKO cannot use (dark,
//     too few tracks, a solve inconsistent with the prior) leaves the filter as it is and says
//     why in its health record. Frames before initialisation are dropped (counted). Without a
//     camera calibration, vio/viko are refused at construction and full* run LiDAR only and
//     say so in every health record ("viko").
// Deterministic: the same calls give the same estimates (VoxelMap is thread-count invariant).
#include <deque>
#include <future>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "lviq/estimator/estimate.hpp"
#include "lviq/estimator/estimator_config.hpp"
#include "lviq/estimator/joint_history.hpp"
#include "lviq/liko/liko.hpp"
#include "lviq/threading/background_worker.hpp"
#include "lviq/vision/camera_model.hpp"

namespace lviq {

/// The calibrated stereo pair (extrinsics are the config's T_imu_cam0/1).
struct StereoCameras {
  PinholeRadtanCamera left, right;
};

class Estimator {
 public:
  /// Throws std::invalid_argument on a bad config, for vio/viko without cameras and for mode
  /// legs without a robot model. Modes liko/viko/full without one run without legs, full*
  /// without cameras run without VIKO (both said in the health records).
  explicit Estimator(EstimatorConfig config, std::optional<RobotModel> robot = std::nullopt,
                     std::optional<StereoCameras> cameras = std::nullopt);
  ~Estimator();
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  void addImu(const ImuSample& sample);
  /// q, dq in the RobotModel's joint order. Ignored (counted) without a robot model.
  void addJoints(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& dq);
  /// A raw scan (LiDAR frame, per-point time offsets from its stamp). Throws
  /// std::invalid_argument when malformed (sizes), drops NaN points in preprocessing.
  void addScan(PointCloud scan);
  /// A stereo pair (CV_8UC1, the cameras' sizes; copied). Its front end (KLT tracking, and the
  /// SEEDS superpixels of depth consistency) starts at once on a worker thread, in frame order,
  /// with OpenCV's own loops on that thread too unless front_end_opencv_threads, overlapping
  /// the LiDAR update and the previous window solve; a frame not later than the
  /// previous one is late (dropped, counted). Throws std::invalid_argument when malformed.
  /// Ignored (counted) in modes without VIKO.
  void addStereo(double t, const cv::Mat& left, const cv::Mat& right);
  /// Processes everything still queued.
  void finish();

  /// The estimates produced since the last call, in time order.
  std::vector<Estimate> takeEstimates();
  /// Milliseconds per call, per module: "imu", "preprocess", "liko_update", "map_insert", "legs",
  /// and per stereo frame "viko" (the stereo step on the caller's thread, any wait for the
  /// front end included), "viko_front_end" (the tracking, on the worker), with depth
  /// consistency "viko_superpixels" (the left image's SEEDS labels, on the worker after the
  /// tracking) and "viko_depth" (on the caller's thread: the LiDAR points projected, grouped by
  /// those labels, the NDT cells fitted and the factors added), "viko_solve" (incl. the
  /// covariance and the slide).
  const std::map<std::string, std::vector<double>>& timings() const { return timings_; }
  const EstimatorCounters& counters() const { return counters_; }
  bool initialized() const { return propagator_.initialized(); }
  /// The current filter state and covariance (at time()).
  const State& state() const { return propagator_.state(); }
  const StateCovariance& covariance() const { return propagator_.covariance(); }
  double time() const { return propagator_.time(); }
  /// Centres of the map's published planes (for display).
  std::vector<Vec3> mapPoints() const;
  /// The last deskewed, downsampled scan in the world frame, after its update.
  const std::vector<Vec3>& lastScanWorld() const { return last_scan_world_; }
  const EstimatorConfig& config() const { return config_; }
  /// The features of the last stereo frame VIKO tracked (empty before the first).
  const StereoFrameTracks& lastTracks() const { return last_tracks_; }

 private:
  struct QueuedScan {
    double t_end;
    PointCloud cloud;
  };
  struct QueuedFrame {
    double t;
    std::shared_future<TrackedFrame> tracked;  ///< the front end (incl. superpixels), run on arrival
  };
  void noteTime(double t);
  void process(double watermark);
  void handleImu(const ImuSample& s);
  void handleJoints(JointSample s);
  void handleScan(const QueuedScan& scan);
  void handleStereo(const QueuedFrame& frame);
  void legsUpdate(double t);
  void initialize(const ImuSample& s);
  Estimate makeEstimate(const std::string& module) const;
  void addCommonHealth(Health& h) const;
  void addLikoHealth(Health& h, const LikoResult& r) const;
  void addVikoHealth(Health& h, const VikoResult& r) const;
  void addTiming(const std::string& module, double ms) { timings_[module].push_back(ms); }

  EstimatorConfig config_;
  std::optional<RobotModel> robot_;
  std::unique_ptr<JointHistory> joints_history_;
  ImuPropagator propagator_;
  /// VIKO's last result in the window carried by the IMU alone (no LIKO or leg updates).
  ImuPropagator imu_only_;
  StaticInitializer static_init_;
  LidarPreprocessor preprocessor_;
  VoxelMap map_;
  Liko liko_;
  std::unique_ptr<VikoModule> viko_;  ///< null without VIKO (mode or no cameras)
  std::string viko_off_reason_;       ///< why, in a camera mode
  StereoFrameTracks last_tracks_;
  double last_front_end_time_ = -1e300;
  int image_width_ = 0, image_height_ = 0;

  std::deque<ImuSample> imu_queue_;
  std::deque<JointSample> joint_queue_;
  std::deque<QueuedScan> scan_queue_;
  std::deque<QueuedFrame> frame_queue_;
  double newest_time_ = -1e300;     ///< latest time seen from any sensor
  double processed_time_ = -1e300;  ///< time of the last processed measurement
  double next_legs_update_ = 0.0;

  std::vector<Estimate> estimates_;
  std::map<std::string, std::vector<double>> timings_;
  EstimatorCounters counters_;
  std::vector<Vec3> last_scan_world_;
  /// End time of the last scan whose LIKO update constrained the position in every direction
  /// (VIKO's frames shortly after it stop at viko.function_tolerance_lidar); never before one, and
  /// not in modes without LiDAR.
  double lidar_constrained_time_ = -1e300;
  /// Runs the front end of each frame given, in order; there with viko_ only (declared last:
  /// its jobs use viko_, so it stops first).
  std::unique_ptr<BackgroundWorker> front_end_worker_;
};

}  // namespace lviq
