// numpy <-> core for the LiDAR front end and the voxel map. Arrays of points are (N, 3),
// covariances (N, 3, 3), transforms 4x4 homogeneous matrices T_a_b.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <optional>
#include <stdexcept>
#include <string>

#include "bindings.hpp"
#include "lviq/lidar/preprocessor.hpp"
#include "lviq/voxelmap/point_to_plane.hpp"
#include "lviq/voxelmap/voxel_map.hpp"

namespace lviq::bindings {
namespace py = pybind11;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

namespace {

std::vector<Vec3> toPoints(const Array& a, const char* name) {
  if (a.ndim() != 2 || a.shape(1) != 3) throw std::invalid_argument(std::string(name) + " must have shape (N, 3)");
  std::vector<Vec3> out(a.shape(0));
  auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) out[i] = Vec3(r(i, 0), r(i, 1), r(i, 2));
  return out;
}

std::vector<Mat3> toCovs(const Array& a, std::size_t n, const char* name) {
  if (a.ndim() != 3 || a.shape(1) != 3 || a.shape(2) != 3 || static_cast<std::size_t>(a.shape(0)) != n) {
    throw std::invalid_argument(std::string(name) + " must have shape (N, 3, 3) with N = " + std::to_string(n));
  }
  std::vector<Mat3> out(n);
  auto r = a.unchecked<3>();
  for (std::size_t i = 0; i < n; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) out[i](j, k) = r(i, j, k);
    }
  }
  return out;
}

std::vector<double> toVector(const Array& a, std::size_t n, const char* name) {
  if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != n) {
    throw std::invalid_argument(std::string(name) + " must have shape (N,) with N = " + std::to_string(n));
  }
  return std::vector<double>(a.data(), a.data() + n);
}

py::array_t<double> fromPoints(const std::vector<Vec3>& pts) {
  py::array_t<double> out({static_cast<py::ssize_t>(pts.size()), py::ssize_t{3}});
  auto w = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    for (int k = 0; k < 3; ++k) w(i, k) = pts[i](k);
  }
  return out;
}

py::array_t<double> fromCovs(const std::vector<Mat3>& covs) {
  py::array_t<double> out({static_cast<py::ssize_t>(covs.size()), py::ssize_t{3}, py::ssize_t{3}});
  auto w = out.mutable_unchecked<3>();
  for (std::size_t i = 0; i < covs.size(); ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) w(i, j, k) = covs[i](j, k);
    }
  }
  return out;
}

Pose toPose(const Eigen::Matrix4d& T) { return Pose::fromMatrix(T); }

DeskewFrame toFrame(const std::string& frame) {
  if (frame == "imu") return DeskewFrame::kImu;
  if (frame == "lidar") return DeskewFrame::kLidar;
  throw std::invalid_argument("frame must be 'imu' or 'lidar', got '" + frame + "'");
}

PointCloud toCloud(const Array& points, const std::optional<Array>& times, const std::optional<Array>& intensity,
                   double stamp) {
  PointCloud c;
  c.stamp = stamp;
  c.points = toPoints(points, "points");
  if (times) c.time = toVector(*times, c.size(), "times");
  if (intensity) {
    const std::vector<double> v = toVector(*intensity, c.size(), "intensity");
    c.intensity.assign(v.begin(), v.end());
  }
  return c;
}

py::dict fromCloud(const PointCloud& c) {
  py::dict d;
  d["points"] = fromPoints(c.points);
  d["times"] = py::array_t<double>(static_cast<py::ssize_t>(c.time.size()), c.time.data());
  d["intensity"] = py::array_t<float>(static_cast<py::ssize_t>(c.intensity.size()), c.intensity.data());
  d["stamp"] = c.stamp;
  return d;
}

