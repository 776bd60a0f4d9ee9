// The VIKO module's back end on a synthetic stereo scene (tracks injected with processTracks):
// VIO accuracy against ground truth and against IMU-only propagation, re-anchored features,
// depth consistency pulling noisy feature depths onto the LiDAR planes, the outlier gate and its
// polish (and when it waits), the stereo pair held rigid, and the refusals (too few features, a
// prior the images contradict).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <functional>
#include <random>

#include "lviq/imu/imu_propagator.hpp"
#include "lviq/viko/viko_module.hpp"
#include "lviq/viko/window_covariance.hpp"
#include "test_viko_module_scene.hpp"

namespace lviq {
namespace {

using testing::initialCovariance;
using testing::sceneNoise;
using testing::StereoScene;

struct SceneRun {
  double max_p = 0, final_p = 0, max_r = 0, max_v = 0, rms_p = 0;
  int frames = 0, updates = 0;
  double mean_plane_distance = 0;  // of the window's features at the end
  double mean_landmark_error = 0;
  double mean_nees = 0;          // of (p, θ, v) against the returned covariance, over updates
  double min_eigenvalue = 1e9;   // of the returned covariances
  double max_gravity_change = 0; // of the gravity block, which VIKO does not estimate
  State last;                    // the filter's state after the last frame
  std::vector<std::string> failures;
};

// A test's view into runScene's frames (1, 2, ...): edit a frame's tracks before VIKO sees
// them, read the result and the module after.
struct FrameHooks {
  std::function<void(int frame, const StereoScene& scene, StereoFrameTracks& tracks)> before;
  std::function<void(int frame, const VikoResult& result, const VikoModule& viko)> after;
};

// The estimator's role in the alternation: propagate the filter with the IMU, hand its state
// to VIKO at every frame, adopt VIKO's result when it updated.
// With fix_sigma > 0 the filter also takes a position fix (truth plus noise, like a LIKO update)
// halfway between frames, and VIKO gets the IMU-only propagation of its last result as the
// estimator gives it (ImuOnlyPrior).
SceneRun runScene(VikoConfig config, double duration, bool use_viko, bool with_lidar, double pixel_noise = 0.3,
                  double fix_sigma = 0.0, const FrameHooks& hooks = {},
                  const StateCovariance& P0 = initialCovariance(), bool lidar_constrained = false) {
  StereoScene scene;
  scene.pixel_noise = pixel_noise;
  const ImuNoise noise = sceneNoise();
  std::mt19937 rng(11);
  VikoModule viko(config, scene.cam, scene.cam, noise);
  ImuPropagator filter(noise);
  const double rate = 200.0, dt = 1.0 / rate;
  State x0 = scene.trueState(0.0);
  x0.ba.setZero();
  x0.bg.setZero();
  filter.initialize(x0, P0, scene.imu(0.0, noise, dt, rng));
  ImuPropagator imu_only(noise, {0.1, false});
  imu_only.initialize(x0, P0, scene.imu(0.0, noise, dt, rng));
  viko.addImu(scene.imu(0.0, noise, dt, rng));
  std::mt19937 fix_rng(5);  // its own: the images and the IMU are the same with and without fixes
  std::normal_distribution<double> fix_noise(0.0, fix_sigma);
  std::vector<int> lengths;
  SceneRun out;
  const int n = static_cast<int>(duration * rate);
  for (int k = 1; k <= n; ++k) {
    const double t = k * dt;
    const ImuSample s = scene.imu(t, noise, dt, rng);
    filter.propagate(s);
    imu_only.propagate(s);
    viko.addImu(s);
    if (fix_sigma > 0.0 && k % 20 == 10) {  // a position fix: the Kalman update with H = [I 0 ...]
      const StateCovariance& P = filter.covariance();
      const Mat3 S = P.block<3, 3>(StateIndex::kP, StateIndex::kP) + fix_sigma * fix_sigma * Mat3::Identity();
      const Eigen::Matrix<double, StateIndex::kDim, 3> K = P.middleCols<3>(StateIndex::kP) * S.inverse();
      const Vec3 z = scene.traj.position(t) + Vec3(fix_noise(fix_rng), fix_noise(fix_rng), fix_noise(fix_rng));
      const StateVector dx = K * (z - filter.state().p);
      filter.setState(filter.state().boxplus(dx), P - K * P.middleRows<3>(StateIndex::kP));
    }
    if (k % 20 != 0) continue;  // 10 Hz camera
    if (use_viko) {
      StereoFrameTracks tracks = scene.tracks(t, rng, &lengths);
      tracks.is_keyframe = (k / 20) % 2 == 0;
      if (hooks.before) hooks.before(k / 20, scene, tracks);
      if (with_lidar) viko.addLidarPointsWorld(t, scene.lidarPoints(4000, rng));
      const ImuOnlyPrior carried{imu_only.state(), imu_only.covariance()};
      const VikoResult r = viko.processTracks(t, tracks, filter.state(), filter.covariance(), cv::Mat(),
                                              fix_sigma > 0.0 && viko.numFrames() > 0 ? &carried : nullptr,
                                              lidar_constrained);
      if (hooks.after) hooks.after(k / 20, r, viko);
      if (r.in_window) imu_only.setState(r.state, r.covariance);
      if (r.updated) {
        const State truth = scene.trueState(t);
        Eigen::Matrix<double, 9, 1> e;
        e << r.state.p - truth.p, so3::Log(truth.R.transpose() * r.state.R), r.state.v - truth.v;
        Eigen::Matrix<double, 9, 9> C;
        const int b[3] = {StateIndex::kP, StateIndex::kR, StateIndex::kV};
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) C.block<3, 3>(3 * i, 3 * j) = r.covariance.block<3, 3>(b[i], b[j]);
        }
        out.mean_nees += e.dot(C.ldlt().solve(e));
        const StateCovariance& Pf = filter.covariance();
        out.max_gravity_change = std::max(out.max_gravity_change,
            (r.covariance.block<2, 2>(StateIndex::kG, StateIndex::kG) - Pf.block<2, 2>(StateIndex::kG, StateIndex::kG)).norm());
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(r.covariance.topLeftCorner<15, 15>());
        out.min_eigenvalue = std::min(out.min_eigenvalue, es.eigenvalues().minCoeff());
        filter.setState(r.state, r.covariance);
        ++out.updates;
      } else {
        out.failures.push_back(r.failure);
      }
    }
    ++out.frames;
    const State& x = filter.state();
    out.final_p = (x.p - scene.traj.position(t)).norm();
    if (t > 0.5) out.max_p = std::max(out.max_p, out.final_p);
    out.rms_p += out.final_p * out.final_p;
    out.max_r = std::max(out.max_r, so3::Log(x.R.transpose() * scene.traj.rotation(t)).norm());
    out.max_v = std::max(out.max_v, (x.v - scene.traj.velocity(t)).norm());
  }
  out.last = filter.state();
  int m = 0;
  for (size_t i = 0; i < scene.landmarks.size(); ++i) {
    if (const auto p = viko.featurePoint(static_cast<int64_t>(i))) {
      out.mean_plane_distance += StereoScene::planeDistance(*p);
      out.mean_landmark_error += (*p - scene.landmarks[i]).norm();
      ++m;
    }
  }
  if (out.updates > 0) out.mean_nees /= out.updates;
  if (out.frames > 0) out.rms_p = std::sqrt(out.rms_p / out.frames);
  if (m > 0) {
    out.mean_plane_distance /= m;
    out.mean_landmark_error /= m;
  }
  return out;
}

