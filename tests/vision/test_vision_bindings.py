"""The vision bindings: camera model, stereo tracker, superpixel NDT grouping, triangulation."""

import numpy as np
import pytest

from lviq import vision


def textured(width=640, height=480, seed=0):
    """Random grey rectangles and discs, slightly blurred: corners everywhere."""
    cv2 = pytest.importorskip("cv2")
    rng = np.random.default_rng(seed)
    img = np.full((height, width), 128, np.uint8)
    for i in range(600):
        x, y = (int(a) for a in (rng.integers(-20, width), rng.integers(-20, height)))
        grey = int(rng.integers(0, 256))
        if i % 2:
            w, h = (int(a) for a in rng.integers(4, 40, size=2))
            cv2.rectangle(img, (x, y), (x + w, y + h), grey, -1)
        else:
            cv2.circle(img, (x, y), int(rng.integers(3, 20)), grey, -1)
    return cv2.GaussianBlur(img, (3, 3), 0.8)


def rig():
    """A rectified rig: the right camera 10 cm to the right."""
    T = np.eye(4)
    T[0, 3] = 0.1
    return T


def euroc_like():
    return vision.Camera(752, 480, 458.654, 457.296, 367.215, 248.375,
                         [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05])


def test_camera_round_trip_and_behind():
    cam = euroc_like()
    u, v = np.meshgrid(np.arange(0, 752, 37.0), np.arange(0, 480, 29.0))
    px = np.stack([u.ravel(), v.ravel()], axis=1)
    xy = cam.undistort(px)
    pts = np.hstack([xy, np.ones((len(xy), 1))]) * 2.5
    np.testing.assert_allclose(cam.project(pts), px, atol=1e-8)
    assert np.isnan(cam.project(np.array([[0.0, 0.0, -1.0]]))).all()
    assert cam.distortion[4] == 0.0
    np.testing.assert_allclose(cam.intrinsics, [458.654, 457.296, 367.215, 248.375])


def test_camera_undistort_matches_cv2():
    cv2 = pytest.importorskip("cv2")
    cam = euroc_like()
    K = np.array([[458.654, 0, 367.215], [0, 457.296, 248.375], [0, 0, 1]])
    D = np.array(cam.distortion)
    px = np.array([[5.0, 7.0], [700.0, 20.0], [367.0, 248.0], [740.0, 470.0]])
    ref = cv2.undistortPoints(px.reshape(-1, 1, 2), K, D, None, None, None,
                              (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 200, 1e-14)).reshape(-1, 2)
    np.testing.assert_allclose(cam.undistort(px), ref, atol=1e-8)


def test_camera_rejects_bad_calibration():
    with pytest.raises(ValueError):
        vision.Camera(640, 480, -1.0, 400.0, 320.0, 240.0, [0, 0, 0, 0])
    with pytest.raises(ValueError, match="equidistant"):
        vision.camera_from_calibration(640, 480, [400, 400, 320, 240], "equidistant", [0, 0, 0, 0])
    cam = vision.camera_from_calibration(640, 480, [400, 400, 320, 240], "plumb_bob", [0.1, 0, 0, 0, 0, 0, 0, 0])
    assert cam.distortion[0] == pytest.approx(0.1)


def test_tracker_tracks_a_shift_and_matches_stereo():
    cam = vision.Camera(640, 480, 400.0, 400.0, 320.0, 240.0, [0, 0, 0, 0])
    options = vision.FeatureTrackerOptions()
    options.equalize = False  # pure shifts of one image; equalisation is for real exposures
    tracker = vision.StereoFeatureTracker(cam, cam, rig(), options)
    assert not tracker.options.equalize
    img = textured()
    right = np.roll(img, -8, axis=1)  # 8 px disparity everywhere
    first = tracker.track(0.0, img, right)
    n = len(first["ids"])
    assert n == tracker.options.max_features
    for key in ("left_pixels", "left_normalized", "right_pixels", "right_normalized"):
        assert first[key].shape == (n, 2)
    assert first["has_right"].dtype == bool and first["has_right"].mean() > 0.8
    ok = first["has_right"]
    disparity = first["right_pixels"][ok, 0] - first["left_pixels"][ok, 0]
    # np.roll wraps the right edge around: windows there see other content, hence the looser max.
    assert np.median(np.abs(disparity + 8.0)) < 0.02 and np.abs(disparity + 8.0).max() < 0.3
    assert np.isnan(first["right_pixels"][~ok]).all()
    second = tracker.track(0.05, np.roll(img, 2, axis=0), np.roll(right, 2, axis=0))
    common, i1, i2 = np.intersect1d(first["ids"], second["ids"], return_indices=True)
    assert len(common) == second["tracked_from_previous"] > 0.8 * n
    error = np.linalg.norm(second["left_pixels"][i2] - first["left_pixels"][i1] - [0.0, 2.0], axis=1)
    # Windows at the top and bottom see the rows np.roll wrapped around.
    assert np.median(error) < 0.02 and np.percentile(error, 95) < 0.1
    assert (second["track_lengths"][i2] == 2).all()
    assert first["is_keyframe"] and not second["is_keyframe"]


