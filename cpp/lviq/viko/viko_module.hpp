#pragma once
// The VIKO module (paper Sec. III-C, eq. 6, Fig. 7): per stereo frame, the sliding-window
// optimisation of the visual (eq. 14), depth-consistency (eqs. 15-16) and IMU factors, started
// from the filter's state and returning the newest frame's state and marginal covariance to it.
//
// Alternation (Fig. 7): the estimator propagates its filter to the frame time (with any LIKO
// update since the last frame in it) and calls processFrame with that prior. The prior enters
// the window as a Gaussian on the newest frame's p, R, v, ba, bg (+ camera extrinsics when they
// are estimated), covariance reordered from the 35-dim layout. Only the newest frame carries
// the filter's prior: the one given with the previous frame is switched off when the next
// frame arrives, because the new prior already contains it (propagated), and keeping both
// would count the filter's information once per frame. The window's other factors then only
// add relative (visual, IMU) information to the filter's absolute one.
//
// The result: the solved newest frame, its covariance from the Gauss–Newton system of the
// window at the solution (features eliminated by the Schur complement, the older frames
// marginalised), mapped into the 35-dim layout; the blocks VIKO does not estimate (gravity,
// LiDAR extrinsic, extrinsics held constant) keep the prior's, with their correlations
// updated as for a measurement of the estimated blocks only. The window's own marginalisation
// prior is not visible from outside the SlidingWindow and is left out of the covariance:
// it can only make the covariance larger (conservative).
//
// Failure: VIKO never returns a state worse than the prior silently. A frame with too few
// tracked features (dark, blurred, textureless), a failed solve or a solution inconsistent with
// the prior (Mahalanobis distance of the newest state to the prior above a χ² gate) returns
// updated = false with the reason, and the window restarts from the next frame.
#include <array>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "lviq/imu/imu_sample.hpp"
#include "lviq/legs/robot_model.hpp"
#include "lviq/state/state.hpp"
#include "lviq/viko/depth_consistency_factor.hpp"
#include "lviq/viko/feature_manager.hpp"
#include "lviq/viko/foot_factor.hpp"
#include "lviq/vision/camera_model.hpp"
#include "lviq/vision/feature_tracker.hpp"
#include "lviq/vision/superpixel_depth.hpp"