TEST(VikoModule, VioTracksThePoseWithinCentimetres) {
  VikoConfig config;
  const SceneRun imu_only = runScene(config, 4.0, false, false);
  const SceneRun vio = runScene(config, 4.0, true, false);
  for (const auto& f : vio.failures) std::cout << "  not updated: " << f << "\n";
  std::cout << "IMU only: final position error " << imu_only.final_p << " m; VIO: final " << vio.final_p
            << " m, max " << vio.max_p << " m, max rotation " << vio.max_r << " rad, max velocity " << vio.max_v
            << " m/s, " << vio.updates << "/" << vio.frames << " frames updated, landmark error "
            << vio.mean_landmark_error << " m, mean NEES (p, θ, v; 9 dof) " << vio.mean_nees << "\n";
  EXPECT_GE(vio.updates, vio.frames - 2);  // all but the first frame(s) of the window
  EXPECT_LT(vio.max_p, 0.01);
  EXPECT_LT(vio.max_r, 0.01);
  EXPECT_LT(vio.max_v, 0.03);
  EXPECT_GT(imu_only.final_p, 4.0 * vio.final_p);
  // Features outlive the 10-frame window (40 frames): re-anchored ones stay on their landmarks.
  EXPECT_LT(vio.mean_landmark_error, 0.05);
  // The covariance handed back is positive definite and not overconfident (NEES of 9 dof
  // averaged over 39 updates: 9 expected; below 2·9 passes, a covariance too small by 4x fails).
  EXPECT_GT(vio.min_eigenvalue, 0.0);
  EXPECT_LT(vio.mean_nees, 18.0);
  EXPECT_GT(vio.mean_nees, 0.5);
  EXPECT_EQ(vio.max_gravity_change, 0.0);  // uncorrelated with what VIKO estimates here
}

