"""`lviq eval`: a run with --json and --plot, and user errors as one line with exit code 2
(one error through a real process, the others in-process with typer's runner)."""

import json
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("evo", reason="the eval extra (evo) is not installed")
pytest.importorskip("matplotlib", reason="the eval extra (matplotlib) is not installed")

from typer.testing import CliRunner  # noqa: E402

from lviq.cli import app  # noqa: E402
from lviq.eval import EvalSettings, evaluate, evaluate_files, plot_trajectories  # noqa: E402
from lviq.trajectory import Trajectory, write_euroc, write_kitti, write_tum  # noqa: E402


def _lviq(*args):
    return subprocess.run([sys.executable, "-m", "lviq", "eval", *map(str, args)],
                          capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("eval")
    n = 700
    s = np.linspace(0, 3 * np.pi, n)
    gt = Trajectory(100.0 + 0.1 * np.arange(n), np.column_stack([5 * np.cos(s), 3 * np.sin(s), 0.2 * s]),
                    np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)))
    noise = np.random.default_rng(3).normal(scale=0.02, size=(n, 3))
    est = Trajectory(gt.stamps + 0.001, gt.positions + noise + [1.0, 2.0, 0.0], gt.quaternions)
    paths = {"gt": d / "gt.csv", "est": d / "est.tum", "kitti": d / "est_kitti.txt",
             "times": d / "times.txt", "bad": d / "bad.txt", "dir": d}
    write_euroc(paths["gt"], gt)
    write_tum(paths["est"], est)
    write_kitti(paths["kitti"], est)
    np.savetxt(paths["times"], est.stamps, fmt="%.9f")
    paths["bad"].write_text("1 2 3\n4 5 6\n")
    return paths


def test_run_writes_json_and_plot(files):
    paths = files
    out_json, out_png = paths["dir"] / "res" / "result.json", paths["dir"] / "trajectory.png"
    run = _lviq(paths["est"], paths["gt"], "--delta", "2", "--json", out_json, "--plot", out_png)
    assert run.returncode == 0, run.stderr
    assert "ATE translation" in run.stdout and "RPE rotation" in run.stdout
    data = json.loads(out_json.read_text())
    api = evaluate_files(paths["est"], paths["gt"], EvalSettings(delta=2))  # the same from the Python API
    assert data["ate_rmse_m"] == pytest.approx(api.ate_rmse_m, rel=1e-12)
    assert data["rpe_trans_rmse_m"] == pytest.approx(api.rpe_trans_rmse_m, rel=1e-12)
    assert data["alignment"]["n_aligned"] == 500 and data["alignment"]["scale_correction"] is False
    assert data["settings"]["delta"] == 2.0 and len(data["arrays"]["ate_m"]) == data["n_poses"] == 700
    assert f"{api.ate_rmse_m:.4f}" in run.stdout
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out_png.stat().st_size > 10_000


def test_kitti_with_times_and_align_modes(files):
    paths = files
    run_all = _lviq(paths["kitti"], paths["gt"], "--times", paths["times"], "--align-all", "--json",
                    paths["dir"] / "all.json")
    run_none = _lviq(paths["kitti"], paths["gt"], "--times", paths["times"], "--no-align", "--json",
                     paths["dir"] / "none.json")
    assert run_all.returncode == 0 and run_none.returncode == 0, run_all.stderr + run_none.stderr
    every = json.loads((paths["dir"] / "all.json").read_text())
    none = json.loads((paths["dir"] / "none.json").read_text())
    assert every["alignment"]["n_aligned"] == 700 and none["alignment"]["method"] == "none"
    assert every["ate_rmse_m"] < 0.05 < 2.0 < none["ate_rmse_m"]  # noise 0.02 m/axis vs a (1, 2, 0) m offset


def test_align_seconds_reaches_the_result(files):
    run = CliRunner().invoke(app, ["eval", str(files["est"]), str(files["gt"]), "--align-seconds", "30",
                                   "--json", str(files["dir"] / "seconds.json")])
    assert run.exit_code == 0, (run.stdout, run.stderr)
    data = json.loads((files["dir"] / "seconds.json").read_text())
    assert data["settings"]["align"] == "first_seconds" and data["settings"]["seconds_to_align"] == 30.0
    assert data["alignment"]["n_aligned"] == 301  # 10 Hz, both ends of [t0, t0 + 30 s]
    assert "first 30 s" in run.stdout


@pytest.mark.parametrize("case,expect", [
    ("missing", "file not found"),
    ("unparsable", "cannot read as"),
    ("no_overlap", "no overlapping stamps"),
    ("kitti_no_times", "has no stamps (KITTI)"),
    ("two_align_modes", "choose one of"),
    ("seconds_and_count", "choose one of"),
    ("bad_unit", "delta_unit"),
    ("fractional_frames", "whole number"),
])
def test_user_errors_are_one_line_and_exit_2(files, case, expect):
    paths = files
    args = {
        "missing": [paths["dir"] / "nope.tum", paths["gt"]],
        "unparsable": [paths["bad"], paths["gt"]],
        "no_overlap": [paths["est"], paths["gt"], "--max-diff", "0.0005"],
        "kitti_no_times": [paths["kitti"], paths["gt"]],
        "two_align_modes": [paths["est"], paths["gt"], "--align-all", "--no-align"],
        "seconds_and_count": [paths["est"], paths["gt"], "--align-seconds", "5", "--align-first", "40"],
        "bad_unit": [paths["est"], paths["gt"], "--delta-unit", "km"],
        "fractional_frames": [paths["est"], paths["gt"], "--delta", "2.5", "--delta-unit", "f"],
    }[case]
    run = CliRunner().invoke(app, ["eval", *map(str, args)])
    assert run.exit_code == 2, (run.stdout, run.stderr, run.exception)
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("lviq eval: error:") and expect in lines[0], run.stderr


def test_user_error_from_a_real_process_has_no_traceback(files):
    paths = files
    run = _lviq(paths["bad"], paths["gt"])
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert run.stderr.strip().splitlines() == [run.stderr.strip()] and "cannot read as" in run.stderr


def test_plot_of_a_path_without_stamps(tmp_path):
    """KITTI paths have no time: the height panel runs over the pose index instead."""
    s = np.linspace(0, 2 * np.pi, 200)
    gt = Trajectory(None, np.column_stack([np.cos(s), 0.1 * s, np.sin(s)]), np.tile([0.0, 0.0, 0.0, 1.0], (200, 1)))
    result = evaluate(gt, gt, EvalSettings(align="all", delta=0.5))
    out = plot_trajectories(result, tmp_path / "kitti.png", up_axis="y")
    assert out.read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(ValueError, match="up_axis"):
        plot_trajectories(result, tmp_path / "x.png", up_axis="w")
