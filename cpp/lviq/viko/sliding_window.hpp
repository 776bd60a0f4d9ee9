#pragma once
// The VIKO sliding window (paper eq. 6, VINS-Fusion's window): up to N frames with their
// states, feature inverse depths, IMU factors between consecutive frames, factors built
// elsewhere (stereo reprojection, depth consistency, foot preintegration: any
// ceres::CostFunction on blocks the window knows) and the marginalisation prior.
//
// Parameter blocks: pose (7: p, q xyzw, on PoseManifold), speed_bias (9: v, ba, bg), inverse
// depth (1), and external blocks registered by the caller (e.g. camera extrinsics). Frames and
// features live on the heap, so their block addresses stay valid while the window slides.
//
// The pose block is the body pose T_w_b, or with setCameraFrame(T_b_c) the camera's pose
// T_w_c = T_w_b·T_b_c (VIKO: the left camera, so that the estimated T_b_c is in no visual
// residual). The window's own IMU factors and bodyFrameFactor() then see T_w_b = T_w_c·T_b_c⁻¹
// through ComposedPoseFactor; addFrame() and bodyPose() speak of the body pose either way.
#include <ceres/ceres.h>

#include <array>
#include <deque>
#include <map>
#include <memory>
#include <set>
#include <unordered_set>
#include <vector>

#include "lviq/math/se3.hpp"
#include "lviq/viko/composed_pose_factor.hpp"
#include "lviq/viko/imu_preintegration.hpp"
#include "lviq/viko/marginalization.hpp"

namespace lviq {

struct SlidingWindowConfig {
  int size = 10;                        ///< frames kept (N)
  int max_iterations = 10;
  double max_solver_time = 0.05;        ///< [s] per solve
  double function_tolerance = 1e-6;     ///< Ceres': stop when the cost's relative decrease is below this
  /// Ceres': stop before a step when the step along the gradient, max|x - x ⊞ (-g)|, is below this
  double gradient_tolerance = 1e-10;
  /// A solve that ends by function_tolerance computes one more step (a linear solve and an
  /// evaluation of the cost) only to find its decrease below the tolerance and discard it. With
  /// this > 0 a solve stops instead after an accepted step whose decrease the quadratic model
  /// predicted to within this × function_tolerance × the cost: by Gauss-Newton's reasoning
  /// what the model missed over that step is about what the next step can still take; not so
  /// where damped steps creep along a weakly observed direction, which it then leaves short.
  /// 0: off, Ceres' rule alone (docs/viko_time.md "The step Ceres computes to discard it").
  double model_error_tolerance = 0.0;
  ceres::LinearSolverType linear_solver = ceres::DENSE_SCHUR;
  /// Inverse depths kept in one block of memory; while every feature fits, a Schur solver is
  /// given its elimination order (see solve()) instead of working it out on every solve.
  int feature_capacity = 8192;
  /// Max-norm bias change after which a preintegration is repropagated before a solve.
  double bias_repropagation_threshold = 1e-2;
  Vec3 gravity = Vec3(0.0, 0.0, -9.81);  ///< world frame, from the filter estimate
};

using Vec9 = Eigen::Matrix<double, 9, 1>;

class SlidingWindow {
 public:
  struct Frame {
    long id = 0;
    double t = 0.0;
    std::array<double, 7> pose{};        ///< p, q (x, y, z, w) of T_w_b, or of T_w_c (setCameraFrame)
    std::array<double, 9> speed_bias{};  ///< v, ba, bg
    /// IMU from the previous frame to this one (null for the first frame).
    std::shared_ptr<ImuPreintegration> imu;
  };
  using FactorId = long;

  explicit SlidingWindow(const SlidingWindowConfig& config = {});

  /// Frames store the camera pose T_w_c = T_w_b·T_b_c of `T_b_c`, an external block already
  /// added (addExternalBlock, PoseManifold). Throws std::logic_error once frames exist.
  void setCameraFrame(double* T_b_c);
  /// The camera extrinsic of setCameraFrame (null: frames store body poses).
  double* cameraExtrinsic() const { return T_b_c_; }
  /// A frame's body pose T_w_b (its pose block, or the camera's composed with T_b_c⁻¹).
  Pose bodyPose(const Frame& frame) const;
  /// The frame's body pose as a factor's parameter block (composePoseBlocks).
  FactorBlock bodyPoseBlock(const Frame& frame) const;
  /// A factor written on body poses (`blocks`: frame pose blocks and any others), on the
  /// window's blocks: itself when frames store body poses, else a ComposedPoseFactor.
  ComposedFactor bodyFrameFactor(std::shared_ptr<ceres::CostFunction> cost, const std::vector<double*>& blocks) const;
  /// The IMU factor of frame `index` ≥ 1 (from the previous frame), on the window's blocks.
  ComposedFactor imuFactor(int index) const;