/// Pose samples from arrays: times (M,), rotations (M, 3, 3), positions (M, 3) and, all
/// three or none, velocities, body rates and accelerations (M, 3).
PoseTimeline toTimeline(const Array& t, const Array& R, const Array& p, const std::optional<Array>& v,
                        const std::optional<Array>& omega, const std::optional<Array>& acc) {
  if (t.ndim() != 1) throw std::invalid_argument("pose_times must have shape (M,)");
  const std::size_t m = t.shape(0);
  const std::vector<Mat3> rotations = toCovs(R, m, "pose_rotations");
  const std::vector<Vec3> positions = toPoints(p, "pose_positions");
  if (positions.size() != m) throw std::invalid_argument("pose_positions must have shape (M, 3)");
  const bool rates = v || omega || acc;
  if (rates && !(v && omega && acc)) {
    throw std::invalid_argument("give pose_velocities, pose_body_rates and pose_accelerations together");
  }
  std::vector<Vec3> vs, ws, as;
  if (rates) {
    vs = toPoints(*v, "pose_velocities");
    ws = toPoints(*omega, "pose_body_rates");
    as = toPoints(*acc, "pose_accelerations");
    if (vs.size() != m || ws.size() != m || as.size() != m) throw std::invalid_argument("rates must have shape (M, 3)");
  }
  std::vector<TimedPose> samples(m);
  for (std::size_t i = 0; i < m; ++i) {
    samples[i].t = t.at(i);
    samples[i].R = rotations[i];
    samples[i].p = positions[i];
    if (rates) {
      samples[i].v = vs[i];
      samples[i].omega = ws[i];
      samples[i].acc = as[i];
      samples[i].has_rates = true;
    }
  }
  return PoseTimeline(std::move(samples));
}

}  // namespace

