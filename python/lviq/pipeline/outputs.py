"""The files of a run: trajectory.tum, config.yaml, timing.json, and with ground truth
metrics.json and trajectory.png (lviq.eval, the paper's protocol)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional, Tuple

from lviq.trajectory import Trajectory, TrajectoryFormatError, read_trajectory, write_tum

from .config import ConfigError, dump_config
from .result import RunResult

GROUND_TRUTH_FILE = "groundtruth.tum"  # what the simulator writes beside a recording


def ground_truth_beside(recording) -> Optional[Path]:
    """The simulator's groundtruth.tum inside a recording folder or next to a recording file."""
    recording = Path(recording)
    places = ([recording] if recording.is_dir() else []) + [recording.parent]
    return next((p / GROUND_TRUTH_FILE for p in places if (p / GROUND_TRUTH_FILE).is_file()), None)


def read_ground_truth(path) -> Trajectory:
    """A ground-truth file given by the user (TUM, KITTI or EuRoC csv); ConfigError if unreadable."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"ground truth {path}: no such file")
    try:
        return read_trajectory(path)
    except (TrajectoryFormatError, ValueError, OSError) as exc:
        raise ConfigError(f"ground truth {path}: {exc}") from None


def ground_truth_file(recording, gt: Optional[Path] = None) -> Tuple[Optional[Trajectory], str]:
    """(trajectory, name) of --gt FILE, else of the groundtruth.tum beside the recording."""
    path = gt if gt is not None else ground_truth_beside(recording) if recording is not None else None
    return (read_ground_truth(path), str(path)) if path is not None else (None, "")


@dataclass
class RunOutputs:
    folder: Path
    files: List[Path] = field(default_factory=list)
    metrics: Optional[object] = None  # lviq.eval.EvalResult
    ground_truth: Optional[Trajectory] = None
    warnings: List[str] = field(default_factory=list)


def write_outputs(result: RunResult, folder, truth: Optional[Trajectory] = None, truth_name: str = "") -> RunOutputs:
    """Write every output of a run into `folder`; metrics only when ground truth is known:
    `truth` (see `ground_truth_file`), else the recording's ground-truth topic."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = RunOutputs(folder)
    if len(result.trajectory):
        write_tum(folder / "trajectory.tum", result.trajectory)
        out.files.append(folder / "trajectory.tum")
    out.files.append(dump_config(result.config, folder / "config.yaml"))
    timing = folder / "timing.json"
    timing.write_text(json.dumps(result.timing(), indent=2) + "\n", encoding="utf-8")
    out.files.append(timing)

    if truth is None and result.ground_truth is not None:
        truth, truth_name = result.ground_truth, "the recording's ground-truth topic"
    out.ground_truth = truth
    if truth is None or len(result.trajectory) == 0:
        return out
    from lviq.eval import EvalInputError, EvalSettings, evaluate, plot_trajectories

    # Aligned on the first 50 s as `lviq bench` does (`lviq eval --align-seconds 50`): the paper's
    # 500 poses at a LiDAR rate. Counted in poses, a mode that also emits a pose per camera frame
    # would be aligned on its first 20 s only, on campus_trot a straight walk.
    settings = EvalSettings(align="first_seconds")
    try:
        metrics = evaluate(result.trajectory, truth, settings, est_name=str(folder / "trajectory.tum"),
                           gt_name=truth_name or "ground truth")
    except EvalInputError as exc:
        out.warnings.append(f"no metrics: {exc}")
        return out
    metrics.write_json(folder / "metrics.json", include_arrays=False)
    plot_trajectories(metrics, folder / "trajectory.png", title=f"lviq run, mode {result.config.mode}: "
                      f"ATE RMSE {metrics.ate_rmse_m:.3f} m over {metrics.path_length_m:.1f} m")
    out.files += [folder / "metrics.json", folder / "trajectory.png"]
    out.metrics = metrics
    out.warnings += metrics.warnings
    return out