namespace lviq {

struct VikoConfig {
  int window_size = 10;                 ///< frames in the sliding window
  bool use_legs = false;                ///< foot factors (eq. 12); needs a RobotModel
  /// Per-sample noise of the foot velocities (eq. 9). The body velocity they use is the window's
  /// estimate at the interval's start carried on by the IMU; its uncertainty is the filter's
  /// velocity covariance plus body_velocity_cov (a floor, set in the ctor).
  FootVelocityNoise foot_noise = defaultFootNoise();
  static FootVelocityNoise defaultFootNoise() {
    FootVelocityNoise n;
    n.body_velocity_cov = Mat3::Identity() * 0.02 * 0.02;  // (2 cm/s)²
    return n;
  }
  bool use_depth_consistency = false;   ///< eqs. 15-16 on LiDAR points given with addLidarPointsWorld
  double w_co = 0.05;                   ///< depth-consistency weight of eq. 6 (the paper's value)
  double ndt_c1 = 4.5, ndt_c2 = 0.55;   ///< eq. 16's constants (depth_consistency_factor.hpp)
  /// Estimate T_imu_cam0/cam1 in the window when the prior gives them a variance.
  bool estimate_extrinsics = true;
  /// With estimate_extrinsics: T_cam0_cam1 estimated too (a block on every right-camera
  /// residual); false holds it at the prior's and moves the rig as one through T_imu_cam0
  /// (docs/viko_time.md "The stereo pair held rigid").
  bool estimate_stereo_extrinsic = true;
  double min_extrinsic_variance = 1e-12;  ///< prior variance below which extrinsics stay constant
  double pixel_sigma = 1.5;             ///< px, observation noise
  double huber_px = 1.5;                ///< px, Huber threshold of eq. 6's ρ
  double max_reprojection_error = 3.0;  ///< px, outlier gate after a solve
  int max_iterations = 6;               ///< per solve (a second, shorter one polishes after outliers)
  /// Iterations of the solve after the outlier gate removed observations (0: none, the next
  /// frame's solve absorbs the change, as VINS-Fusion does). One step gives the ATE of two on
  /// every built-in scenario; none costs the corridor 6 % (docs/viko_time.md "The polish").
  int polish_iterations = 1;
  /// The polish runs only when the gate removed at least this many features (1: whenever it
  /// removed one). A few features move the optimum by less than the next frame's solve takes in
  /// its stride: the gate removes some in 85 % of campus_trot's frames, 6 or more in 2 %, and
  /// polishing only those gives the ATE of polishing all at a sixth less window solve
  /// (docs/viko_time.md "The polish").
  int polish_min_outliers = 6;
  /// A solve stops once an iteration lowers the cost by less than this fraction. Ceres' default
  /// (1e-6) ran every solve to the iteration cap although nearly all of the cost's decrease is
  /// in the first steps; 1e-3 stops there (4 instead of 10 iterations per frame on campus_trot)
  /// at the same ATE over a common alignment span (docs/viko_time.md "Stopping rule").
  double function_tolerance = 1e-3;
  /// The tolerance of a frame whose prior comes after a LIKO update that constrained the
  /// position in every direction (processTracked's `lidar_constrained`): the filter's factor
  /// then pins the window near its optimum and the later steps only creep, while where the
  /// LiDAR is degenerate (a corridor's axis) the window's own convergence carries that
  /// direction and it keeps `function_tolerance` (docs/viko_time.md "Stopping rule").
  double function_tolerance_lidar = 3e-3;
  /// A solve also stops before a step once the step along the cost's gradient (max-norm, on the
  /// manifold) is below this. Ceres' default (1e-10) stops none of the window's solves; 300 saves
  /// 6–22 % of the iterations for up to 3 % of the ATE (docs/viko_time.md "One step per frame").
  double gradient_tolerance = 1e-10;
  /// A solve stops after an accepted step that the quadratic model predicted to within this ×
  /// the solve's function tolerance × the cost, instead of computing the next step only to
  /// discard it (SlidingWindowConfig::model_error_tolerance; 0: off, Ceres' rule alone). At 2
  /// half of campus_trot's solves skip that step and end where they would have ended anyway,
  /// but where the window converges slowly (a stereo extrinsic estimated in
  /// `VikoModule.ARigidStereoPairMovesAsOne`'s scene) it stops short: an option, not the
  /// default (docs/viko_time.md "The step Ceres computes to discard it").
  double model_error_tolerance = 0.0;
  /// The same for a frame whose window stops at function_tolerance_lidar (after a LiDAR update
  /// that constrained the position in every direction, the window with a prior): the filter's
  /// factor pins the window there, where a degenerate direction (a corridor's axis) or no LiDAR
  /// leaves the window's own convergence to carry the estimate and keeps model_error_tolerance.
  /// On campus_trot 99 % of `full`'s solves are such, and at 2 they compute a quarter fewer steps
  /// at the same ATE (docs/viko_time.md "The step Ceres computes to discard it").
  double model_error_tolerance_lidar = 2.0;
  /// s per solve. A time limit makes the result depend on the machine's load (not
  /// deterministic); the iteration cap bounds the time instead unless real time asks for one.
  double max_solver_time = 1e6;
  /// Window frames that must have seen a feature before it enters the solve (FeatureManager's
  /// selection, after VINS-Fusion's; 1: every stereo-triangulated track at once, the default).
  /// 3 halves the window's features on campus_trot: ~8 % less CPU and the same ATE in mode
  /// full, but vio's ATE 25 % worse there (docs/viko_time.md "Fewer residuals").
  int min_feature_observations = 1;
  int min_features = 20;                ///< tracked features below which a frame is not used
  int min_constraining = 12;            ///< features seen in the newest and an older frame
  double dark_mean_intensity = 20.0;    ///< mean grey level below which an image is called dark
  /// Left images of a lower mean grey level are not tracked: the tracks end there and the frame
  /// fails with "dark image". In such a frame the scene is under the pixel noise (night_pronk's
  /// dark spans: mean 1.2, lit 30); tracking its equalised noise took twice a lit frame's time
  /// and gave the window nothing (docs/viko.md "Dark frames"). 0: track every frame.
  double min_mean_intensity = 5.0;
  /// χ² gate on (newest ⊟ prior)ᵀ P⁻¹ (newest ⊟ prior), 15 dof: 99.99 %.
  double max_prior_chi2 = 44.3;
  /// Added to the prior's variances on the estimated blocks: a filter may hold a block exactly
  /// (position and yaw at initialisation define the world), which has no inverse.
  double prior_variance_floor = 1e-10;
  double max_imu_gap = 0.02;            ///< s: IMU may end this much before a frame (held)
  int lidar_scans = 3;                  ///< recent LiDAR scans kept for depth consistency
  FeatureTrackerOptions tracker;        ///< incl. keyframe parallax / track thresholds
  SuperpixelDepthOptions superpixels;
  TriangulationOptions triangulation;
};

struct VikoHealth {
  int tracked_features = 0;
  int stereo_matches = 0;
  int new_features = 0;
  int observations = 0;          ///< reprojection factors added for this frame
  int constraining_features = 0; ///< newest-frame features with an older observation
  int window_features = 0;
  int pending_features = 0;      ///< tracked, not yet seen in min_feature_observations frames
  int window_frames = 0;
  int depth_factors = 0;         ///< depth-consistency factors added for this frame
  int ndt_cells = 0;
  int foot_factors = 0;          ///< foot factors added for this frame (one per leg)
  int outliers_removed = 0;
  double function_tolerance = 0.0;  ///< the window solve's (function_tolerance or function_tolerance_lidar)
  double model_error_tolerance = 0.0;  ///< the window solve's (model_error_tolerance or its _lidar)
  int solve_iterations = 0;
  /// Steps computed (Ceres' linear solves), taken or not: a solve that ends by its function
  /// tolerance computes one more than it takes (docs/viko_time.md "The step Ceres computes to discard it").
  int solve_linear_solves = 0;
  double initial_cost = 0.0, final_cost = 0.0;
  double prior_chi2 = 0.0;
  double mean_intensity = -1.0;  ///< of the left image (-1: tracks given directly)
  bool keyframe = false;
  double front_end_ms = 0.0, depth_ms = 0.0, solve_ms = 0.0, covariance_ms = 0.0;
  /// Ceres' own split of solve_ms (both solves): problem setup, Jacobian evaluation, linear solves.
  double solve_setup_ms = 0.0, solve_jacobian_ms = 0.0, solve_linear_ms = 0.0;
  double slide_ms = 0.0;  ///< marginalising or dropping a frame after the solve
  double superpixels_ms = 0.0;  ///< SEEDS labels, in track() (not in depth_ms)
};

/// A stereo frame through the front end (KLT tracking, Sec. III-C-3), ready for the window.
struct TrackedFrame {
  double t = 0.0;
  StereoFrameTracks tracks;
  double mean_intensity = -1.0;  ///< of the left image
  double front_end_ms = 0.0;     ///< the tracking
  /// SEEDS labels of the left image for depth consistency (empty when it is off), computed
  /// with the tracking so that the window's thread only groups the LiDAR points by them.
  cv::Mat superpixel_labels;
  double superpixels_ms = 0.0;
};

/// The filter's state at a frame as the IMU alone carries it from the result of the previous
/// frame in the window, without the filter's measurement updates (LIKO, legs) since. With it,
/// the filter enters the window as only what those updates added (Fig. 7): the window already
/// holds everything else the filter knows, and counting it again at every frame would make
/// the window, and the filter after it, trust itself more with each frame.
struct ImuOnlyPrior {
  State state;
  StateCovariance covariance = StateCovariance::Zero();
};

struct VikoResult {
  double t = 0.0;
  bool updated = false;
  bool in_window = false;        ///< the frame stays in the window (updated, or its first frame)
  std::string failure;           ///< why not updated (empty when updated)
  State state;                   ///< the prior when not updated
  StateCovariance covariance = StateCovariance::Zero();
  VikoHealth health;
};

class VikoModule {
 public:
  /// Camera extrinsics come from the prior State (T_imu_cam0, T_imu_cam1). Throws
  /// std::invalid_argument for use_legs without a robot model (it must outlive the module) and bad sizes.
  VikoModule(const VikoConfig& config, const PinholeRadtanCamera& cam0, const PinholeRadtanCamera& cam1,
             const ImuNoise& noise, const RobotModel* robot = nullptr);