void bindLidar(py::module_& m) {
  auto lidar = m.def_submodule("lidar", "LiDAR preprocessing, deskew (eq. 7) and the voxel map of planes (eq. 8)");

  py::class_<LidarNoise>(lidar, "LidarNoise")
      .def(py::init<>())
      .def(py::init([](double r, double b) { return LidarNoise{r, b}; }), py::arg("range_sigma"),
           py::arg("bearing_sigma"))
      .def_readwrite("range_sigma", &LidarNoise::range_sigma)
      .def_readwrite("bearing_sigma", &LidarNoise::bearing_sigma);

  lidar.def(
      "range_bearing_covariance",
      [](const Array& points, const LidarNoise& noise) {
        std::vector<Vec3> pts = toPoints(points, "points");
        std::vector<Mat3> covs(pts.size());
        for (std::size_t i = 0; i < pts.size(); ++i) covs[i] = rangeBearingCovariance(pts[i], noise);
        return fromCovs(covs);
      },
      py::arg("points"), py::arg("noise"), "Covariances (N, 3, 3) of points in the sensor frame.");

  py::class_<LidarPreprocessorConfig>(lidar, "PreprocessorConfig")
      .def(py::init<>())
      .def_readwrite("blind", &LidarPreprocessorConfig::blind)
      .def_readwrite("max_range", &LidarPreprocessorConfig::max_range)
      .def_readwrite("voxel_size", &LidarPreprocessorConfig::voxel_size)
      .def_readwrite("point_stride", &LidarPreprocessorConfig::point_stride)
      .def_property(
          "T_imu_lidar", [](const LidarPreprocessorConfig& c) { return c.T_imu_lidar.matrix(); },
          [](LidarPreprocessorConfig& c, const Eigen::Matrix4d& T) { c.T_imu_lidar = toPose(T); })
      .def_property(
          "output_frame",
          [](const LidarPreprocessorConfig& c) { return c.output_frame == DeskewFrame::kImu ? "imu" : "lidar"; },
          [](LidarPreprocessorConfig& c, const std::string& f) { c.output_frame = toFrame(f); })
      .def("validate", &LidarPreprocessorConfig::validate);

  lidar.def(
      "preprocess",
      [](const LidarPreprocessorConfig& config, const Array& points, const std::optional<Array>& times,
         const std::optional<Array>& intensity, double stamp, const std::optional<Array>& pose_times,
         const std::optional<Array>& pose_rotations, const std::optional<Array>& pose_positions,
         const std::optional<double>& scan_end) {
        const PointCloud cloud = toCloud(points, times, intensity, stamp);
        std::optional<PoseTimeline> poses;
        if (pose_times || pose_rotations || pose_positions) {
          if (!(pose_times && pose_rotations && pose_positions)) {
            throw std::invalid_argument("give pose_times, pose_rotations and pose_positions together");
          }
          poses.emplace(toTimeline(*pose_times, *pose_rotations, *pose_positions, {}, {}, {}));
        }
        const LidarPreprocessor pre(config);
        PreprocessResult r;
        {
          py::gil_scoped_release release;
          r = pre.process(cloud, poses ? &*poses : nullptr, scan_end);
        }
        py::dict d = fromCloud(r.cloud);
        d["scan_end"] = r.scan_end;
        py::dict s;
        s["input"] = r.stats.input;
        s["stride_skipped"] = r.stats.stride_skipped;
        s["non_finite"] = r.stats.non_finite;
        s["out_of_range"] = r.stats.out_of_range;
        s["downsampled"] = r.stats.downsampled;
        s["output"] = r.stats.output;
        s["extrapolated"] = r.stats.extrapolated;
        s["deskewed"] = r.stats.deskewed;
        d["stats"] = s;
        return d;
      },
      py::arg("config"), py::arg("points"), py::arg("times") = py::none(), py::arg("intensity") = py::none(),
      py::arg("stamp") = 0.0, py::arg("pose_times") = py::none(), py::arg("pose_rotations") = py::none(),
      py::arg("pose_positions") = py::none(), py::arg("scan_end") = py::none(),
      "Filter, deskew (when poses are given) and downsample one scan; returns a dict of arrays and stats.");

  lidar.def(
      "deskew",
      [](const Array& points, const Array& times, double stamp, const Array& pose_times, const Array& pose_rotations,
         const Array& pose_positions, const Eigen::Matrix4d& T_imu_lidar, const std::optional<double>& scan_end,
         const std::string& frame, const std::optional<Array>& v, const std::optional<Array>& omega,
         const std::optional<Array>& acc) {
        const PointCloud cloud = toCloud(points, times, std::nullopt, stamp);
        const PoseTimeline poses = toTimeline(pose_times, pose_rotations, pose_positions, v, omega, acc);
        const double end = scan_end.value_or(scanEndTime(cloud));
        DeskewResult r;
        {
          py::gil_scoped_release release;
          r = deskewToScanEnd(cloud, poses, toPose(T_imu_lidar), end, toFrame(frame));
        }
        return py::make_tuple(fromPoints(r.cloud.points), r.extrapolated);
      },
      py::arg("points"), py::arg("times"), py::arg("stamp"), py::arg("pose_times"), py::arg("pose_rotations"),
      py::arg("pose_positions"), py::arg("T_imu_lidar") = Eigen::Matrix4d::Identity(), py::arg("scan_end") = py::none(),
      py::arg("frame") = "imu", py::arg("pose_velocities") = py::none(), py::arg("pose_body_rates") = py::none(),
      py::arg("pose_accelerations") = py::none(),
      "Deskew points (LiDAR frame, times since `stamp`) to the scan end: returns (points (N, 3), "
      "number of points outside the poses' time span).");

  lidar.def(
      "point_to_plane",
      [](const Vec3& p_lidar, const Eigen::Matrix4d& T_world_imu, const Eigen::Matrix4d& T_imu_lidar,
         const Vec3& normal, const Vec3& center) {
        const PointToPlaneJacobian J = pointToPlane(p_lidar, toPose(T_world_imu), toPose(T_imu_lidar), normal, center);
        py::dict d;
        d["residual"] = J.residual;
        d["d_rotation"] = Vec3(J.d_rotation.transpose());
        d["d_position"] = Vec3(J.d_position.transpose());
        d["d_extrinsic_rotation"] = Vec3(J.d_extrinsic_rotation.transpose());
        d["d_extrinsic_position"] = Vec3(J.d_extrinsic_position.transpose());
        return d;
      },
      py::arg("p_lidar"), py::arg("T_world_imu"), py::arg("T_imu_lidar"), py::arg("normal"), py::arg("center"),
      "Residual of eq. 8 and its Jacobians (right perturbations of the pose and the extrinsic).");

  py::class_<PlanarityTest>(lidar, "PlanarityTest")
      .def(py::init<>())
      .def_readwrite("max_thickness_var", &PlanarityTest::max_thickness_var)
      .def_readwrite("noise_ratio", &PlanarityTest::noise_ratio)
      .def_readwrite("min_aspect", &PlanarityTest::min_aspect);

  py::class_<VoxelMapConfig>(lidar, "VoxelMapConfig")
      .def(py::init<>())
      .def_readwrite("voxel_size", &VoxelMapConfig::voxel_size)
      .def_readwrite("max_layer", &VoxelMapConfig::max_layer)
      .def_readwrite("min_points_to_fit", &VoxelMapConfig::min_points_to_fit)
      .def_readwrite("max_points_per_leaf", &VoxelMapConfig::max_points_per_leaf)
      .def_readwrite("planarity", &VoxelMapConfig::planarity)
      .def_readwrite("noise", &VoxelMapConfig::noise)
      .def_readwrite("num_threads", &VoxelMapConfig::num_threads)
      .def_readwrite("background_refit", &VoxelMapConfig::background_refit)
      .def_readwrite("match_sigma_num", &VoxelMapConfig::match_sigma_num)
      .def_readwrite("match_radius_factor", &VoxelMapConfig::match_radius_factor)
      .def_readwrite("eviction_slack", &VoxelMapConfig::eviction_slack)
      .def("validate", &VoxelMapConfig::validate);

  py::class_<VoxelMap>(lidar, "VoxelMap")
      .def(py::init<VoxelMapConfig>(), py::arg("config") = VoxelMapConfig{})
      .def(
          "insert",
          [](VoxelMap& map, const Array& points, const Array& covs) {
            const std::vector<Vec3> p = toPoints(points, "points");
            const std::vector<Mat3> c = toCovs(covs, p.size(), "covariances");
            py::gil_scoped_release release;
            map.insert(p, c);
          },
          py::arg("points"), py::arg("covariances"), "Insert world points with their world covariances.")
      .def(
          "insert_scan",
          [](VoxelMap& map, const Array& points_lidar, const Eigen::Matrix4d& T_world_lidar) {
            const std::vector<Vec3> p = toPoints(points_lidar, "points_lidar");
            py::gil_scoped_release release;
            map.insertScan(p, toPose(T_world_lidar));
          },
          py::arg("points_lidar"), py::arg("T_world_lidar"),
          "Insert LiDAR-frame points at a LiDAR pose; covariances from config.noise.")
      .def(
          "match",
          [](const VoxelMap& map, const Array& points, const Array& covs) {
            const std::vector<Vec3> p = toPoints(points, "points");
            const std::vector<Mat3> c = toCovs(covs, p.size(), "covariances");
            std::vector<PlaneMatch> matches;
            {
              py::gil_scoped_release release;
              matches = map.match(p, c);
            }
            const auto n = static_cast<py::ssize_t>(matches.size());
            py::array_t<bool> found(n);
            py::array_t<double> residual(n), variance(n);
            std::vector<Vec3> normals(matches.size()), centers(matches.size());
            for (py::ssize_t i = 0; i < n; ++i) {
              found.mutable_at(i) = matches[i].found;
              residual.mutable_at(i) = matches[i].residual;
              variance.mutable_at(i) = matches[i].variance;
              normals[i] = matches[i].normal;
              centers[i] = matches[i].center;
            }
            py::dict d;
            d["found"] = found;
            d["residual"] = residual;
            d["variance"] = variance;
            d["normal"] = fromPoints(normals);
            d["center"] = fromPoints(centers);
            return d;
          },
          py::arg("points"), py::arg("covariances"),
          "Match world points to planes: dict of found (N,), residual (N,), variance (N,), normal and center (N, 3).")
      .def("wait_for_background_work", &VoxelMap::waitForBackgroundWork,
           py::call_guard<py::gil_scoped_release>())
      .def("remove_far_from", &VoxelMap::removeFarFrom, py::arg("position"), py::arg("radius"),
           py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("num_voxels", &VoxelMap::numVoxels)
      .def_property_readonly("num_planes", &VoxelMap::numPlanes)
      .def("num_stored_points", &VoxelMap::numStoredPoints, py::call_guard<py::gil_scoped_release>())
      .def(
          "planes",
          [](const VoxelMap& map) {
            const std::vector<Plane> planes = map.planes();
            std::vector<Vec3> normals, centers, eig;
            for (const Plane& pl : planes) {
              normals.push_back(pl.normal);
              centers.push_back(pl.center);
              eig.push_back(pl.eigenvalues);
            }
            py::dict d;
            d["normal"] = fromPoints(normals);
            d["center"] = fromPoints(centers);
            d["eigenvalues"] = fromPoints(eig);
            return d;
          },
          "The published planes (sorted by voxel): dict of normal, center, eigenvalues (K, 3).")
      .def_property_readonly("config", &VoxelMap::config);
}

}  // namespace lviq::bindings
