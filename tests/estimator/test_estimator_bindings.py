"""`lviq._core.Estimator` and `EstimatorConfig` from Python: the config's plain attributes and
dict round trip, clear errors, and LIO on a synthetic box room tracking the true pose."""

from __future__ import annotations

import numpy as np
import pytest

from lviq import _core

from . import synthetic


def test_config_round_trips_through_a_dict_and_names_unknown_keys():
    c = _core.EstimatorConfig()
    assert c.mode == "liko" and c.T_imu_lidar.shape == (4, 4)
    c.mode = "lio"
    c.liko_max_iterations = 3
    c.T_imu_lidar = synthetic.T_IMU_LIDAR
    d = c.to_dict()
    back = _core.EstimatorConfig.from_dict(d)
    assert back.to_dict() == d
    assert back.mode == "lio" and back.liko_max_iterations == 3
    np.testing.assert_allclose(back.T_imu_lidar, synthetic.T_IMU_LIDAR)
    with pytest.raises(ValueError, match="bogus, also_bogus"):
        _core.EstimatorConfig.from_dict({"mode": "lio", "bogus": 1, "also_bogus": 2})
    with pytest.raises(ValueError, match="unknown estimator mode 'lvio'"):
        c.mode = "lvio"
    with pytest.raises(ValueError, match="rigid transform"):
        c.T_imu_cam0 = np.ones((4, 4))


@pytest.mark.parametrize("mode", ["vio", "viko"])
def test_camera_modes_without_cameras_are_refused(mode):
    with pytest.raises(ValueError, match=f"mode {mode} needs the stereo camera calibration"):
        _core.Estimator(_core.EstimatorConfig.from_dict({"mode": mode}))
    with pytest.raises(TypeError, match="cameras must be"):
        _core.Estimator(_core.EstimatorConfig.from_dict({"mode": mode}), cameras="stereo")


def test_bad_input_gets_a_clear_error():
    with pytest.raises(ValueError, match="mode legs needs a robot model"):
        _core.Estimator(_core.EstimatorConfig.from_dict({"mode": "legs"}))
    with pytest.raises(TypeError, match="robot must be a RobotModel"):
        _core.Estimator(_core.EstimatorConfig(), robot="go1")
    est = _core.Estimator(_core.EstimatorConfig.from_dict({"mode": "lio"}))
    with pytest.raises(ValueError, match=r"points must have shape \(N, 3\)"):
        est.add_scan(0.0, np.zeros((5, 2)), np.zeros(5))
    with pytest.raises(ValueError, match=r"times must have shape \(N,\)"):
        est.add_scan(0.0, np.zeros((5, 3)), np.zeros(4))
    with pytest.raises(ValueError, match="uint8"):
        est.add_stereo(0.0, np.zeros((4, 4), np.float32), np.zeros((4, 4), np.float32))


def test_lio_tracks_a_synthetic_box_room():
    cfg = _core.EstimatorConfig.from_dict(
        {"mode": "lio", "T_imu_lidar": synthetic.T_IMU_LIDAR.tolist(), "lidar_voxel_size": 0.3, "lidar_blind": 0.3})
    est = _core.Estimator(cfg)
    estimates = synthetic.feed(est, duration=5.0)
    assert est.initialized
    lio = [e for e in estimates if e.module == "lio"]
    assert len(lio) >= 30
    err = [np.linalg.norm(e.position - synthetic.pose(e.t)[1]) for e in lio]
    assert max(err) < 0.05, max(err)
    e = lio[-1]
    assert e.position.shape == (3,) and e.velocity.shape == (3,) and e.quaternion_xyzw.shape == (4,)
    assert abs(np.linalg.norm(e.quaternion_xyzw) - 1.0) < 1e-9
    assert e.health["matched_points"] > 0.5 * e.health["scan_points"] and e.health["degeneracy"] > 0
    assert e.health["n_dropped"] == est.counters()["scans_before_init"] > 0
    timings = est.timings()
    assert {"imu", "preprocess", "liko_update", "map_insert"} <= set(timings)
    assert len(timings["liko_update"]) == len(lio) + 1  # + the scan that seeded the map
    # The last scan, placed in the world by the estimate, lies on the room's walls.
    pts = est.last_scan_world()
    assert pts.shape[1] == 3 and len(pts) > 100
    to_wall = np.minimum(np.abs(pts - synthetic.ROOM_LO), np.abs(pts - synthetic.ROOM_HI)).min(axis=1)
    assert np.median(to_wall) < 0.03
    assert est.map_points().shape[1] == 3 and len(est.map_points()) > 20
    state = est.state()
    assert state["covariance"].shape == (35, 35) and np.isfinite(state["covariance"]).all()
    # Every extrinsic of the state is there; lio leaves the cameras' as configured (identity here).
    np.testing.assert_allclose(state["T_imu_lidar"], synthetic.T_IMU_LIDAR, atol=1e-12)
    for cam in ("T_imu_cam0", "T_imu_cam1"):
        np.testing.assert_allclose(state[cam], cfg.to_dict()[cam], atol=1e-12)


def test_same_input_same_estimates():
    def run():
        est = _core.Estimator(_core.EstimatorConfig.from_dict({"mode": "lio", "T_imu_lidar": synthetic.T_IMU_LIDAR}))
        return np.array([np.r_[e.position, e.quaternion_xyzw] for e in synthetic.feed(est, duration=2.5)])

    a, b = run(), run()
    assert a.shape == b.shape and len(a) > 5
    assert np.array_equal(a, b)