// The alternation of Fig. 7 with a position fix between frames (2 mm, standing in for LIKO):
// the fixes enter the window once each, as what the filter learnt beyond the IMU. The track
// follows the fixes (better than VIO alone) and the covariance handed back stays consistent:
// counting the filter's prior again at every frame would shrink it frame after frame and
// drive the NEES far above its 9 dof.
TEST(VikoModule, FilterUpdatesBetweenFramesEnterTheWindowOnce) {
  VikoConfig config;
  const SceneRun vio = runScene(config, 4.0, true, false, 0.6);
  const SceneRun fixed = runScene(config, 4.0, true, false, 0.6, 0.002);
  std::cout << "VIO: position error RMS " << vio.rms_p << " m, max " << vio.max_p << " m, NEES " << vio.mean_nees
            << "; with 2 mm fixes: RMS " << fixed.rms_p << " m, max " << fixed.max_p << " m, NEES "
            << fixed.mean_nees << ", " << fixed.updates << "/" << fixed.frames << " updated\n";
  for (const auto& f : fixed.failures) std::cout << "  not updated: " << f << "\n";
  EXPECT_GE(fixed.updates, fixed.frames - 2);
  EXPECT_LT(fixed.rms_p, 0.8 * vio.rms_p);
  EXPECT_LT(fixed.max_p, 0.01);
  EXPECT_LT(fixed.mean_nees, 18.0);
  EXPECT_GT(fixed.mean_nees, 0.5);
}

// Pixel noise 0.8 px over 1 s: stereo and the short baseline leave the depths ~7 cm off their
// planes. Eq. 15's NDT score only pulls a point inside its cell's basin (a few σ of the cell's
// thickness) and at the paper's w_co = 0.05 the pull is weak against eq. 14 (σ 1.5 px): the
// mechanism is checked at w_co = 1, the paper's weight only for doing no harm. (The window's
// poses are held only by its first frame's prior here, so part of the pull moves poses: ~23 %
// closer to the planes at w_co = 1, not the ~25 %+ of a window pinned to the prior at every
// frame.)
TEST(VikoModule, DepthConsistencyPullsFeatureDepthsOntoTheLidarPlanes) {
  VikoConfig config;
  const SceneRun without = runScene(config, 1.0, true, true, 0.8);
  config.use_depth_consistency = true;
  const SceneRun paper = runScene(config, 1.0, true, true, 0.8);
  config.w_co = 1.0;
  const SceneRun strong = runScene(config, 1.0, true, true, 0.8);
  std::cout << "mean feature distance to its plane: without depth consistency " << without.mean_plane_distance
            << " m, with w_co = 0.05 " << paper.mean_plane_distance << " m, with w_co = 1 "
            << strong.mean_plane_distance << " m\n";
  EXPECT_EQ(strong.updates, without.updates);
  EXPECT_LT(strong.mean_plane_distance, 0.8 * without.mean_plane_distance);
  EXPECT_LE(paper.mean_plane_distance, without.mean_plane_distance);
  EXPECT_LT(strong.max_p, 0.02);
}

TEST(VikoModule, TheSameInputGivesTheSameResult) {
  const SceneRun a = runScene(VikoConfig{}, 1.5, true, false);
  const SceneRun b = runScene(VikoConfig{}, 1.5, true, false);
  EXPECT_EQ(a.last.p, b.last.p);
  EXPECT_EQ(a.last.R, b.last.R);
  EXPECT_EQ(a.last.v, b.last.v);
  EXPECT_EQ(a.updates, b.updates);
}