  void addImu(const ImuSample& sample);
  /// Joint states in the RobotModel's joint order (for the foot factors, with use_legs).
  void addJoints(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& dq);
  /// A registered LiDAR scan in the world frame (from LIKO), for depth consistency.
  void addLidarPointsWorld(double t, const std::vector<Vec3>& points_world);

  /// Tracks the stereo pair and runs the window; prior and P_prior are the filter's at t. The
  /// prior is the window's Gaussian prior on its first frame; on later frames it is the initial
  /// guess, and what the filter learnt since the previous frame enters as a factor when
  /// `imu_only` says what the filter would hold without its updates (null: it learnt nothing,
  /// as when the filter only propagates VIKO's results).
  VikoResult processFrame(double t, const cv::Mat& left, const cv::Mat& right, const State& prior,
                          const StateCovariance& P_prior, const ImuOnlyPrior* imu_only = nullptr);
  /// processFrame in two steps. track() touches only the feature tracker (created on the first
  /// call with the rig's T_left_right) and, with depth consistency, its own SEEDS (the frame's
  /// superpixel labels): it may run on another thread, one call at a time and in frame order,
  /// while processTracked() handles an earlier frame (with the labels track() computed).
  TrackedFrame track(double t, const cv::Mat& left, const cv::Mat& right, const Pose& T_left_right);
  /// `lidar_constrained`: the filter's last LiDAR update constrained the position in every
  /// direction (the window then stops at function_tolerance_lidar).
  VikoResult processTracked(const TrackedFrame& frame, const State& prior,
                            const StateCovariance& P_prior, const ImuOnlyPrior* imu_only = nullptr,
                            bool lidar_constrained = false);
  /// The back end alone on given tracks (tests, replays). `image` (optional, CV_8UC1) is used
  /// for the SEEDS superpixels of depth consistency; without it the superpixels are a regular
  /// grid of blocks of the same count.
  VikoResult processTracks(double t, const StereoFrameTracks& tracks, const State& prior,
                           const StateCovariance& P_prior, const cv::Mat& image = cv::Mat(),
                           const ImuOnlyPrior* imu_only = nullptr, bool lidar_constrained = false);