  /// Appends a frame with an initial guess of its body pose (p, R); `imu` must start at the previous frame's time and
  /// end at t (required unless the window is empty). Returns the frame id. Throws
  /// std::invalid_argument on a missing or mismatched preintegration or a full window.
  long addFrame(double t, const Vec3& p, const Mat3& R, const Vec9& speed_bias,
                std::shared_ptr<ImuPreintegration> imu);
  /// A Gaussian prior (15x15 information on δp, δθ of its pose block, δv, δba, δbg) on a frame's current
  /// state (e.g. the first frame with the filter's covariance), added as a factor.
  FactorId addStatePrior(long frame, const Eigen::Matrix<double, 15, 15>& information);

  /// A feature's inverse depth, marginalised with its anchor frame. Returns its block.
  double* addFeature(long feature, long anchor_frame, double inverse_depth);
  /// Removes features and every factor on them (no marginalisation: e.g. outliers), in one
  /// pass over the factors. Unknown ids are ignored.
  void removeFeatures(const std::vector<long>& features);
  void removeFeature(long feature) { removeFeatures({feature}); }
  /// A block owned by the caller (e.g. an extrinsic), optionally held constant.
  void addExternalBlock(double* block, int size, std::shared_ptr<const ceres::Manifold> manifold,
                        bool constant);

  /// A factor built elsewhere, on blocks of this window (frame, feature or external blocks).
  FactorId addFactor(std::shared_ptr<ceres::CostFunction> cost, std::shared_ptr<ceres::LossFunction> loss,
                     std::vector<double*> blocks);

  /// Repropagates the preintegrations whose bias moved and solves eq. 6 with Ceres.
  /// max_iterations < 0, function_tolerance <= 0, model_error_tolerance < 0: the config's.
  ceres::Solver::Summary solve(int max_iterations = -1, double function_tolerance = -1.0,
                               double model_error_tolerance = -1.0);

  /// Marginalises the oldest frame: every factor on it (and on the features it anchors) goes
  /// into the prior. Returns the ids of the features marginalised with it.
  std::vector<long> marginalizeOldest();
  /// Drops the second-newest frame (a non-keyframe): its factors are discarded, its IMU
  /// interval is merged into the next one, and it is marginalised out of the prior if the
  /// prior holds it. Features anchored in it are removed (their ids are returned) so that
  /// the caller can re-anchor them.
  std::vector<long> dropSecondNewest();

  int numFrames() const { return static_cast<int>(frames_.size()); }
  const Frame& frame(int index) const { return *frames_.at(index); }
  Frame& frame(int index) { return *frames_.at(index); }
  const Frame& frameById(long id) const;
  Frame& frameById(long id);
  int numFactors() const { return static_cast<int>(factors_.size()); }
  bool hasPrior() const { return prior_ != nullptr; }
  /// The marginalisation prior (null before the first marginalisation).
  const std::shared_ptr<const MarginalizationPrior>& marginalizationPrior() const { return prior_; }
  const SlidingWindowConfig& config() const { return config_; }

 private:
  struct Feature {
    long anchor_frame = 0;
    double* inverse_depth = nullptr;   ///< a slot of depth_slots_, or `overflow`
    int slot = -1;                     ///< index in depth_slots_, -1 when it did not fit
    std::unique_ptr<double> overflow;  ///< the block when depth_slots_ was full
  };
  struct External {
    int size = 0;
    std::shared_ptr<const ceres::Manifold> manifold;
    bool constant = false;
  };
  struct Factor {
    std::shared_ptr<ceres::CostFunction> cost;
    std::shared_ptr<ceres::LossFunction> loss;
    std::vector<double*> blocks;
  };

  bool knownBlock(const double* block) const;
  std::shared_ptr<const ceres::Manifold> manifoldOf(const double* block) const;
  // Factors touching any block in `blocks`, removed from the window.
  std::vector<Factor> takeFactorsTouching(const std::vector<const double*>& blocks);
  // The new prior: `factors` (and the old prior) linearised, `dropped` eliminated.
  void marginalize(const std::vector<Factor>& factors, const std::vector<const double*>& dropped);
  std::vector<long> featuresAnchoredIn(long frame) const;
  // Forgets a feature's block (its factors must be gone) and frees its slot.
  void eraseFeature(std::map<long, std::unique_ptr<Feature>>::iterator it);

  SlidingWindowConfig config_;
  std::shared_ptr<const ceres::Manifold> pose_manifold_;
  double* T_b_c_ = nullptr;  ///< setCameraFrame's extrinsic (null: body poses)
  long next_frame_id_ = 0;
  FactorId next_factor_id_ = 0;
  std::deque<std::unique_ptr<Frame>> frames_;
  std::map<long, std::unique_ptr<Feature>> features_;
  // The inverse depths' memory, allocated once: Ceres orders the blocks of an elimination
  // group by address, so one array whose slots are handed out lowest-free-first gives the same
  // order (and the same result) for the same input.
  std::vector<double> depth_slots_;
  std::set<int> free_slots_;  ///< freed slots below next_slot_
  int next_slot_ = 0;         ///< slots from here on were never used
  int overflowing_ = 0;  ///< features outside depth_slots_ (Ceres then orders by itself)
  std::map<double*, External> externals_;
  std::map<FactorId, Factor> factors_;
  std::unordered_set<const double*> blocks_;  ///< every frame, feature and external block (knownBlock)
  std::shared_ptr<const MarginalizationPrior> prior_;
};

}  // namespace lviq