// After a LiDAR update that constrained the position in every direction (the estimator's
// lidar_constrained) a window with a marginalisation prior stops at function_tolerance_lidar;
// a starting window, or any window without that flag, at function_tolerance.
TEST(VikoModule, AFrameAfterAFullLidarFixStopsAtTheLidarTolerance) {
  VikoConfig config;
  config.function_tolerance = 1e-12;      // every solve to its iteration cap
  config.function_tolerance_lidar = 0.5;  // a solve stops after its first step
  struct Frame {
    double tolerance;
    int iterations;
  };
  auto run = [&](bool lidar_constrained) {
    std::vector<Frame> frames;
    FrameHooks hooks;
    hooks.after = [&](int, const VikoResult& r, const VikoModule&) {
      if (r.updated) frames.push_back({r.health.function_tolerance, r.health.solve_iterations});
    };
    runScene(config, 2.5, true, false, 0.3, 0.0, hooks, initialCovariance(), lidar_constrained);
    return frames;
  };
  const std::vector<Frame> plain = run(false), fixed = run(true);
  ASSERT_GT(plain.size(), 15u);
  ASSERT_EQ(plain.size(), fixed.size());
  for (const Frame& f : plain) EXPECT_EQ(f.tolerance, 1e-12);
  // The window keeps every second frame as a keyframe: its first marginalisation, and so its
  // prior, comes once it is full; until then the tight tolerance holds.
  EXPECT_EQ(fixed.front().tolerance, 1e-12);
  EXPECT_EQ(fixed.back().tolerance, 0.5);
  int loose = 0, fewer = 0;
  for (size_t i = 0; i < fixed.size(); ++i) {
    if (fixed[i].tolerance != 0.5) continue;
    ++loose;
    fewer += fixed[i].iterations < plain[i].iterations;
  }
  EXPECT_GT(loose, static_cast<int>(fixed.size()) / 2);
  EXPECT_GT(fewer, loose / 2);  // the loose tolerance stops the solves sooner
}

// model_error_tolerance_lidar takes model_error_tolerance's place where function_tolerance_lidar
// takes function_tolerance's: here a bound no step misses, so those solves stop after their first
// step and compute no step to discard; the other frames keep Ceres' rule, which ends each solve
// on a discarded step unless it ran to its iteration cap.
TEST(VikoModule, AFrameAfterAFullLidarFixTakesTheLidarModelErrorTolerance) {
  VikoConfig config;
  config.model_error_tolerance_lidar = 1e12;
  struct Frame {
    double tolerance;
    int iterations, linear_solves;
  };
  auto run = [&](bool lidar_constrained) {
    std::vector<Frame> frames;
    FrameHooks hooks;
    hooks.after = [&](int, const VikoResult& r, const VikoModule&) {
      if (r.updated) {
        frames.push_back({r.health.model_error_tolerance, r.health.solve_iterations, r.health.solve_linear_solves});
      }
    };
    runScene(config, 2.5, true, false, 0.3, 0.0, hooks, initialCovariance(), lidar_constrained);
    return frames;
  };
  const std::vector<Frame> plain = run(false), fixed = run(true);
  ASSERT_GT(plain.size(), 15u);
  int discarded = 0;
  for (const Frame& f : plain) {
    EXPECT_EQ(f.tolerance, 0.0);
    discarded += f.linear_solves == f.iterations;
  }
  EXPECT_GT(discarded, static_cast<int>(plain.size()) / 2);
  EXPECT_EQ(fixed.front().tolerance, 0.0);  // no prior yet
  int stopped = 0;
  for (const Frame& f : fixed) {
    if (f.tolerance == 0.0) continue;
    EXPECT_EQ(f.tolerance, 1e12);
    ++stopped;
    // One step per solve (two iterations with Ceres' iteration 0), the polish's included.
    EXPECT_EQ(f.iterations, 2 * f.linear_solves);
  }
  EXPECT_GT(stopped, static_cast<int>(fixed.size()) / 2);
}

// The outlier gate (max_reprojection_error) after the solve: one observation moved 25 px off its
// track is removed with its feature, and the window is solved polish_iterations more iterations.
struct GateRun {
  VikoHealth gated;          ///< health of the frame with the bad observation
  bool feature_kept = true;  ///< the bad feature still in the window after that frame
};

