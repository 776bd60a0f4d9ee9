"""The LiDAR must not tilt the world at start-up. The static initialisation levels the IMU
from gravity; the map is then built around that attitude and every later scan is registered
to it, so whatever tilt the first LiDAR updates add stays for the whole run. On a young map —
a few planes, each fitted to a handful of downsampled returns, their normals off by ~1° — the
second scan of the simulator's VLP-16 matches ~20 points on ~5 planes, and a pose fitted to
those tilted the campus_trot estimate by 0.3° while the robot stood still (`liko.min_matches`).

Noise off, the accelerometer reads gravity exactly, so the initial attitude is the true one and
any tilt while standing is the LiDAR's doing."""

from __future__ import annotations

import numpy as np
import pytest

from lviq.pipeline import Pipeline, build_config
from lviq.trajectory import read_tum


@pytest.fixture(scope="module")
def standing_dir(tmp_path_factory, smoke_dir):  # smoke_dir: skips like it without the sim or robots
    from lviq.sim import load_scenario, simulate

    scenario = load_scenario("campus_trot").model_dump()
    scenario.update(name="campus_standing", duration=3.3, still=[2.0, 0.2], ramp=0.5, noise=False)
    scenario["cameras"]["enabled"] = False
    return simulate(scenario, tmp_path_factory.mktemp("standing"))


def _tilt_deg(quaternions_xyzw):
    from scipy.spatial.transform import Rotation

    zyx = Rotation.from_quat(quaternions_xyzw).as_euler("ZYX", degrees=True)
    return zyx[:, 1:]  # pitch, roll: independent of the world's yaw


@pytest.mark.parametrize("mode", ["lio", "liko"])
def test_standing_still_the_lidar_keeps_the_initial_attitude(standing_dir, mode):
    recording = standing_dir / "recording.mcap"
    config, _ = build_config(recording, mode=mode)
    result = Pipeline(config).run(recording, ground_truth=False)
    gt = read_tum(standing_dir / "groundtruth.tum")
    traj = result.trajectory
    standing = traj.stamps < gt.stamps[0] + 2.0
    assert standing.sum() >= 8  # init at ~1 s, then a scan every 0.1 s
    idx = np.searchsorted(gt.stamps, traj.stamps[standing])
    error = _tilt_deg(traj.quaternions[standing]) - _tilt_deg(gt.quaternions[idx])
    assert np.abs(error).max() < 0.05, f"pitch/roll error while standing (deg): {np.abs(error).max(axis=0)}"