def test_tracker_input_errors_are_value_errors():
    cam = vision.Camera(640, 480, 400.0, 400.0, 320.0, 240.0, [0, 0, 0, 0])
    tracker = vision.StereoFeatureTracker(cam, cam, rig())
    with pytest.raises(ValueError, match="uint8"):
        tracker.track(0.0, np.zeros((480, 640), np.float32))
    with pytest.raises(ValueError, match="640x480|camera"):
        tracker.track(0.0, np.zeros((400, 640), np.uint8))
    # Non-contiguous views are accepted (copied).
    tracker.track(0.0, textured(640, 960)[::2])
    options = vision.FeatureTrackerOptions()
    assert options.stereo_min_depth == pytest.approx(0.05)
    options.stereo_min_depth = -1.0
    with pytest.raises(ValueError, match="invalid options"):
        vision.StereoFeatureTracker(cam, cam, rig(), options)


def test_tracker_rejects_stereo_matches_behind_the_rig():
    # The right image shifted the wrong way (negative disparity): each flow lies on its row, the
    # epipolar line, but only a point behind the cameras gives it.
    cam = vision.Camera(640, 480, 400.0, 400.0, 320.0, 240.0, [0, 0, 0, 0])
    options = vision.FeatureTrackerOptions()
    options.equalize = False
    img = textured()
    tracks = vision.StereoFeatureTracker(cam, cam, rig(), options).track(0.0, img, np.roll(img, 8, axis=1))
    assert len(tracks["ids"]) > 100 and not tracks["has_right"].any()


def test_superpixel_grouping_gives_plane_cells():
    cam = vision.Camera(640, 480, 400.0, 400.0, 320.0, 240.0, [0, 0, 0, 0])
    rng = np.random.default_rng(1)
    img = np.empty((480, 640), np.uint8)
    img[:, :320] = 60
    img[:, 320:] = 190
    img = np.clip(img + rng.integers(-10, 11, img.shape), 0, 255).astype(np.uint8)
    # Left half: plane z = 2; right half: plane z = 5 (camera frame); points on a 6 px grid.
    u, v = np.meshgrid(np.arange(3, 640, 6.0), np.arange(3, 480, 6.0))
    u, v = u.ravel(), v.ravel()
    keep = np.abs(u - 320) > 6
    u, v = u[keep], v[keep]
    z = np.where(u < 320, 2.0, 5.0)
    pts = np.stack([(u - 320) / 400 * z, (v - 240) / 400 * z, z], axis=1)
    opts = vision.SuperpixelDepthOptions()
    grouper = vision.SuperpixelDepthGrouper(cam, opts)
    m = grouper.compute(img, np.eye(4), pts)
    assert m.labels.shape == (240, 320) and m.labels.dtype == np.int32
    assert m.point_labels.shape == (len(pts),) and (m.point_labels >= 0).all()
    k = len(m.cell_means)
    assert k > 20 and m.cell_covariances.shape == (k, 3, 3) and m.cell_num_points.min() >= opts.min_points
    # Cells lie on one of the two planes.
    depth = m.cell_means[:, 2]
    on_plane = np.minimum(np.abs(depth - 2.0), np.abs(depth - 5.0)) < 1e-9
    assert on_plane.mean() > 0.95
    cells = m.cells_at(np.array([[100.0, 240.0], [540.0, 240.0], [-3.0, 0.0]]))
    assert cells[2] == -1
    assert m.cell_means[cells[0], 2] == pytest.approx(2.0)
    assert m.cell_means[cells[1], 2] == pytest.approx(5.0)
    assert (m.cell_superpixels == np.unique(m.cell_superpixels)).all()


def test_triangulate():
    T0 = np.eye(4)
    T1 = np.eye(4)
    T1[0, 3] = 0.2
    X = np.array([0.3, -0.2, 4.0])
    obs = np.array([X[:2] / X[2], (X[:2] - [0.2, 0.0]) / X[2]])
    np.testing.assert_allclose(vision.triangulate([T0, T1], obs), X, atol=1e-9)
    assert vision.triangulate([T0, T0], obs[[0, 0]]) is None
    with pytest.raises(ValueError):
        vision.triangulate([T0], obs)