GateRun runWithOneBadObservation(int polish_iterations, int polish_min_outliers = 1) {
  VikoConfig config;
  config.polish_iterations = polish_iterations;
  config.polish_min_outliers = polish_min_outliers;
  const int bad_frame = 8;
  int64_t bad_id = -1;
  GateRun out;
  FrameHooks hooks;
  hooks.before = [&](int frame, const StereoScene& scene, StereoFrameTracks& tracks) {
    if (frame != bad_frame) return;
    // The longest track's left observation, moved along x.
    const auto longest = std::max_element(tracks.track_lengths.begin(), tracks.track_lengths.end());
    const size_t i = static_cast<size_t>(longest - tracks.track_lengths.begin());
    bad_id = tracks.ids[i];
    tracks.left_pixels[i].x() += 25.0;
    tracks.left_normalized[i] = scene.cam.undistort(tracks.left_pixels[i]);
  };
  hooks.after = [&](int frame, const VikoResult& r, const VikoModule& viko) {
    if (frame != bad_frame) return;
    out.gated = r.health;
    out.feature_kept = viko.featurePoint(bad_id).has_value();
  };
  runScene(config, 0.1 * bad_frame, true, false, 0.3, 0.0, hooks);
  return out;
}

TEST(VikoModule, TheOutlierGateRemovesABadObservationAndPolishes) {
  const GateRun none = runWithOneBadObservation(0), two = runWithOneBadObservation(2);
  for (const GateRun* run : {&none, &two}) {
    EXPECT_GE(run->gated.outliers_removed, 1);
    EXPECT_FALSE(run->feature_kept);
  }
  // The same first solve, then the polish's iterations on top (at least one: the removed
  // observation moved the optimum).
  EXPECT_DOUBLE_EQ(none.gated.initial_cost, two.gated.initial_cost);
  EXPECT_GT(two.gated.solve_iterations, none.gated.solve_iterations);
  EXPECT_LE(two.gated.solve_iterations, none.gated.solve_iterations + 2 + 1);  // Ceres counts iteration 0
}

// The polish waits for enough removed features (polish_min_outliers): asked for one more than
// the gate removed here it does not run (the frame as without a polish), asked for as many it does.
TEST(VikoModule, ThePolishWaitsForEnoughOutliers) {
  const GateRun none = runWithOneBadObservation(0);
  const int removed = none.gated.outliers_removed;
  ASSERT_GE(removed, 1);
  const GateRun below = runWithOneBadObservation(2, removed + 1), at = runWithOneBadObservation(2, removed);
  EXPECT_EQ(below.gated.outliers_removed, removed);
  EXPECT_EQ(below.gated.solve_iterations, none.gated.solve_iterations);
  EXPECT_DOUBLE_EQ(below.gated.final_cost, none.gated.final_cost);
  EXPECT_GT(at.gated.solve_iterations, none.gated.solve_iterations);
}

// Camera extrinsics estimated from a prior of 5 mrad and 1 cm. With the stereo pair held rigid
// (estimate_stereo_extrinsic off) the window moves the rig as one: the right camera stays at
// T_b_cl·T_cl_cr of the calibration while the left moves, and the covariance handed back gives
// cam1 as cam0 through the rig. Estimated apart (the default) the pair's relative pose moves.
struct RigRun {
  SceneRun run;
  double max_covariance_gap = 0;  ///< |cov(cam0, cam1) − [C J^T; J C J^T]| / |C|, over updates
};

RigRun runWithCameraExtrinsics(bool estimate_stereo_extrinsic) {
  StateCovariance P0 = initialCovariance();
  for (int b : {StateIndex::kRCam0, StateIndex::kRCam1}) P0.diagonal().segment<3>(b).setConstant(0.005 * 0.005);
  for (int b : {StateIndex::kTCam0, StateIndex::kTCam1}) P0.diagonal().segment<3>(b).setConstant(0.01 * 0.01);
  VikoConfig config;
  config.estimate_stereo_extrinsic = estimate_stereo_extrinsic;
  const StereoScene scene;
  const Pose T_cl_cr = scene.T_b_cl.inverse() * scene.T_b_cr;
  RigRun out;
  FrameHooks hooks;
  hooks.after = [&](int, const VikoResult& r, const VikoModule&) {
    if (!r.updated) return;
    const std::vector<int> idx = windowStateIndices(2);
    const std::vector<int> cam0(idx.end() - 12, idx.end() - 6), cam1(idx.end() - 6, idx.end());
    const Eigen::MatrixXd C = selectBlock(r.covariance, cam0, cam0);
    const Mat6 J = composeJacobianLeft(r.state.T_imu_cam0, T_cl_cr);
    const double gap = std::max((selectBlock(r.covariance, cam0, cam1) - C * J.transpose()).norm(),
                                (selectBlock(r.covariance, cam1, cam1) - J * C * J.transpose()).norm());
    out.max_covariance_gap = std::max(out.max_covariance_gap, gap / C.norm());
  };
  out.run = runScene(config, 3.0, true, false, 0.3, 0.0, hooks, P0);
  return out;
}

