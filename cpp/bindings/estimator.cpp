// The Estimator for Python (the interface lviq's pipeline codes against): a flat config with
// plain attributes, measurements in as numpy arrays, estimates out with a health dict.
// add_scan, add_stereo and finish release the GIL. One Estimator is not thread-safe: call it
// from one thread (another thread may read the next messages meanwhile).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <functional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "image.hpp"
#include "lviq/estimator/estimator.hpp"
#include "lviq/vision/feature_tracker.hpp"

namespace lviq::bindings {
namespace py = pybind11;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Config = EstimatorConfig;

namespace {

/// The attributes of EstimatorConfig, in to_dict order.
std::vector<std::string>& configFields() {
  static std::vector<std::string> names;
  return names;
}

template <typename T>
void field(py::class_<Config>& cls, const char* name, std::function<T&(Config&)> ref, const char* doc) {
  cls.def_property(
      name, [ref](Config& c) { return ref(c); }, [ref](Config& c, T v) { ref(c) = v; }, doc);
  configFields().push_back(name);
}

Pose poseFromMatrix(const Mat4& T, const char* name) {
  const Mat3 R = T.topLeftCorner<3, 3>();
  if (!T.allFinite() || (R.transpose() * R - Mat3::Identity()).norm() > 1e-6 || R.determinant() <= 0.0 ||
      (T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) {
    throw std::invalid_argument(std::string(name) + " must be a 4x4 rigid transform (rotation block orthonormal)");
  }
  return {R, T.topRightCorner<3, 1>()};
}

void poseField(py::class_<Config>& cls, const char* name, Pose Config::*member) {
  cls.def_property(
      name, [member](const Config& c) { return (c.*member).matrix(); },
      [member, name](Config& c, const Mat4& T) { c.*member = poseFromMatrix(T, name); },
      "4x4 T_imu_sensor: maps sensor-frame points into the IMU frame");
  configFields().push_back(name);
}

void bindConfig(py::module_& m) {
  py::class_<Config> cls(m, "EstimatorConfig", "Everything the Estimator is configured with (plain attributes)");
  cls.def(py::init<>());
  cls.def_property(
      "mode", [](const Config& c) { return std::string(toString(c.mode)); },
      [](Config& c, const std::string& s) { c.mode = parseEstimatorMode(s); },
      "lio, liko, vio, viko, legs, full, full_no_legs or full_no_depth");
  configFields().push_back("mode");
  using D = std::function<double&(Config&)>;
  using N = std::function<int&(Config&)>;
  using B = std::function<bool&(Config&)>;
  field<double>(cls, "imu_accel_noise_density", D([](Config& c) -> double& { return c.imu_noise.accel_noise_density; }), "m/s²/√Hz");
  field<double>(cls, "imu_gyro_noise_density", D([](Config& c) -> double& { return c.imu_noise.gyro_noise_density; }), "rad/s/√Hz");
  field<double>(cls, "imu_accel_random_walk", D([](Config& c) -> double& { return c.imu_noise.accel_random_walk; }), "m/s³/√Hz");
  field<double>(cls, "imu_gyro_random_walk", D([](Config& c) -> double& { return c.imu_noise.gyro_random_walk; }), "rad/s²/√Hz");
  field<double>(cls, "imu_noise_inflation", D([](Config& c) -> double& { return c.imu_noise_inflation; }),
                "the filter's white-noise densities are the sensor's times this (touchdown vibration)");
  field<double>(cls, "gravity", D([](Config& c) -> double& { return c.static_init.gravity; }), "nominal |g| [m/s²]");
  field<double>(cls, "imu_max_dt", D([](Config& c) -> double& { return c.propagator.max_dt; }), "longer IMU gaps are time jumps [s]");
  field<double>(cls, "static_init_window", D([](Config& c) -> double& { return c.static_init.window; }), "still interval to confirm [s]");
  field<double>(cls, "static_init_max_accel_std", D([](Config& c) -> double& { return c.static_init.max_accel_std; }), "m/s²");
  field<double>(cls, "static_init_max_gyro_std", D([](Config& c) -> double& { return c.static_init.max_gyro_std; }), "rad/s");
  field<double>(cls, "lidar_blind", D([](Config& c) -> double& { return c.lidar.blind; }), "drop returns closer than this [m]");
  field<double>(cls, "lidar_max_range", D([](Config& c) -> double& { return c.lidar.max_range; }), "m");
  field<double>(cls, "lidar_voxel_size", D([](Config& c) -> double& { return c.lidar.voxel_size; }), "scan downsampling cell [m]");
  field<int>(cls, "lidar_point_stride", N([](Config& c) -> int& { return c.lidar.point_stride; }), "keep every n-th raw point");
  field<double>(cls, "lidar_range_sigma", D([](Config& c) -> double& { return c.map.noise.range_sigma; }), "m");
  field<double>(cls, "lidar_bearing_sigma", D([](Config& c) -> double& { return c.map.noise.bearing_sigma; }), "rad");
  field<double>(cls, "map_voxel_size", D([](Config& c) -> double& { return c.map.voxel_size; }), "root voxel side [m]");
  field<int>(cls, "map_max_layer", N([](Config& c) -> int& { return c.map.max_layer; }), "octree depth below the root");
  field<double>(cls, "map_radius", D([](Config& c) -> double& { return c.map_radius; }), "evict voxels farther than this [m]");
  field<int>(cls, "map_num_threads", N([](Config& c) -> int& { return c.map.num_threads; }), "insertion/matching workers (results do not depend on it)");
  field<double>(cls, "map_eviction_slack", D([](Config& c) -> double& { return c.map.eviction_slack; }), "eviction sweeps once a voxel may be beyond radius*(1 + this)");
  field<int>(cls, "liko_max_iterations", N([](Config& c) -> int& { return c.liko.max_iterations; }), "iterations of the update");
  field<double>(cls, "liko_convergence_eps", D([](Config& c) -> double& { return c.liko.convergence_eps; }), "");
  field<int>(cls, "liko_min_matches", N([](Config& c) -> int& { return c.liko.min_matches; }), "");
  field<double>(cls, "liko_degeneracy_ratio", D([](Config& c) -> double& { return c.liko.degeneracy_ratio; }), "see docs/liko.md");
  field<int>(cls, "liko_max_points", N([](Config& c) -> int& { return c.liko.max_points; }), "points the update matches at most (0: all)");
  field<bool>(cls, "liko_estimate_extrinsic", B([](Config& c) -> bool& { return c.liko.estimate_extrinsic; }), "update T_imu_lidar");
  field<double>(cls, "legs_window", D([](Config& c) -> double& { return c.liko.legs.window; }), "joint data per leg residual [s]");
  field<double>(cls, "legs_stance_velocity_sigma", D([](Config& c) -> double& { return c.liko.legs.stance_velocity_sigma; }), "m/s");
  field<double>(cls, "legs_gate_chi2", D([](Config& c) -> double& { return c.liko.legs.gate_chi2; }), "");
  field<double>(cls, "legs_cauchy_scale", D([](Config& c) -> double& { return c.liko.legs.cauchy_scale; }), "");
  field<double>(cls, "legs_update_period", D([](Config& c) -> double& { return c.legs_update_period; }), "mode legs [s]");
  field<double>(cls, "joint_position_noise", D([](Config& c) -> double& { return c.liko.legs.noise.joint_angle; }), "rad");
  field<double>(cls, "joint_velocity_noise", D([](Config& c) -> double& { return c.liko.legs.noise.joint_rate; }), "rad/s");
  field<double>(cls, "max_latency", D([](Config& c) -> double& { return c.max_latency; }), "buffering of out-of-order data [s]");
  field<int>(cls, "viko_window_size", N([](Config& c) -> int& { return c.viko.window_size; }), "frames in the sliding window");
  field<int>(cls, "viko_max_iterations", N([](Config& c) -> int& { return c.viko.max_iterations; }), "solver iterations per frame");
  field<int>(cls, "viko_polish_iterations", N([](Config& c) -> int& { return c.viko.polish_iterations; }),
             "solver iterations after the outlier gate (0: none)");
  field<int>(cls, "viko_polish_min_outliers", N([](Config& c) -> int& { return c.viko.polish_min_outliers; }),
             "features the outlier gate must remove for the polish to run");
  field<double>(cls, "viko_function_tolerance", D([](Config& c) -> double& { return c.viko.function_tolerance; }),
                "a solve stops when an iteration lowers the cost by less than this fraction");
  field<double>(cls, "viko_function_tolerance_lidar",
                D([](Config& c) -> double& { return c.viko.function_tolerance_lidar; }),
                "the same after a LiDAR update that constrained the position in every direction");
  field<double>(cls, "viko_gradient_tolerance", D([](Config& c) -> double& { return c.viko.gradient_tolerance; }),
                "a solve stops before a step when the step along the gradient (max-norm) is below this");
  field<double>(cls, "viko_model_error_tolerance",
                D([](Config& c) -> double& { return c.viko.model_error_tolerance; }),
                "a solve stops after a step its model predicted to within this x the function tolerance x the cost "
                "(0: off)");
  field<double>(cls, "viko_model_error_tolerance_lidar",
                D([](Config& c) -> double& { return c.viko.model_error_tolerance_lidar; }),
                "the same after a LiDAR update that constrained the position in every direction");
  field<int>(cls, "viko_min_feature_observations", N([](Config& c) -> int& { return c.viko.min_feature_observations; }),
             "window frames that must have seen a feature before it enters the solve");
  field<double>(cls, "viko_w_co", D([](Config& c) -> double& { return c.viko.w_co; }), "depth-consistency weight (eq. 6)");
  field<bool>(cls, "viko_estimate_extrinsics", B([](Config& c) -> bool& { return c.viko.estimate_extrinsics; }), "estimate T_imu_cam0/1 in the window");
  field<bool>(cls, "viko_estimate_stereo_extrinsic", B([](Config& c) -> bool& { return c.viko.estimate_stereo_extrinsic; }), "with viko_estimate_extrinsics: the right camera's pose in the left's estimated too (false: the rig moves as one)");
  field<double>(cls, "viko_pixel_sigma", D([](Config& c) -> double& { return c.viko.pixel_sigma; }), "px");
  field<double>(cls, "viko_huber_px", D([](Config& c) -> double& { return c.viko.huber_px; }), "px, Huber threshold");
  field<int>(cls, "viko_min_features", N([](Config& c) -> int& { return c.viko.min_features; }), "fewer tracked features: frame not used");
  field<double>(cls, "viko_min_mean_intensity", D([](Config& c) -> double& { return c.viko.min_mean_intensity; }),
                "left images of a lower mean grey level are not tracked (0: every frame)");
  field<int>(cls, "viko_max_features", N([](Config& c) -> int& { return c.viko.tracker.max_features; }), "features tracked per frame");
  field<int>(cls, "viko_klt_window", N([](Config& c) -> int& { return c.viko.tracker.window_size; }), "KLT window (px)");
  field<int>(cls, "viko_klt_levels", N([](Config& c) -> int& { return c.viko.tracker.pyramid_max_level; }),
             "KLT pyramid levels above the image");
  field<int>(cls, "viko_klt_max_iterations", N([](Config& c) -> int& { return c.viko.tracker.klt_max_iterations; }),
             "KLT iterations per pyramid level at most");
  field<double>(cls, "viko_klt_epsilon", D([](Config& c) -> double& { return c.viko.tracker.klt_epsilon; }),
                "KLT stops at a level once its step is below this (px)");
  field<int>(cls, "viko_lidar_scans", N([](Config& c) -> int& { return c.viko.lidar_scans; }), "recent scans for depth consistency");
  field<bool>(cls, "viko_foot_factors", B([](Config& c) -> bool& { return c.viko_foot_factors; }), "foot factors in the VIKO window (see estimator_config.hpp)");
  field<bool>(cls, "front_end_opencv_threads", B([](Config& c) -> bool& { return c.front_end_opencv_threads; }),
              "OpenCV's parallel loops in the front end on its worker threads (see estimator_config.hpp)");
  field<double>(cls, "viko_max_prior_chi2", D([](Config& c) -> double& { return c.viko.max_prior_chi2; }), "gate on the solution vs the filter prior");
  poseField(cls, "T_imu_lidar", &Config::T_imu_lidar);
  poseField(cls, "T_imu_cam0", &Config::T_imu_cam0);
  poseField(cls, "T_imu_cam1", &Config::T_imu_cam1);
  cls.def("validate", &Config::validate, "Raises ValueError naming the bad field");
  cls.def(
      "to_dict",
      [](py::object self) {
        py::dict d;
        for (const std::string& name : configFields()) {
          py::object v = self.attr(name.c_str());
          d[name.c_str()] = py::isinstance<py::array>(v) ? v.attr("tolist")() : v;
        }
        return d;
      },
      "Plain values (transforms as nested lists), for dumping with a result");
  cls.def_static(
      "from_dict",
      [](const py::dict& d) {
        const std::set<std::string> known(configFields().begin(), configFields().end());
        std::string unknown;
        for (const auto& item : d) {
          const std::string key = py::str(item.first);
          if (!known.count(key)) unknown += (unknown.empty() ? "" : ", ") + key;
        }
        if (!unknown.empty()) throw py::value_error("unknown EstimatorConfig keys: " + unknown);
        py::object c = py::cast(Config{});
        for (const auto& item : d) py::setattr(c, item.first, item.second);
        return c.cast<Config>();
      },
      py::arg("d"), "Defaults overridden by d; unknown keys raise ValueError naming them");
  cls.def("__repr__", [](py::object self) { return "EstimatorConfig(" + py::str(self.attr("to_dict")()).cast<std::string>() + ")"; });
}

py::array_t<double> rows(const std::vector<Vec3>& v) {
  py::array_t<double> out({static_cast<py::ssize_t>(v.size()), py::ssize_t{3}});
  auto w = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < v.size(); ++i) {
    for (int k = 0; k < 3; ++k) w(i, k) = v[i](k);
  }
  return out;
}

Eigen::Vector4d quaternionXyzw(const Mat3& R) {
  const Quat q = so3::toQuaternion(R);
  return {q.x(), q.y(), q.z(), q.w()};
}

PointCloud toCloud(double stamp, const Array& points, const std::optional<Array>& times,
                   const std::optional<py::array_t<float, py::array::c_style | py::array::forcecast>>& intensity) {
  if (points.ndim() != 2 || points.shape(1) != 3) throw std::invalid_argument("points must have shape (N, 3)");
  const py::ssize_t n = points.shape(0);
  PointCloud c;
  c.stamp = stamp;
  c.points.resize(n);
  auto p = points.unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i) c.points[i] = Vec3(p(i, 0), p(i, 1), p(i, 2));
  if (times) {
    if (times->ndim() != 1 || times->shape(0) != n) throw std::invalid_argument("times must have shape (N,)");
    c.time.assign(times->data(), times->data() + n);
  }
  if (intensity) {
    if (intensity->ndim() != 1 || intensity->shape(0) != n) throw std::invalid_argument("intensity must have shape (N,)");
    c.intensity.assign(intensity->data(), intensity->data() + n);
  }
  return c;
}

std::optional<RobotModel> toRobot(const py::object& robot) {
  if (robot.is_none()) return std::nullopt;
  if (py::isinstance<RobotModel>(robot)) return robot.cast<RobotModel>();
  if (py::hasattr(robot, "_model") && py::isinstance<RobotModel>(robot.attr("_model"))) {
    return robot.attr("_model").cast<RobotModel>();  // lviq.kinematics.RobotModel
  }
  throw py::type_error("robot must be a RobotModel (lviq.kinematics or lviq._core.legs) or None");
}

/// (left, right) Cameras, or an object with .left and .right (lviq.vision.StereoRig), or None.
std::optional<StereoCameras> toCameras(const py::object& cameras) {
  if (cameras.is_none()) return std::nullopt;
  py::object left, right;
  if (py::isinstance<py::tuple>(cameras) && py::len(cameras) == 2) {
    left = cameras[py::int_(0)];
    right = cameras[py::int_(1)];
  } else if (py::hasattr(cameras, "left") && py::hasattr(cameras, "right")) {
    left = cameras.attr("left");
    right = cameras.attr("right");
  }
  if (!left || !right || !py::isinstance<PinholeRadtanCamera>(left) || !py::isinstance<PinholeRadtanCamera>(right)) {
    throw py::type_error("cameras must be (left, right) lviq.vision.Camera, a StereoRig with both, or None");
  }
  return StereoCameras{left.cast<PinholeRadtanCamera>(), right.cast<PinholeRadtanCamera>()};
}

}  // namespace

