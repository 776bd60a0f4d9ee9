#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cstring>
#include <limits>

#include "bindings.hpp"
#include "image.hpp"
#include "lviq/vision/camera_model.hpp"
#include "lviq/vision/feature_tracker.hpp"
#include "lviq/vision/superpixel_depth.hpp"
#include "lviq/vision/triangulation.hpp"

namespace lviq::bindings {
namespace py = pybind11;

namespace {

using Points2 = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
using Points3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

Points2 rows(const std::vector<Vec2>& v) {
  Points2 out(static_cast<Eigen::Index>(v.size()), 2);
  for (size_t i = 0; i < v.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = v[i].transpose();
  return out;
}

Eigen::Isometry3d isometry(const Eigen::Matrix4d& T) {
  Eigen::Isometry3d out;
  out.matrix() = T;
  return out;
}

py::dict tracksToDict(const StereoFrameTracks& f) {
  py::dict d;
  d["timestamp"] = f.timestamp;
  d["ids"] = py::array_t<int64_t>(static_cast<py::ssize_t>(f.ids.size()), f.ids.data());
  d["track_lengths"] = py::array_t<int>(static_cast<py::ssize_t>(f.track_lengths.size()), f.track_lengths.data());
  d["left_pixels"] = rows(f.left_pixels);
  d["left_normalized"] = rows(f.left_normalized);
  py::array_t<bool> has_right(static_cast<py::ssize_t>(f.has_right.size()));
  for (size_t i = 0; i < f.has_right.size(); ++i) has_right.mutable_at(static_cast<py::ssize_t>(i)) = f.has_right[i] != 0;
  d["has_right"] = has_right;
  d["right_pixels"] = rows(f.right_pixels);
  d["right_normalized"] = rows(f.right_normalized);
  d["is_keyframe"] = f.is_keyframe;
  d["parallax"] = f.parallax;
  d["tracked_from_previous"] = f.tracked_from_previous;
  return d;
}

py::array_t<int32_t> labelsArray(const cv::Mat& labels) {
  py::array_t<int32_t> out({labels.rows, labels.cols});
  for (int r = 0; r < labels.rows; ++r) {
    std::memcpy(out.mutable_data(r, 0), labels.ptr<int32_t>(r), sizeof(int32_t) * static_cast<size_t>(labels.cols));
  }
  return out;
}

void bindCamera(py::module_& vision) {
  py::class_<PinholeRadtanCamera>(vision, "Camera", "Pinhole camera with plumb_bob (k1, k2, p1, p2[, k3]) distortion")
      .def(py::init<int, int, double, double, double, double, const std::vector<double>&>(), py::arg("width"),
           py::arg("height"), py::arg("fx"), py::arg("fy"), py::arg("cx"), py::arg("cy"), py::arg("distortion"))
      .def_property_readonly("width", &PinholeRadtanCamera::width)
      .def_property_readonly("height", &PinholeRadtanCamera::height)
      .def_property_readonly("intrinsics", [](const PinholeRadtanCamera& c) {
        return Eigen::Vector4d(c.fx(), c.fy(), c.cx(), c.cy());
      }, "fx, fy, cx, cy")
      .def_property_readonly("distortion", &PinholeRadtanCamera::distortion, "k1, k2, p1, p2, k3")
      .def("project", [](const PinholeRadtanCamera& c, const Points3& p) {
        Points2 out(p.rows(), 2);
        for (Eigen::Index i = 0; i < p.rows(); ++i) {
          const Vec2 px = p(i, 2) > 0.0 ? c.project(p.row(i).transpose())
                                        : Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
          out.row(i) = px.transpose();
        }
        return out;
      }, py::arg("points"), "(N, 3) points in the camera frame -> (N, 2) distorted pixels (NaN behind the camera)")
      .def("undistort", [](const PinholeRadtanCamera& c, const Points2& px) {
        Points2 out(px.rows(), 2);
        for (Eigen::Index i = 0; i < px.rows(); ++i) out.row(i) = c.undistort(px.row(i).transpose()).transpose();
        return out;
      }, py::arg("pixels"), "(N, 2) distorted pixels -> (N, 2) undistorted normalized coordinates")
      .def("distort_normalized", [](const PinholeRadtanCamera& c, const Points2& xy) {
        Points2 out(xy.rows(), 2);
        for (Eigen::Index i = 0; i < xy.rows(); ++i) out.row(i) = c.distortNormalized(xy.row(i).transpose()).transpose();
        return out;
      }, py::arg("normalized"));
}

void bindTracker(py::module_& vision) {
  py::class_<FeatureTrackerOptions>(vision, "FeatureTrackerOptions")
      .def(py::init<>())
      .def_readwrite("equalize", &FeatureTrackerOptions::equalize)
      .def_readwrite("max_features", &FeatureTrackerOptions::max_features)
      .def_readwrite("min_distance", &FeatureTrackerOptions::min_distance)
      .def_readwrite("fast_threshold", &FeatureTrackerOptions::fast_threshold)
      .def_readwrite("grid_cols", &FeatureTrackerOptions::grid_cols)
      .def_readwrite("grid_rows", &FeatureTrackerOptions::grid_rows)
      .def_readwrite("pyramid_max_level", &FeatureTrackerOptions::pyramid_max_level)
      .def_readwrite("window_size", &FeatureTrackerOptions::window_size)
      .def_readwrite("klt_max_iterations", &FeatureTrackerOptions::klt_max_iterations)
      .def_readwrite("klt_epsilon", &FeatureTrackerOptions::klt_epsilon)
      .def_readwrite("max_forward_backward_error", &FeatureTrackerOptions::max_forward_backward_error)
      .def_readwrite("ransac_threshold", &FeatureTrackerOptions::ransac_threshold)
      .def_readwrite("ransac_confidence", &FeatureTrackerOptions::ransac_confidence)
      .def_readwrite("stereo_epipolar_threshold", &FeatureTrackerOptions::stereo_epipolar_threshold)
      .def_readwrite("stereo_min_depth", &FeatureTrackerOptions::stereo_min_depth)
      .def_readwrite("keyframe_parallax", &FeatureTrackerOptions::keyframe_parallax)
      .def_readwrite("keyframe_min_tracks", &FeatureTrackerOptions::keyframe_min_tracks);

  py::class_<StereoFeatureTracker>(vision, "StereoFeatureTracker")
      .def(py::init([](PinholeRadtanCamera left, PinholeRadtanCamera right, const Eigen::Matrix4d& T_left_right,
                       FeatureTrackerOptions options) {
             return StereoFeatureTracker(std::move(left), std::move(right), isometry(T_left_right), options);
           }),
           py::arg("left"), py::arg("right"), py::arg("T_left_right"), py::arg("options") = FeatureTrackerOptions{},
           "T_left_right (4x4) maps right-camera points into the left camera.")
      .def("track", [](StereoFeatureTracker& t, double timestamp, const py::object& left, const py::object& right) {
        Mono8Buffer keep_l, keep_r;
        const cv::Mat l = mono8(left, "left", &keep_l), r = mono8(right, "right", &keep_r);
        if (l.empty()) throw py::value_error("left: an image is required");
        {
          py::gil_scoped_release release;
          t.track(timestamp, l, r);
        }
        return tracksToDict(t.last());
      }, py::arg("timestamp"), py::arg("left"), py::arg("right") = py::none(),
         "Track into a stereo pair of (H, W) uint8 images (right may be None); returns the frame's tracks.")
      .def("reset", &StereoFeatureTracker::reset)
      .def_property_readonly("options", &StereoFeatureTracker::options);
}

void bindDepth(py::module_& vision) {
  py::class_<SuperpixelDepthOptions>(vision, "SuperpixelDepthOptions")
      .def(py::init<>())
      .def_readwrite("num_superpixels", &SuperpixelDepthOptions::num_superpixels)
      .def_readwrite("num_levels", &SuperpixelDepthOptions::num_levels)
      .def_readwrite("prior", &SuperpixelDepthOptions::prior)
      .def_readwrite("histogram_bins", &SuperpixelDepthOptions::histogram_bins)
      .def_readwrite("iterations", &SuperpixelDepthOptions::iterations)
      .def_readwrite("downscale", &SuperpixelDepthOptions::downscale)
      .def_readwrite("min_points", &SuperpixelDepthOptions::min_points)
      .def_readwrite("min_depth", &SuperpixelDepthOptions::min_depth)
      .def_readwrite("max_depth", &SuperpixelDepthOptions::max_depth)
      .def_readwrite("min_eigenvalue_ratio", &SuperpixelDepthOptions::min_eigenvalue_ratio)
      .def_readwrite("min_variance", &SuperpixelDepthOptions::min_variance);

  py::class_<SuperpixelDepthMap>(vision, "SuperpixelDepthMap")
      .def_property_readonly("labels", [](const SuperpixelDepthMap& m) { return labelsArray(m.labels); },
                             "superpixel label per pixel of the image reduced by `downscale`")
      .def_readonly("downscale", &SuperpixelDepthMap::downscale)
      .def_readonly("num_superpixels", &SuperpixelDepthMap::num_superpixels)
      .def_property_readonly("point_labels", [](const SuperpixelDepthMap& m) {
        return py::array_t<int>(static_cast<py::ssize_t>(m.point_labels.size()), m.point_labels.data());
      })
      .def_property_readonly("cell_means", [](const SuperpixelDepthMap& m) {
        Points3 out(static_cast<Eigen::Index>(m.cells.size()), 3);
        for (size_t i = 0; i < m.cells.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = m.cells[i].mean.transpose();
        return out;
      })
      .def_property_readonly("cell_covariances", [](const SuperpixelDepthMap& m) {
        py::array_t<double> out({static_cast<py::ssize_t>(m.cells.size()), py::ssize_t{3}, py::ssize_t{3}});
        for (size_t i = 0; i < m.cells.size(); ++i) {
          for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) out.mutable_at(static_cast<py::ssize_t>(i), r, c) = m.cells[i].covariance(r, c);
          }
        }
        return out;
      })
      .def_property_readonly("cell_num_points", [](const SuperpixelDepthMap& m) {
        std::vector<int> n;
        for (const NdtCell& c : m.cells) n.push_back(c.num_points);
        return py::array_t<int>(static_cast<py::ssize_t>(n.size()), n.data());
      })
      .def_property_readonly("cell_superpixels", [](const SuperpixelDepthMap& m) {
        std::vector<int> n;
        for (const NdtCell& c : m.cells) n.push_back(c.superpixel);
        return py::array_t<int>(static_cast<py::ssize_t>(n.size()), n.data());
      })
      .def("cells_at", [](const SuperpixelDepthMap& m, const Points2& px) {
        std::vector<int> out;
        for (Eigen::Index i = 0; i < px.rows(); ++i) out.push_back(m.cellAt(px.row(i).transpose()));
        return py::array_t<int>(static_cast<py::ssize_t>(out.size()), out.data());
      }, py::arg("pixels"), "(N, 2) full-resolution pixels -> index of the NDT cell under each, -1 for none");

  py::class_<SuperpixelDepthGrouper>(vision, "SuperpixelDepthGrouper")
      .def(py::init<PinholeRadtanCamera, SuperpixelDepthOptions>(), py::arg("camera"),
           py::arg("options") = SuperpixelDepthOptions{})
      .def("segment", [](SuperpixelDepthGrouper& g, const py::object& image) {
        Mono8Buffer keep;
        const cv::Mat img = mono8(image, "image", &keep);
        cv::Mat labels;
        {
          py::gil_scoped_release release;
          labels = g.segment(img);
        }
        return labelsArray(labels);
      }, py::arg("image"))
      .def("compute", [](SuperpixelDepthGrouper& g, const py::object& image, const Eigen::Matrix4d& T_cam_points,
                         const Points3& points) {
        Mono8Buffer keep;
        const cv::Mat img = mono8(image, "image", &keep);
        const Eigen::Matrix3Xd p = points.transpose();
        py::gil_scoped_release release;
        return g.compute(img, isometry(T_cam_points), p);
      }, py::arg("image"), py::arg("T_cam_points"), py::arg("points"),
         "SEEDS on the image, then NDT cells of the (N, 3) points (frame F, T_cam_points maps F to the camera).");
}

}  // namespace

void bindVision(py::module_& m) {
  auto vision = m.def_submodule("vision", "VIKO front end: camera model, stereo KLT tracker, superpixel NDT (Sec. III-C)");
  bindCamera(vision);
  bindTracker(vision);
  bindDepth(vision);
  vision.def("triangulate", [](const std::vector<Eigen::Matrix4d>& T_world_cams, const Points2& normalized) {
    if (static_cast<Eigen::Index>(T_world_cams.size()) != normalized.rows()) {
      throw py::value_error("triangulate: one pose per observation");
    }
    std::vector<TriangulationView> views;
    for (size_t i = 0; i < T_world_cams.size(); ++i) {
      views.push_back({isometry(T_world_cams[i]), normalized.row(static_cast<Eigen::Index>(i)).transpose()});
    }
    return triangulatePoint(views);
  }, py::arg("T_world_cams"), py::arg("normalized"),
     "The world point seen at `normalized` (N, 2) from cameras T_world_cam (4x4 each), or None.");
}

}  // namespace lviq::bindings