TEST(VikoModule, ARigidStereoPairMovesAsOne) {
  const StereoScene scene;
  const Pose calibration = scene.T_b_cl.inverse() * scene.T_b_cr;
  const RigRun rigid = runWithCameraExtrinsics(false), apart = runWithCameraExtrinsics(true);
  auto pairError = [&](const State& x) {
    const Pose T = x.T_imu_cam0.inverse() * x.T_imu_cam1;
    return (T.t - calibration.t).norm() + so3::Log(calibration.R.transpose() * T.R).norm();
  };
  const State& x = rigid.run.last;
  const double moved = (x.T_imu_cam0.t - scene.T_b_cl.t).norm() + so3::Log(scene.T_b_cl.R.transpose() * x.T_imu_cam0.R).norm();
  std::cout << "rigid: cam0 moved " << moved << ", pair error " << pairError(x) << ", covariance gap "
            << rigid.max_covariance_gap << "; apart: pair error " << pairError(apart.run.last) << "\n";
  for (const RigRun* r : {&rigid, &apart}) {
    EXPECT_GE(r->run.updates, r->run.frames - 2);
    EXPECT_LT(r->run.max_p, 0.01);
  }
  EXPECT_GT(moved, 1e-5);
  EXPECT_LT(pairError(x), 1e-9);
  EXPECT_LT(rigid.max_covariance_gap, 1e-9);
  EXPECT_GT(pairError(apart.run.last), 1e-5);
}

TEST(VikoModule, TooFewFeaturesIsNotAnUpdate) {
  StereoScene scene;
  const ImuNoise noise = sceneNoise();
  VikoModule viko(VikoConfig{}, scene.cam, scene.cam, noise);
  std::mt19937 rng(3);
  for (int k = 0; k <= 20; ++k) viko.addImu(scene.imu(k * 0.005, noise, 0.005, rng));
  std::vector<int> lengths;
  StereoFrameTracks tracks = scene.tracks(0.1, rng, &lengths);
  for (auto* v : {&tracks.ids}) v->resize(5);
  tracks.track_lengths.resize(5);
  tracks.left_pixels.resize(5);
  tracks.left_normalized.resize(5);
  tracks.has_right.resize(5);
  tracks.right_pixels.resize(5);
  tracks.right_normalized.resize(5);
  const State prior = scene.trueState(0.1);
  const VikoResult r = viko.processTracks(0.1, tracks, prior, initialCovariance());
  EXPECT_FALSE(r.updated);
  EXPECT_NE(r.failure.find("too few tracked features"), std::string::npos) << r.failure;
  EXPECT_EQ(r.state.p, prior.p);
  EXPECT_EQ(viko.numFrames(), 0);
}

TEST(VikoModule, APriorTheImagesContradictIsKept) {
  StereoScene scene;
  const ImuNoise noise = sceneNoise();
  VikoModule viko(VikoConfig{}, scene.cam, scene.cam, noise);
  std::mt19937 rng(5);
  for (int k = 0; k <= 100; ++k) viko.addImu(scene.imu(k * 0.005, noise, 0.005, rng));
  std::vector<int> lengths;
  StateCovariance P = initialCovariance();
  for (int f = 1; f <= 4; ++f) {
    const double t = 0.1 * f;
    State prior = scene.trueState(t);
    if (f == 4) {
      prior.v += Vec3(0.3, 0.0, 0.0);  // wrong, and claimed to be known to 1 mm/s
      P.diagonal().segment<3>(StateIndex::kV).setConstant(1e-6);
    }
    const VikoResult r = viko.processTracks(t, scene.tracks(t, rng, &lengths), prior, P);
    if (f == 2 || f == 3) EXPECT_TRUE(r.updated) << r.failure;
    if (f == 4) {
      EXPECT_FALSE(r.updated);
      EXPECT_FALSE(r.failure.empty());
      EXPECT_EQ(r.state.v, prior.v);
      std::cout << "rejected: " << r.failure << "\n";
    }
  }
}

}  // namespace
}  // namespace lviq