  /// Drops the window (the next frame starts a new one).
  void reset();
  const VikoConfig& config() const { return config_; }
  int numFrames() const { return window_ ? window_->numFrames() : 0; }
  /// World point of a tracked feature in the window (for checks), nothing if not there.
  std::optional<Vec3> featurePoint(int64_t track) const;

 private:
  /// `labels`: the image's superpixels when known (track()), else SEEDS runs on `image` here.
  VikoResult process(double t, const StereoFrameTracks& tracks, const State& prior, const StateCovariance& P_prior,
                     const cv::Mat& image, const cv::Mat& labels, const ImuOnlyPrior* imu_only,
                     bool lidar_constrained = false);
  void dropImuBefore(double t);  ///< keeps the last sample before t
  /// The filter on the newest frame (`frame`, just added at the prior): its full prior on a
  /// window's first frame, afterwards the factor of its updates since the previous frame.
  /// Returns whether a factor was added; false with *error set when the covariance is unusable.
  /// `idx`: the window's state indices (windowStateIndices), P_u the prior's covariance on them.
  bool addFilterFactor(SlidingWindow::Frame& frame, const State& prior, const std::vector<int>& idx,
                       const Eigen::MatrixXd& P_u, const ImuOnlyPrior* imu_only, std::string* error);
  /// Forgets the filter factors the window no longer holds (after it slid).
  void pruneFilterFactors();
  VikoResult fail(VikoResult result, const std::string& why);
  bool imuAt(double t, ImuSample* out) const;
  /// The body-frame velocity over (from.t, t_end]: the frame's estimate carried on by the IMU.
  std::function<Vec3(double)> bodyVelocityFrom(const SlidingWindow::Frame& from, double t_end) const;
  std::shared_ptr<ImuPreintegration> preintegrate(double t0, double t1, const Vec3& ba, const Vec3& bg,
                                                  std::string* error) const;
  int addDepthFactors(const StereoFrameTracks& tracks, const cv::Mat& image, const cv::Mat& labels,
                      const State& prior, int* cells);

  VikoConfig config_;
  PinholeRadtanCamera cam0_, cam1_;
  ImuNoise noise_;
  const RobotModel* robot_;
  std::unique_ptr<StereoFeatureTracker> tracker_;
  SuperpixelDepthGrouper grouper_;        ///< the window's thread (group; SEEDS without labels)
  SuperpixelDepthGrouper track_grouper_;  ///< track()'s SEEDS, on the front end's thread
  std::deque<ImuSample> imu_;
  std::deque<std::vector<Vec3>> lidar_;
  std::unique_ptr<SlidingWindow> window_;
  std::unique_ptr<FeatureManager> features_;
  std::unique_ptr<FootFactorManager> feet_;
  /// The window's extrinsic blocks (its frames store left-camera poses T_w_cl = T_w_b·T_b_cl).
  std::array<double, 7> T_b_cl_{}, T_cl_cr_{};
  bool extrinsics_free_ = false;  ///< T_b_cl estimated
  bool stereo_free_ = false;      ///< T_cl_cr estimated too (else the pair moves as one)
  /// Cameras whose extrinsic the window estimates (0, 1: the rig through cam0, 2).
  int estimatedCameras() const { return extrinsics_free_ ? (stereo_free_ ? 2 : 1) : 0; }
  /// The right camera as the filter holds it, T_b_cr = T_b_cl·T_cl_cr (not a window block).
  Pose rightExtrinsic() const;
  std::vector<bool> keyframe_;  ///< per window frame, parallel to the window
  /// The filter's factors on the window's frames (for the covariance; the window owns them too).
  std::vector<WindowFactor> filter_factors_;
};

}  // namespace lviq
