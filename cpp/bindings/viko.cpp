// numpy <-> core for the VIKO back end: IMU preintegration between keyframes. Samples are
// given as t (N,), gyro (N, 3), accel (N, 3) or one at a time; vectors come back as (3,),
// rotations (3, 3), covariance and Jacobian (15, 15) in the order δα, δθ, δβ, δba, δbg.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <stdexcept>

#include "bindings.hpp"
#include "image.hpp"
#include "lviq/viko/imu_preintegration.hpp"
#include "lviq/viko/viko_module.hpp"

namespace lviq::bindings {
namespace py = pybind11;

namespace {
using RowsN3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

py::dict healthDict(const VikoHealth& h) {
  py::dict d;
  d["tracked_features"] = h.tracked_features;
  d["stereo_matches"] = h.stereo_matches;
  d["new_features"] = h.new_features;
  d["observations"] = h.observations;
  d["constraining_features"] = h.constraining_features;
  d["window_features"] = h.window_features;
  d["pending_features"] = h.pending_features;
  d["window_frames"] = h.window_frames;
  d["depth_factors"] = h.depth_factors;
  d["ndt_cells"] = h.ndt_cells;
  d["foot_factors"] = h.foot_factors;
  d["outliers_removed"] = h.outliers_removed;
  d["function_tolerance"] = h.function_tolerance;
  d["model_error_tolerance"] = h.model_error_tolerance;
  d["solve_iterations"] = h.solve_iterations;
  d["solve_linear_solves"] = h.solve_linear_solves;
  d["initial_cost"] = h.initial_cost;
  d["final_cost"] = h.final_cost;
  d["prior_chi2"] = h.prior_chi2;
  d["mean_intensity"] = h.mean_intensity;
  d["keyframe"] = h.keyframe;
  d["front_end_ms"] = h.front_end_ms;
  d["depth_ms"] = h.depth_ms;
  d["superpixels_ms"] = h.superpixels_ms;
  d["solve_ms"] = h.solve_ms;
  d["covariance_ms"] = h.covariance_ms;
  d["solve_setup_ms"] = h.solve_setup_ms;
  d["solve_jacobian_ms"] = h.solve_jacobian_ms;
  d["solve_linear_ms"] = h.solve_linear_ms;
  d["slide_ms"] = h.slide_ms;
  return d;
}

py::dict resultDict(const VikoResult& r) {
  py::dict d;
  d["t"] = r.t;
  d["updated"] = r.updated;
  d["failure"] = r.failure;
  d["state"] = r.state;
  d["covariance"] = r.covariance;
  d["health"] = healthDict(r.health);
  return d;
}

void bindVikoModule(py::module_& m) {
  py::class_<VikoConfig>(m, "VikoConfig", "VIKO module settings (cpp/lviq/viko/viko_module.hpp)")
      .def(py::init<>())
      .def_readwrite("window_size", &VikoConfig::window_size)
      .def_readwrite("use_legs", &VikoConfig::use_legs)
      .def_readwrite("use_depth_consistency", &VikoConfig::use_depth_consistency)
      .def_readwrite("w_co", &VikoConfig::w_co)
      .def_readwrite("estimate_extrinsics", &VikoConfig::estimate_extrinsics)
      .def_readwrite("estimate_stereo_extrinsic", &VikoConfig::estimate_stereo_extrinsic)
      .def_readwrite("pixel_sigma", &VikoConfig::pixel_sigma)
      .def_readwrite("huber_px", &VikoConfig::huber_px)
      .def_readwrite("max_reprojection_error", &VikoConfig::max_reprojection_error)
      .def_readwrite("max_iterations", &VikoConfig::max_iterations)
      .def_readwrite("polish_iterations", &VikoConfig::polish_iterations)
      .def_readwrite("polish_min_outliers", &VikoConfig::polish_min_outliers)
      .def_readwrite("max_solver_time", &VikoConfig::max_solver_time)
      .def_readwrite("min_features", &VikoConfig::min_features)
      .def_readwrite("min_feature_observations", &VikoConfig::min_feature_observations)
      .def_readwrite("function_tolerance", &VikoConfig::function_tolerance)
      .def_readwrite("function_tolerance_lidar", &VikoConfig::function_tolerance_lidar)
      .def_readwrite("gradient_tolerance", &VikoConfig::gradient_tolerance)
      .def_readwrite("model_error_tolerance", &VikoConfig::model_error_tolerance)
      .def_readwrite("model_error_tolerance_lidar", &VikoConfig::model_error_tolerance_lidar)
      .def_readwrite("min_constraining", &VikoConfig::min_constraining)
      .def_readwrite("dark_mean_intensity", &VikoConfig::dark_mean_intensity)
      .def_readwrite("min_mean_intensity", &VikoConfig::min_mean_intensity)
      .def_readwrite("max_prior_chi2", &VikoConfig::max_prior_chi2)
      .def_readwrite("max_imu_gap", &VikoConfig::max_imu_gap)
      .def_readwrite("prior_variance_floor", &VikoConfig::prior_variance_floor)
      .def_readwrite("lidar_scans", &VikoConfig::lidar_scans)
      .def_readwrite("tracker", &VikoConfig::tracker)
      .def_readwrite("superpixels", &VikoConfig::superpixels);

  py::class_<VikoModule>(m, "VikoModule",
                         "The VIKO sliding window per stereo frame, started from the filter's prior (paper Fig. 7).\n"
                         "process_frame returns a dict: updated, failure, t, state (State), covariance (35, 35), health.")
      .def(py::init<const VikoConfig&, const PinholeRadtanCamera&, const PinholeRadtanCamera&, const ImuNoise&,
                    const RobotModel*>(),
           py::arg("config"), py::arg("cam0"), py::arg("cam1"), py::arg("noise"), py::arg("robot") = nullptr,
           py::keep_alive<1, 6>(),
           "Cameras are lviq._core.vision.Camera; their extrinsics come with the prior State. robot\n"
           "(lviq._core.legs.RobotModel) is needed for use_legs.")
      .def(
          "add_joints", [](VikoModule& v, double t, const Eigen::VectorXd& q, const Eigen::VectorXd& dq) { v.addJoints(t, q, dq); },
          py::arg("t"), py::arg("q"), py::arg("dq"), "Joint angles and rates in the robot model's joint order.")
      .def(
          "add_imu", [](VikoModule& v, double t, const Vec3& gyro, const Vec3& accel) { v.addImu({t, gyro, accel}); },
          py::arg("t"), py::arg("gyro"), py::arg("accel"))
      .def(
          "add_imu_batch",
          [](VikoModule& v, const Eigen::VectorXd& t, const RowsN3& gyro, const RowsN3& accel) {
            if (gyro.rows() != t.size() || accel.rows() != t.size()) {
              throw std::invalid_argument("gyro and accel must have shape (N, 3) with N = len(t)");
            }
            for (Eigen::Index i = 0; i < t.size(); ++i) v.addImu({t[i], gyro.row(i).transpose(), accel.row(i).transpose()});
          },
          py::arg("t"), py::arg("gyro"), py::arg("accel"), "Samples in time order; non-finite or older ones are dropped.")
      .def(
          "add_lidar_points_world",
          [](VikoModule& v, double t, const RowsN3& points) {
            std::vector<Vec3> pts(static_cast<size_t>(points.rows()));
            for (Eigen::Index i = 0; i < points.rows(); ++i) pts[static_cast<size_t>(i)] = points.row(i).transpose();
            v.addLidarPointsWorld(t, pts);
          },
          py::arg("t"), py::arg("points"), "A registered scan (N, 3) in the world frame, for depth consistency.")
      .def(
          "process_frame",
          [](VikoModule& v, double t, const py::object& left, const py::object& right, const State& prior,
             const StateCovariance& P) {
            Mono8Buffer keep_l, keep_r;
            const cv::Mat l = mono8(left, "left", &keep_l), r = mono8(right, "right", &keep_r);
            if (l.empty()) throw py::value_error("left: an image is required");
            VikoResult result;
            {
              py::gil_scoped_release release;
              result = v.processFrame(t, l, r, prior, P);
            }
            return resultDict(result);
          },
          py::arg("t"), py::arg("left"), py::arg("right"), py::arg("prior"), py::arg("covariance"),
          "Tracks the (H, W) uint8 stereo pair and runs the window from the filter's prior at t.")
      .def("reset", &VikoModule::reset)
      .def_property_readonly("num_frames", &VikoModule::numFrames);
}
}  // namespace

void bindViko(py::module_& parent) {
  py::module_ m = parent.def_submodule("viko", "VIKO sliding-window back end (paper eq. 6)");
  using Pre = ImuPreintegration;
  using Rows3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

  py::class_<Pre>(m, "ImuPreintegration",
                  "IMU preintegration from keyframe i (Forster et al. 2017, midpoint rule). Noise densities are\n"
                  "continuous-time (lviq._core.imu.ImuNoise).")
      .def(py::init([](double t, const Vec3& gyro, const Vec3& accel, const Vec3& ba, const Vec3& bg,
                       const ImuNoise& noise) { return Pre({t, gyro, accel}, ba, bg, noise); }),
           py::arg("t"), py::arg("gyro"), py::arg("accel"), py::arg("ba"), py::arg("bg"), py::arg("noise"),
           "Starts at the sample of keyframe i with the bias estimate (ba, bg) there.")
      .def(
          "integrate", [](Pre& p, double t, const Vec3& gyro, const Vec3& accel) { p.integrate({t, gyro, accel}); },
          py::arg("t"), py::arg("gyro"), py::arg("accel"), "Adds one later sample (ValueError otherwise).")
      .def(
          "integrate_batch",
          [](Pre& p, const Eigen::VectorXd& t, const Rows3& gyro, const Rows3& accel) {
            if (gyro.rows() != t.size() || accel.rows() != t.size()) {
              throw std::invalid_argument("gyro and accel must have shape (N, 3) with N = len(t)");
            }
            for (Eigen::Index i = 0; i < t.size(); ++i) p.integrate({t[i], gyro.row(i).transpose(), accel.row(i).transpose()});
          },
          py::arg("t"), py::arg("gyro"), py::arg("accel"),
          "Adds samples in order; stops with ValueError at the first bad one (those before it are kept).")
      .def("append", &Pre::append, py::arg("next"), "Continues with a preintegration starting where this one ends.")
      .def("repropagate", &Pre::repropagate, py::arg("ba"), py::arg("bg"))
      .def("update_bias", &Pre::updateBias, py::arg("ba"), py::arg("bg"), py::arg("threshold"),
           "Repropagates if the bias moved more than threshold (max-norm); whether it did.")
      .def(
          "corrected",
          [](const Pre& p, const Vec3& ba, const Vec3& bg) {
            const Pre::Delta d = p.corrected(ba, bg);
            py::dict out;
            out["alpha"] = d.alpha;
            out["beta"] = d.beta;
            out["gamma"] = d.gamma;
            return out;
          },
          py::arg("ba"), py::arg("bg"), "Δα, Δβ, Δγ corrected to first order for the bias (ba, bg).")
      .def(
          "predict",
          [](const Pre& pre, const Vec3& p, const Mat3& R, const Vec3& v, const Vec3& g) {
            Vec3 pj, vj;
            Mat3 Rj;
            pre.predict(p, R, v, g, &pj, &Rj, &vj);
            return py::make_tuple(pj, Rj, vj);
          },
          py::arg("p"), py::arg("R"), py::arg("v"), py::arg("gravity"),
          "(p_j, R_j, v_j) from the state at i; gravity in the world, pointing down.")
      .def_property_readonly("delta_p", [](const Pre& p) { return Vec3(p.deltaP()); })
      .def_property_readonly("delta_v", [](const Pre& p) { return Vec3(p.deltaV()); })
      .def_property_readonly("delta_R", [](const Pre& p) { return Mat3(p.deltaR()); })
      .def_property_readonly("sum_dt", &Pre::sumDt)
      .def_property_readonly("start_time", &Pre::startTime)
      .def_property_readonly("end_time", &Pre::endTime)
      .def_property_readonly("num_samples", &Pre::numSamples)
      .def_property_readonly("bias_acc", [](const Pre& p) { return Vec3(p.biasAcc()); })
      .def_property_readonly("bias_gyr", [](const Pre& p) { return Vec3(p.biasGyr()); })
      .def_property_readonly("covariance", [](const Pre& p) { return Pre::Mat15(p.covariance()); })
      .def_property_readonly("jacobian", [](const Pre& p) { return Pre::Mat15(p.jacobian()); });
  m.attr("P") = Pre::kP;
  m.attr("R") = Pre::kR;
  m.attr("V") = Pre::kV;
  m.attr("BA") = Pre::kBa;
  m.attr("BG") = Pre::kBg;
  bindVikoModule(m);
}
}  // namespace lviq::bindings