void bindEstimator(py::module_& m) {
  bindConfig(m);

  py::class_<Estimate>(m, "Estimate", "A pose estimate: T_world_imu at t, the module that made it, its health")
      .def_readonly("t", &Estimate::t)
      .def_property_readonly("position", [](const Estimate& e) { return Vec3(e.T_world_imu.t); })
      .def_property_readonly("quaternion_xyzw", [](const Estimate& e) { return quaternionXyzw(e.T_world_imu.R); })
      .def_property_readonly("rotation", [](const Estimate& e) { return Mat3(e.T_world_imu.R); })
      .def_readonly("velocity", &Estimate::velocity)
      .def_readonly("module", &Estimate::module)
      .def_readonly("health", &Estimate::health)
      .def("__repr__", [](const Estimate& e) {
        return "Estimate(t=" + std::to_string(e.t) + ", module='" + e.module + "')";
      });

  py::class_<Estimator>(m, "Estimator", "LiDAR-inertial-kinematic odometry (see cpp/lviq/estimator/estimator.hpp)")
      .def(py::init([](const Config& config, const py::object& robot, const py::object& cameras) {
             return std::make_unique<Estimator>(config, toRobot(robot), toCameras(cameras));
           }),
           py::arg("config"), py::arg("robot") = py::none(), py::arg("cameras") = py::none())
      .def(
          "add_imu",
          [](Estimator& e, double t, const Vec3& gyro, const Vec3& accel) {
            // Any call may run the estimator up to its watermark (a VIKO frame, a LIKO scan):
            // the reader's thread goes on meanwhile.
            py::gil_scoped_release release;
            e.addImu(ImuSample{t, gyro, accel});
          },
          py::arg("t"), py::arg("gyro"), py::arg("accel"))
      .def(
          "add_joints",
          [](Estimator& e, double t, const Eigen::VectorXd& q, const Eigen::VectorXd& dq) {
            py::gil_scoped_release release;
            e.addJoints(t, q, dq);
          },
          py::arg("t"), py::arg("q"), py::arg("dq"))
      .def(
          "add_scan",
          [](Estimator& e, double stamp, const Array& points, const std::optional<Array>& times,
             const std::optional<py::array_t<float, py::array::c_style | py::array::forcecast>>& intensity) {
            PointCloud cloud = toCloud(stamp, points, times, intensity);
            py::gil_scoped_release release;
            e.addScan(std::move(cloud));
          },
          py::arg("stamp"), py::arg("points"), py::arg("times") = py::none(), py::arg("intensity") = py::none(),
          "points (N, 3) in the LiDAR frame, times (N,) seconds since stamp")
      .def(
          "add_stereo",
          [](Estimator& e, double t, const py::object& left, const py::object& right) {
            Mono8Buffer keep_l, keep_r;  // addStereo copies the images it queues
            const cv::Mat l = mono8(left, "left", &keep_l), r = mono8(right, "right", &keep_r);
            py::gil_scoped_release release;
            e.addStereo(t, l, r);
          },
          py::arg("t"), py::arg("left"), py::arg("right"))
      .def("take_estimates", &Estimator::takeEstimates)
      .def("finish", &Estimator::finish, py::call_guard<py::gil_scoped_release>())
      .def("timings", &Estimator::timings, "milliseconds per call, per module")
      .def("counters", [](const Estimator& e) {
        const EstimatorCounters& c = e.counters();
        py::dict d;
        d["imu"] = c.imu; d["joints"] = c.joints; d["scans"] = c.scans; d["stereo"] = c.stereo;
        d["imu_rejected"] = c.imu_rejected; d["joints_rejected"] = c.joints_rejected; d["late"] = c.late;
        d["scans_before_init"] = c.scans_before_init; d["scans_without_imu"] = c.scans_without_imu;
        d["stereo_ignored"] = c.stereo_ignored; d["stereo_before_init"] = c.stereo_before_init;
        d["stereo_without_imu"] = c.stereo_without_imu; d["viko_updates"] = c.viko_updates;
        d["viko_failures"] = c.viko_failures; d["dropped"] = c.dropped();
        return d;
      })
      .def_property_readonly("initialized", &Estimator::initialized)
      .def("state", [](const Estimator& e) {
        const State& x = e.state();
        py::dict d;
        d["t"] = e.time();
        d["position"] = Vec3(x.p);
        d["quaternion_xyzw"] = quaternionXyzw(x.R);
        d["velocity"] = Vec3(x.v);
        d["gyro_bias"] = Vec3(x.bg);
        d["accel_bias"] = Vec3(x.ba);
        d["gravity"] = Vec3(x.g);
        d["T_imu_lidar"] = x.T_imu_lidar.matrix();
        d["T_imu_cam0"] = x.T_imu_cam0.matrix();
        d["T_imu_cam1"] = x.T_imu_cam1.matrix();
        d["covariance"] = Eigen::MatrixXd(e.covariance());
        return d;
      })
      .def("map_points", [](const Estimator& e) { return rows(e.mapPoints()); }, "(M, 3) centres of the map's planes")
      .def("last_scan_world", [](const Estimator& e) { return rows(e.lastScanWorld()); },
           "(K, 3) the last deskewed, downsampled scan in the world frame")
      .def_property_readonly("config", &Estimator::config)
      .def("last_tracks", [](const Estimator& e) {
        const StereoFrameTracks& f = e.lastTracks();
        py::dict d;
        d["t"] = f.timestamp;
        d["ids"] = py::array_t<std::int64_t>(static_cast<py::ssize_t>(f.ids.size()), f.ids.data());
        d["track_lengths"] = py::array_t<int>(static_cast<py::ssize_t>(f.track_lengths.size()), f.track_lengths.data());
        py::array_t<double> px({static_cast<py::ssize_t>(f.size()), py::ssize_t{2}});
        auto w = px.mutable_unchecked<2>();
        for (std::size_t i = 0; i < f.size(); ++i) {
          w(i, 0) = f.left_pixels[i].x();
          w(i, 1) = f.left_pixels[i].y();
        }
        d["left_pixels"] = px;
        return d;
      }, "features of the last stereo frame: t, ids, track_lengths, left_pixels (N, 2)");
}

}  // namespace lviq::bindings
