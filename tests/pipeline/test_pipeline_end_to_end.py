"""`lviq run` on the simulator's `smoke` recording: every output, sane metrics, the same bytes
twice, and a truncated copy that still gives a trajectory."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from lviq import _core
from lviq.cli import app
from lviq.pipeline import load_config_file
from lviq.pipeline.config import CORE_FIELDS
from lviq.trajectory import read_tum

pytestmark = pytest.mark.skipif(not hasattr(_core, "Estimator"), reason="this build has no _core.Estimator yet")
MODE = "liko"


def _run(*args):
    result = CliRunner().invoke(app, ["run", *map(str, args)])
    return result.exit_code, result.stdout, result.stderr


@pytest.fixture(scope="module")
def first_run(smoke_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("run1")
    code, stdout, stderr = _run(smoke_dir / "recording.mcap", "-o", out, "--mode", MODE, "--rerun")
    assert code == 0, stdout + stderr
    return out, stdout


def test_every_output_is_written(first_run):
    out, stdout = first_run
    for name in ("trajectory.tum", "config.yaml", "timing.json", "metrics.json", "trajectory.png", "run.rrd"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert "ATE RMSE" in stdout and "realtime factor" in stdout and "dropped nan points" in stdout


def test_metrics_are_sane(first_run, smoke_dir):
    out, _ = first_run
    m = json.loads((out / "metrics.json").read_text())
    gt = read_tum(smoke_dir / "groundtruth.tum")
    est = read_tum(out / "trajectory.tum")
    assert m["n_poses"] >= 0.8 * len(est) and len(est) >= 50
    gt_length = np.linalg.norm(np.diff(gt.positions, axis=0), axis=1).sum()
    assert 0.5 * gt_length < m["path_length_m"] <= gt_length + 1e-6
    assert m["ate_rmse_m"] < 0.05 * m["path_length_m"], m  # a working odometry, not a paper figure
    assert m["ate_mean_m"] <= m["ate_rmse_m"] and m["rpe_trans_rmse_m"] < 0.2 and m["rpe_rot_rmse_deg"] < 5
    assert m["alignment"]["method"] == "umeyama_se3"
    assert m["alignment"]["seconds_to_align"] == 50.0  # as lviq bench, not the first 500 poses


def test_timing_and_config(first_run):
    out, _ = first_run
    timing = json.loads((out / "timing.json").read_text())
    assert timing["realtime_factor"] > 0 and 9.0 < timing["recording_seconds"] < 10.5
    assert timing["modules"] and all(t["p95_ms"] >= t["median_ms"] >= 0 for t in timing["modules"].values())
    cfg = load_config_file(out / "config.yaml")
    assert cfg.mode == MODE and cfg.preset == "go1"
    for (section, name), _attr in CORE_FIELDS.items():
        assert getattr(getattr(cfg, section), name) is not None, f"{section}.{name} not resolved"


def test_same_input_and_config_give_the_same_trajectory(first_run, smoke_dir, tmp_path):
    out, _ = first_run
    code, stdout, stderr = _run(smoke_dir / "recording.mcap", "-o", tmp_path, "--config", out / "config.yaml")
    assert code == 0, stdout + stderr
    assert (tmp_path / "trajectory.tum").read_bytes() == (out / "trajectory.tum").read_bytes()


def test_a_paced_run_says_how_far_it_fell_behind(first_run, smoke_dir, tmp_path):
    out, _ = first_run
    code, stdout, stderr = _run(smoke_dir / "recording.mcap", "-o", tmp_path, "--mode", MODE,
                                "--playback-rate", "4", "--max-seconds", "3")
    assert code == 0, stdout + stderr
    timing = json.loads((tmp_path / "timing.json").read_text())
    p = timing["playback"]
    assert p["rate"] == 4.0 and p["lag_max_ms"] >= p["lag_p95_ms"] >= p["lag_median_ms"] >= 0 and p["gaps_skipped"] == 0
    assert timing["wall_seconds"] >= 0.95 * timing["recording_seconds"] / 4.0
    assert "behind the 4x playback" in stdout
    assert json.loads((out / "timing.json").read_text())["playback"] is None  # unpaced: none
    paced, fast = read_tum(tmp_path / "trajectory.tum"), read_tum(out / "trajectory.tum")
    n = len(paced)
    assert n > 10 and np.array_equal(paced.positions, fast.positions[:n])


def test_truncated_recording_keeps_what_it_has(smoke_dir, tmp_path):
    cut = tmp_path / "cut"
    cut.mkdir()
    for name in ("calibration.yaml", "groundtruth.tum"):
        shutil.copy(smoke_dir / name, cut / name)
    data = (smoke_dir / "recording.mcap").read_bytes()
    (cut / "recording.mcap").write_bytes(data[: int(len(data) * 0.6)])
    code, stdout, stderr = _run(cut / "recording.mcap", "-o", tmp_path / "out", "--mode", MODE)
    assert code == 0, stdout + stderr
    assert "truncated at" in stdout
    est = read_tum(tmp_path / "out" / "trajectory.tum")
    assert len(est) > 10 and est.stamps[-1] - est.stamps[0] < 8.0
    assert (tmp_path / "out" / "metrics.json").is_file()


def test_nothing_estimated_is_an_error_that_still_writes_the_config(smoke_dir, tmp_path):
    code, stdout, stderr = _run(smoke_dir / "recording.mcap", "-o", tmp_path, "--mode", MODE, "--max-seconds", "0.2")
    assert code == 1
    assert stderr.strip().splitlines()[-1].startswith("lviq run: error: nothing was estimated")
    assert (tmp_path / "config.yaml").is_file() and not (tmp_path / "trajectory.tum").exists()


NAV2_BAG = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "evo_reference" / "nav2_turtlebot.mcap"


@pytest.mark.skipif(not NAV2_BAG.is_file(), reason=f"shared data absent: no {NAV2_BAG}")
def test_a_recording_without_imu_says_so(tmp_path):
    """A real bag with no IMU topic (odometry and tf only): not "not enough data at rest" but
    that no IMU sample came, and which topics were read."""
    code, stdout, stderr = _run(NAV2_BAG, "-o", tmp_path)
    assert code == 1
    last = stderr.strip().splitlines()[-1]
    assert last.startswith("lviq run: error: nothing was estimated")
    assert "received no IMU sample" in last and "topics read: none" in last
    assert "Traceback" not in stdout + stderr
