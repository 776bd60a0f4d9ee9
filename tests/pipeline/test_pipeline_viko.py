"""VIKO inside the estimator on the simulator's `smoke` recording (the alternation of Fig. 7):
the camera modes run end to end, VIKO updates the filter on most frames, the stereo-only modes
stay bounded, the LiDAR modes keep LIKO's accuracy, and a run is deterministic."""

from __future__ import annotations

import numpy as np
import pytest

from lviq.pipeline import Pipeline
from lviq.pipeline.config import ConfigError
from lviq.pipeline.layers import build_config

pytest.importorskip("lviq.eval")
from lviq.eval import evaluate  # noqa: E402
from lviq.trajectory import read_tum  # noqa: E402


def _run(recording, mode, **overrides):
    cfg, _ = build_config(recording, mode=mode, overrides=[f"{k}={v}" for k, v in overrides.items()])
    return Pipeline(cfg).run(recording)


@pytest.fixture(scope="module")
def recording(smoke_dir):
    return smoke_dir / "recording.mcap"


@pytest.fixture(scope="module")
def runs(recording):
    return {mode: _run(recording, mode) for mode in ("vio", "full", "liko")}


def _ate(result, smoke_dir):
    return evaluate(result.trajectory, read_tum(smoke_dir / "groundtruth.tum")).ate_rmse_m


def test_viko_updates_the_filter_on_most_frames(runs):
    for mode in ("vio", "full"):
        r = runs[mode]
        c = r.core_counters
        used = c["stereo"] - c["stereo_before_init"]
        assert c["stereo"] >= 140 and used > 100, c
        assert c["viko_updates"] >= 0.85 * used, c  # the rest: window starts, too few tracks
        viko = [e for e in r.estimates if e.health.get("viko_updated") == 1]
        assert viko and all(e.health["tracked_features"] >= 20 for e in viko)
        assert np.median([e.health["window_frames"] for e in viko]) == 10  # the window fills
        assert "viko" in r.timings and "viko_front_end" in r.timings and "viko_solve" in r.timings


def test_stereo_inertial_is_bounded_and_lidar_modes_keep_likos_accuracy(runs, smoke_dir):
    path = 4.3  # m, the smoke scenario
    assert _ate(runs["vio"], smoke_dir) < 0.02 * path  # measured ~4 cm: vision + IMU only
    full, liko = _ate(runs["full"], smoke_dir), _ate(runs["liko"], smoke_dir)
    assert full < 0.005 and full < 1.5 * liko + 1e-3, (full, liko)  # ~2 mm each


def test_depth_consistency_factors_are_added_in_full(runs):
    viko = [e for e in runs["full"].estimates if e.health.get("viko_updated") == 1]
    assert sum(e.health["depth_factors"] for e in viko) > 10 * len(viko)
    assert all(e.health["ndt_cells"] > 0 for e in viko[5:])


def test_the_window_stops_sooner_after_a_lidar_fix_in_every_direction(runs, recording):
    """viko.function_tolerance_lidar on frames after a LIKO update with no degenerate direction
    (and once the window has a prior); function_tolerance otherwise, always without LiDAR."""
    def tolerances(result):
        return [e.health["solve_function_tolerance"] for e in result.estimates if e.health.get("viko_updated") == 1]

    assert set(tolerances(runs["vio"])) == {1e-3}
    scans = [e for e in runs["full"].estimates if "degenerate_dims" in e.health]
    assert scans and all(e.health["degenerate_dims"] == 0 for e in scans[5:])  # smoke: open ground, walls
    full = tolerances(runs["full"])
    assert full[0] == 1e-3 and full.count(3e-3) > 0.8 * len(full), sorted(set(full))
    same = _run(recording, "full", **{"viko.function_tolerance_lidar": 1e-3, "pipeline.max_seconds": 4.0})
    assert set(tolerances(same)) == {1e-3}  # the setting reaches the core


def test_the_model_error_stop_follows_the_lidar_tolerance(runs, recording):
    """viko.model_error_tolerance_lidar where the window stops at function_tolerance_lidar,
    viko.model_error_tolerance elsewhere (off by default: Ceres' rule alone)."""
    def pairs(result):
        return {(e.health["solve_function_tolerance"], e.health["solve_model_error_tolerance"])
                for e in result.estimates if e.health.get("viko_updated") == 1}

    from lviq.viko import VikoConfig
    core = VikoConfig()  # the core's defaults
    assert pairs(runs["vio"]) == {(1e-3, core.model_error_tolerance)}
    assert pairs(runs["full"]) == {(1e-3, core.model_error_tolerance), (3e-3, core.model_error_tolerance_lidar)}
    other = _run(recording, "full", **{"viko.model_error_tolerance": 5.0, "viko.model_error_tolerance_lidar": 7.0,
                                       "pipeline.max_seconds": 4.0})
    assert pairs(other) == {(1e-3, 5.0), (3e-3, 7.0)}  # the settings reach the core


def test_after_the_lidar_stops_the_window_converges_as_without_it(recording):
    """A LIKO update speaks for the frames of the next 0.3 s only: once the scans stop, vision
    carries the estimate and the window goes back to viko.function_tolerance."""
    import lviq.datasets as ds
    from lviq.datasets import LidarScan

    cfg, _ = build_config(recording, mode="full", overrides=["pipeline.max_seconds=8"])
    pipe = Pipeline(cfg)
    with ds.open(recording, preset=cfg.preset, topics={"ground_truth": None}) as rec:
        first = None
        for m in rec:
            first = m.t if first is None else first
            if m.t - first > 8.0:
                break
            if isinstance(m, LidarScan) and m.t - first > 5.0:
                continue  # the LiDAR stops at 5 s
            pipe.process(m)
    pipe.finish()
    last_scan = max(e.t for e in pipe.estimates if "degenerate_dims" in e.health)
    frames = [(e.t, e.health["solve_function_tolerance"]) for e in pipe.estimates if e.health.get("viko_updated") == 1]
    assert any(tol == 3e-3 for t, tol in frames if t < last_scan)
    late = [tol for t, tol in frames if t > last_scan + 0.3]
    assert len(late) > 20 and set(late) == {1e-3}


def test_same_input_gives_the_same_trajectory(runs, recording):
    again = _run(recording, "vio")
    a, b = runs["vio"].trajectory, again.trajectory
    assert np.array_equal(a.stamps, b.stamps) and np.array_equal(a.positions, b.positions)


def test_playback_does_not_change_a_camera_run(recording):
    """The front end runs on its own thread; how fast frames arrive must not change the estimate."""
    fast = _run(recording, "full", **{"pipeline.max_seconds": 3.0})
    paced = _run(recording, "full", **{"pipeline.max_seconds": 3.0, "pipeline.playback_rate": 2.0})
    assert paced.wall_seconds >= 0.95 * paced.recording_seconds / 2.0
    a, b = fast.trajectory, paced.trajectory
    assert len(a) > 20 and np.array_equal(a.stamps, b.stamps) and np.array_equal(a.positions, b.positions)


def test_camera_modes_without_a_calibration(recording, tmp_path):
    cfg, _ = build_config(recording, mode="vio")
    cfg = cfg.model_copy(update={"cameras": {}})
    with pytest.raises(ConfigError, match="needs the stereo camera calibration"):
        Pipeline(cfg)
    cfg, _ = build_config(recording, mode="full", overrides=["pipeline.max_seconds=2.5"])
    r = Pipeline(cfg.model_copy(update={"cameras": {}})).run(recording)
    assert any("no camera calibration: VIKO not used" in line for line in r.problems())
