"""The trajectory figure of an evaluation: estimate (after alignment) against ground truth,
seen from above and as height over time. Drawn on a bare Agg canvas, so it works headless
and leaves pyplot's global state (and a notebook's backend) alone."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np

from lviq.eval.result import EvalResult


_AXES = "xyz"


def _up_axis(gt: np.ndarray, up_axis: str) -> int:
    """'x', 'y' or 'z'; 'auto' takes the axis along which the ground truth spans least (z for a
    walking robot in a gravity-aligned frame, y for KITTI's camera frame)."""
    if up_axis == "auto":
        return int(np.argmin(np.ptp(gt, axis=0)))
    if up_axis not in _AXES:
        raise ValueError(f"up_axis must be 'auto', 'x', 'y' or 'z', not {up_axis!r}")
    return _AXES.index(up_axis)


def plot_trajectories(result: EvalResult, path, title: Optional[str] = None, up_axis: str = "auto",
                      dpi: int = 120) -> Path:
    """Write the figure to `path` (format from the suffix, e.g. trajectory.png); returns it."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    up = _up_axis(result.arrays.gt_xyz, up_axis)
    a, b = [i for i in range(3) if i != up]
    names = (_AXES[a], _AXES[b], _AXES[up])
    # Columns reordered to (horizontal, horizontal, up) so the drawing below is axis-agnostic.
    gt, est = result.arrays.gt_xyz[:, [a, b, up]], result.arrays.est_xyz[:, [a, b, up]]
    stamps = result.arrays.stamps_s
    if stamps is None:  # KITTI path: no time, plot against the pose index
        t, t_label = np.arange(len(gt)), "pose index"
    else:
        t, t_label = stamps - stamps[0], "time since first associated pose [s]"

    fig = Figure(figsize=(12, 5), constrained_layout=True)
    FigureCanvasAgg(fig)
    top, height = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1, 1.4]})
    top.plot(gt[:, 0], gt[:, 1], color="0.3", lw=1.5, label="ground truth")
    top.plot(est[:, 0], est[:, 1], color="tab:blue", lw=1.2, label="estimate")
    top.plot(gt[0, 0], gt[0, 1], "o", color="0.3", ms=6, label="start")
    top.plot(est[-1, 0], est[-1, 1], "x", color="tab:blue", ms=8, mew=2, label="estimate end")
    top.plot(gt[-1, 0], gt[-1, 1], "x", color="0.3", ms=8, mew=2, label="ground truth end")
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel(f"{names[0]} [m]")
    top.set_ylabel(f"{names[1]} [m]")
    top.set_title("top view")
    top.grid(True, alpha=0.3)
    top.legend(loc="best", fontsize="small")

    height.plot(t, gt[:, 2], color="0.3", lw=1.5, label="ground truth")
    height.plot(t, est[:, 2], color="tab:blue", lw=1.2, label="estimate")
    height.set_xlabel(t_label)
    height.set_ylabel(f"{names[2]} [m]")
    height.set_title("height")
    height.grid(True, alpha=0.3)
    height.legend(loc="best", fontsize="small")

    aligned = result.alignment.describe()
    fig.suptitle(title or f"{Path(result.est_name).name} vs {Path(result.gt_name).name}: "
                 f"ATE RMSE {result.ate_rmse_m:.3f} m ({aligned})")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path
