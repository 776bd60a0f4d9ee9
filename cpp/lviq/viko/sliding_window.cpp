#include "lviq/viko/sliding_window.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

#include "lviq/viko/imu_factor.hpp"
#include "lviq/viko/pose_manifold.hpp"

namespace lviq {
namespace {
bool contains(const std::vector<const double*>& v, const double* x) { return std::find(v.begin(), v.end(), x) != v.end(); }
}  // namespace

SlidingWindow::SlidingWindow(const SlidingWindowConfig& config)
    : config_(config), pose_manifold_(std::make_shared<PoseManifold>()),
      depth_slots_(static_cast<size_t>(std::max(0, config.feature_capacity)), 0.0) {
  if (config.size < 2) throw std::invalid_argument("SlidingWindow: the window needs at least 2 frames");
}

void SlidingWindow::setCameraFrame(double* T_b_c) {
  if (!frames_.empty()) throw std::logic_error("SlidingWindow::setCameraFrame: the window already has frames");
  if (externals_.count(T_b_c) == 0 || externals_.at(T_b_c).size != 7) {
    throw std::invalid_argument("SlidingWindow::setCameraFrame: the extrinsic must be an external pose block");
  }
  T_b_c_ = T_b_c;
}

Pose SlidingWindow::bodyPose(const Frame& frame) const {
  const Pose stored = readPose(frame.pose.data());
  return T_b_c_ == nullptr ? stored : stored * readPose(T_b_c_).inverse();
}

FactorBlock SlidingWindow::bodyPoseBlock(const Frame& frame) const {
  double* pose = const_cast<double*>(frame.pose.data());
  if (T_b_c_ == nullptr) return pose;
  return ComposedPose{pose, T_b_c_, true};
}

ComposedFactor SlidingWindow::bodyFrameFactor(std::shared_ptr<ceres::CostFunction> cost,
                                              const std::vector<double*>& blocks) const {
  if (T_b_c_ == nullptr) return {std::move(cost), blocks};
  std::vector<FactorBlock> composed;
  for (double* b : blocks) {
    const auto it = std::find_if(frames_.begin(), frames_.end(), [&](const auto& f) { return f->pose.data() == b; });
    composed.push_back(it == frames_.end() ? FactorBlock(b) : bodyPoseBlock(**it));
  }
  return composePoseBlocks(std::move(cost), composed);
}

ComposedFactor SlidingWindow::imuFactor(int index) const {
  Frame& prev = *frames_.at(index - 1);
  Frame& cur = *frames_.at(index);
  return bodyFrameFactor(std::make_shared<ImuFactor>(cur.imu, config_.gravity),
                         {prev.pose.data(), prev.speed_bias.data(), cur.pose.data(), cur.speed_bias.data()});
}

long SlidingWindow::addFrame(double t, const Vec3& p, const Mat3& R, const Vec9& speed_bias,
                             std::shared_ptr<ImuPreintegration> imu) {
  if (numFrames() >= config_.size) throw std::invalid_argument("SlidingWindow::addFrame: the window is full");
  if (!frames_.empty()) {
    if (!imu) throw std::invalid_argument("SlidingWindow::addFrame: no IMU preintegration from the previous frame");
    if (std::abs(imu->startTime() - frames_.back()->t) > 1e-6 || std::abs(imu->endTime() - t) > 1e-6) {
      throw std::invalid_argument("SlidingWindow::addFrame: the preintegration does not span the previous frame to t");
    }
  }
  auto f = std::make_unique<Frame>();
  f->id = next_frame_id_++;
  f->t = t;
  const Pose T_w_stored = T_b_c_ == nullptr ? Pose(R, p) : Pose(R, p) * readPose(T_b_c_);
  storePose(T_w_stored.t, T_w_stored.R, f->pose.data());
  Eigen::Map<Vec9>(f->speed_bias.data()) = speed_bias;
  f->imu = frames_.empty() ? nullptr : std::move(imu);
  blocks_.insert(f->pose.data());
  blocks_.insert(f->speed_bias.data());
  frames_.push_back(std::move(f));
  return frames_.back()->id;
}

const SlidingWindow::Frame& SlidingWindow::frameById(long id) const {
  for (const auto& f : frames_) {
    if (f->id == id) return *f;
  }
  throw std::out_of_range("SlidingWindow: no frame with this id");
}

SlidingWindow::Frame& SlidingWindow::frameById(long id) {
  return const_cast<Frame&>(static_cast<const SlidingWindow*>(this)->frameById(id));
}

SlidingWindow::FactorId SlidingWindow::addStatePrior(long frame, const Eigen::Matrix<double, 15, 15>& information) {
  Frame& f = frameById(frame);
  auto prior = gaussianPrior({{f.pose.data(), 7, 0, 0, pose_manifold_, {}}, {f.speed_bias.data(), 9, 0, 0, nullptr, {}}},
                             information);
  return addFactor(std::make_shared<MarginalizationFactor>(prior), nullptr, {f.pose.data(), f.speed_bias.data()});
}

double* SlidingWindow::addFeature(long feature, long anchor_frame, double inverse_depth) {
  frameById(anchor_frame);  // throws if unknown
  if (features_.count(feature)) throw std::invalid_argument("SlidingWindow::addFeature: feature already in the window");
  auto& f = features_[feature];
  f = std::make_unique<Feature>();
  f->anchor_frame = anchor_frame;
  if (!free_slots_.empty() || next_slot_ < static_cast<int>(depth_slots_.size())) {
    if (free_slots_.empty()) {
      f->slot = next_slot_++;
    } else {  // a freed slot: all are below next_slot_, so this is the lowest free one
      f->slot = *free_slots_.begin();
      free_slots_.erase(free_slots_.begin());
    }
    f->inverse_depth = &depth_slots_[static_cast<size_t>(f->slot)];
  } else {
    f->overflow = std::make_unique<double>();
    f->inverse_depth = f->overflow.get();
    ++overflowing_;
  }
  *f->inverse_depth = inverse_depth;
  blocks_.insert(f->inverse_depth);
  return f->inverse_depth;
}

void SlidingWindow::eraseFeature(std::map<long, std::unique_ptr<Feature>>::iterator it) {
  blocks_.erase(it->second->inverse_depth);
  if (it->second->slot >= 0) {
    free_slots_.insert(it->second->slot);
  } else {
    --overflowing_;
  }
  features_.erase(it);
}

void SlidingWindow::removeFeatures(const std::vector<long>& features) {
  std::vector<const double*> blocks;
  for (long id : features) {
    const auto it = features_.find(id);
    if (it != features_.end()) blocks.push_back(it->second->inverse_depth);
  }
  if (blocks.empty()) return;
  takeFactorsTouching(blocks);  // one pass over the factors for all of them
  for (long id : features) {
    const auto it = features_.find(id);
    if (it != features_.end()) eraseFeature(it);
  }
}

void SlidingWindow::addExternalBlock(double* block, int size, std::shared_ptr<const ceres::Manifold> manifold,
                                     bool constant) {
  if (block == nullptr || size <= 0 || (manifold && manifold->AmbientSize() != size)) {
    throw std::invalid_argument("SlidingWindow::addExternalBlock: bad block");
  }
  externals_[block] = {size, std::move(manifold), constant};
  blocks_.insert(block);
}

bool SlidingWindow::knownBlock(const double* block) const { return blocks_.count(block) > 0; }

std::shared_ptr<const ceres::Manifold> SlidingWindow::manifoldOf(const double* block) const {
  for (const auto& f : frames_) {
    if (block == f->pose.data()) return pose_manifold_;
  }
  const auto it = externals_.find(const_cast<double*>(block));
  return it == externals_.end() ? nullptr : it->second.manifold;
}

SlidingWindow::FactorId SlidingWindow::addFactor(std::shared_ptr<ceres::CostFunction> cost,
                                                 std::shared_ptr<ceres::LossFunction> loss,
                                                 std::vector<double*> blocks) {
  if (!cost || cost->parameter_block_sizes().size() != blocks.size()) {
    throw std::invalid_argument("SlidingWindow::addFactor: blocks do not match the cost function");
  }
  for (const double* b : blocks) {
    if (!knownBlock(b)) throw std::invalid_argument("SlidingWindow::addFactor: a block is not in the window");
  }
  factors_[next_factor_id_] = {std::move(cost), std::move(loss), std::move(blocks)};
  return next_factor_id_++;
}

std::vector<SlidingWindow::Factor> SlidingWindow::takeFactorsTouching(const std::vector<const double*>& blocks) {
  std::vector<Factor> taken;
  const std::unordered_set<const double*> touched(blocks.begin(), blocks.end());
  for (auto it = factors_.begin(); it != factors_.end();) {
    const auto& fb = it->second.blocks;
    if (std::any_of(fb.begin(), fb.end(), [&](const double* b) { return touched.count(b) > 0; })) {
      taken.push_back(std::move(it->second));
      it = factors_.erase(it);
    } else {
      ++it;
    }
  }
  return taken;
}

std::vector<long> SlidingWindow::featuresAnchoredIn(long frame) const {
  std::vector<long> ids;
  for (const auto& [id, feature] : features_) {
    if (feature->anchor_frame == frame) ids.push_back(id);
  }
  return ids;
}

namespace {

// Stops a solve after an accepted step whose actual decrease d the model predicted to within
// `bound` of the cost after it (SlidingWindowConfig::model_error_tolerance). Ceres reports d and
// ρ = d / m, m the model's predicted decrease, so the model's error is |d − m| = |d (1 − 1/ρ)|.
class StopWhenTheModelPredictsTheStep final : public ceres::IterationCallback {
 public:
  explicit StopWhenTheModelPredictsTheStep(double bound) : bound_(bound) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (s.iteration == 0 || !s.step_is_successful || !(s.relative_decrease > 0.0)) return ceres::SOLVER_CONTINUE;
    const double model_error = std::abs(s.cost_change * (1.0 - 1.0 / s.relative_decrease));
    return model_error < bound_ * s.cost ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  double bound_;
};

}  // namespace

ceres::Solver::Summary SlidingWindow::solve(int max_iterations, double function_tolerance,
                                           double model_error_tolerance) {
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  for (const auto& f : frames_) {
    problem.AddParameterBlock(f->pose.data(), 7, const_cast<ceres::Manifold*>(pose_manifold_.get()));
    problem.AddParameterBlock(f->speed_bias.data(), 9);
  }
  for (auto& [id, feature] : features_) problem.AddParameterBlock(feature->inverse_depth, 1);
  for (auto& [block, e] : externals_) {
    problem.AddParameterBlock(block, e.size, const_cast<ceres::Manifold*>(e.manifold.get()));
    if (e.constant) problem.SetParameterBlockConstant(block);
  }
  // IMU factors about the current bias estimates (repropagated when they moved too far).
  std::vector<ComposedFactor> imu_factors;
  for (size_t k = 1; k < frames_.size(); ++k) {
    const Eigen::Map<const Vec9> sb(frames_[k - 1]->speed_bias.data());
    frames_[k]->imu->updateBias(sb.segment<3>(3), sb.segment<3>(6), config_.bias_repropagation_threshold);
    imu_factors.push_back(imuFactor(static_cast<int>(k)));
    problem.AddResidualBlock(imu_factors.back().cost.get(), nullptr, imu_factors.back().stored);
  }
  std::unique_ptr<MarginalizationFactor> prior_factor;
  if (prior_) {
    prior_factor = std::make_unique<MarginalizationFactor>(prior_);
    problem.AddResidualBlock(prior_factor.get(), nullptr, prior_->addresses());
  }
  for (auto& [id, f] : factors_) problem.AddResidualBlock(f.cost.get(), f.loss.get(), f.blocks);

  ceres::Solver::Options options;
  options.linear_solver_type = config_.linear_solver;
  options.max_num_iterations = max_iterations < 0 ? config_.max_iterations : max_iterations;
  options.max_solver_time_in_seconds = config_.max_solver_time;
  options.function_tolerance = function_tolerance > 0.0 ? function_tolerance : config_.function_tolerance;
  options.gradient_tolerance = config_.gradient_tolerance;
  options.num_threads = 1;  // deterministic
  if (overflowing_ == 0 && !features_.empty() &&
      (config_.linear_solver == ceres::DENSE_SCHUR || config_.linear_solver == ceres::SPARSE_SCHUR ||
       config_.linear_solver == ceres::ITERATIVE_SCHUR)) {
    // The elimination order Ceres would otherwise compute on every solve (an independent set
    // of the whole problem's graph, a large part of its set-up): the inverse depths first (no
    // factor couples two of them), in slot order; then each frame's pose and speed-bias, in
    // window order, and the external blocks (by address, as Ceres would take them).
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (auto& [id, feature] : features_) ordering->AddElementToGroup(feature->inverse_depth, 0);
    int group = 1;
    for (const auto& f : frames_) {
      ordering->AddElementToGroup(f->pose.data(), group);
      ordering->AddElementToGroup(f->speed_bias.data(), group++);
    }
    for (auto& [block, e] : externals_) ordering->AddElementToGroup(block, group++);
    options.linear_solver_ordering = ordering;
  }
  const double model_error = model_error_tolerance < 0.0 ? config_.model_error_tolerance : model_error_tolerance;
  StopWhenTheModelPredictsTheStep stop(model_error * options.function_tolerance);
  if (model_error > 0.0) options.callbacks.push_back(&stop);
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  return summary;
}

void SlidingWindow::marginalize(const std::vector<Factor>& factors, const std::vector<const double*>& dropped) {
  Marginalization marg;
  for (const auto& f : frames_) marg.setManifold(f->pose.data(), pose_manifold_);
  for (const auto& [block, e] : externals_) {
    if (e.manifold) marg.setManifold(block, e.manifold);
  }
  const std::unordered_set<const double*> dropped_set(dropped.begin(), dropped.end());
  auto add = [&](std::shared_ptr<const ceres::CostFunction> cost, std::shared_ptr<const ceres::LossFunction> loss,
                 const std::vector<double*>& blocks) {
    std::vector<int> drop;
    for (size_t k = 0; k < blocks.size(); ++k) {
      if (dropped_set.count(blocks[k])) drop.push_back(static_cast<int>(k));
    }
    marg.addResidualBlock(std::move(cost), std::move(loss), blocks, drop);
  };
  for (const Factor& f : factors) add(f.cost, f.loss, f.blocks);
  if (prior_) add(std::make_shared<MarginalizationFactor>(prior_), nullptr, prior_->addresses());
  auto prior = marg.marginalize();
  prior_ = prior->J0.rows() > 0 ? std::move(prior) : nullptr;  // nothing left to remember
}

std::vector<long> SlidingWindow::marginalizeOldest() {
  if (numFrames() < 2) throw std::logic_error("SlidingWindow::marginalizeOldest: needs two frames");
  Frame& oldest = *frames_[0];
  Frame& next = *frames_[1];
  const std::vector<long> gone = featuresAnchoredIn(oldest.id);
  std::vector<const double*> dropped = {oldest.pose.data(), oldest.speed_bias.data()};
  for (long id : gone) dropped.push_back(features_.at(id)->inverse_depth);

  std::vector<Factor> factors = takeFactorsTouching(dropped);
  const Eigen::Map<const Vec9> sb(oldest.speed_bias.data());
  next.imu->updateBias(sb.segment<3>(3), sb.segment<3>(6), config_.bias_repropagation_threshold);
  ComposedFactor imu = imuFactor(1);
  factors.push_back({std::move(imu.cost), nullptr, std::move(imu.stored)});
  marginalize(factors, dropped);
  blocks_.erase(oldest.pose.data());
  blocks_.erase(oldest.speed_bias.data());
  for (long id : gone) eraseFeature(features_.find(id));
  next.imu = nullptr;
  frames_.pop_front();
  return gone;
}

std::vector<long> SlidingWindow::dropSecondNewest() {
  if (numFrames() < 3) throw std::logic_error("SlidingWindow::dropSecondNewest: needs three frames");
  Frame& gone_frame = *frames_[frames_.size() - 2];
  Frame& newest = *frames_.back();
  const std::vector<long> gone = featuresAnchoredIn(gone_frame.id);
  const std::vector<const double*> blocks = {gone_frame.pose.data(), gone_frame.speed_bias.data()};
  // Discarded, not marginalised: a non-keyframe's measurements and the features it anchors
  // (their factors are taken in one pass over the window's factors).
  std::vector<const double*> taken = blocks;
  for (long id : gone) taken.push_back(features_.at(id)->inverse_depth);
  takeFactorsTouching(taken);
  for (long id : gone) eraseFeature(features_.find(id));
  auto merged = std::make_shared<ImuPreintegration>(*gone_frame.imu);
  merged->append(*newest.imu);
  newest.imu = std::move(merged);
  if (prior_) {
    const auto addresses = prior_->addresses();
    if (std::any_of(addresses.begin(), addresses.end(), [&](const double* b) { return contains(blocks, b); })) {
      marginalize({}, blocks);
    }
  }
  for (const double* b : blocks) blocks_.erase(b);
  frames_.erase(frames_.end() - 2);
  return gone;
}

}  // namespace lviq
