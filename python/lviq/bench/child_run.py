"""One estimator mode (through `lviq.Pipeline`) or KISS-ICP on a recording, each in a fresh child
process, so that its peak RSS is its own (`getrusage(RUSAGE_SELF).ru_maxrss` in the child,
i.e. interpreter, reader and estimator together) and runs do not share caches or heaps.

    run = run_mode_in_child(recording_dir, "liko")       # ModeRun: trajectory, health, timings, RSS
    run = run_mode(recording_dir, "legs")                # the same, in this process (tests)
    run = run_mode_from_memory_in_child(recording_dir, "liko")  # the core without the reader beside it
    row, rss_mb, cpu_s = run_kiss_icp_in_child(recording_dir, gt_path)

Used by `lviq.bench.liko`, `lviq.bench.legs_slip` and `lviq.bench.threads` (`in_child` runs any picklable
function so).
"""

from __future__ import annotations

import multiprocessing
import resource
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

RSS_SAMPLE_EVERY_S = 1.0  # recording seconds between RSS samples
MEMORY_WINDOW_S = 10.0    # recording seconds run_mode_from_memory reads before feeding them


@dataclass
class ModeRun:
    """What a child's run hands back: plain arrays, picklable."""

    mode: str
    stamps: np.ndarray       # (N,) trajectory (deduplicated by stamp, as RunResult.trajectory)
    positions: np.ndarray    # (N, 3)
    quaternions: np.ndarray  # (N, 4) x y z w
    estimate_t: np.ndarray   # (M,) every estimate, in the order produced
    modules: List[str]       # (M,) the module of each estimate
    health: Dict[str, np.ndarray]  # numeric health key -> (M,) values, NaN where an estimate lacks it
    timings: Dict[str, List[float]]  # the core's ms per call, per module
    wall_seconds: float
    recording_seconds: float
    peak_rss_mb: float
    rss_t: np.ndarray = field(default_factory=lambda: np.zeros(0))   # recording time of each RSS sample
    rss_mb: np.ndarray = field(default_factory=lambda: np.zeros(0))  # resident set size then
    problems: List[str] = field(default_factory=list)
    cpu_seconds: float = 0.0  # user + system CPU of the run's process over the run (all its threads)

    @property
    def realtime_factor(self) -> Optional[float]:
        return self.recording_seconds / self.wall_seconds if self.wall_seconds > 0 else None

    def trajectory(self):
        from lviq.trajectory import Trajectory

        return Trajectory(self.stamps, self.positions, self.quaternions)


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: kB


def process_cpu_seconds() -> float:
    """User + system CPU of this process so far, all its threads."""
    u = resource.getrusage(resource.RUSAGE_SELF)
    return u.ru_utime + u.ru_stime


def provenance() -> dict:
    """The source tree the numbers came from: `git describe --dirty` and the modified files."""
    import subprocess

    import datetime

    from lviq import _core

    built = datetime.datetime.fromtimestamp(Path(_core.__file__).stat().st_mtime, datetime.timezone.utc)
    root = Path(__file__).resolve().parents[3]
    try:
        describe = subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty"], capture_output=True,
                                  text=True, check=True).stdout.strip()
        status = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                                capture_output=True, text=True, check=True).stdout.split("\n")
    except (OSError, subprocess.CalledProcessError):
        return {"git": None}
    modified = [line[3:] for line in status if line.strip()]
    # What decides an estimate: the core and the pipeline; the rest is only counted.
    core = [f for f in modified if f.startswith(("cpp/lviq/", "python/lviq/pipeline/"))]
    return {"git": describe, "modified_core": core, "modified_other": len(modified) - len(core),
            "core_module_built": built.strftime("%Y-%m-%d %H:%M UTC")}  # the tree may be newer than the build


def provenance_line(source: dict) -> str:
    """Markdown: which tree the numbers came from."""
    text = f"Source: `{source.get('git')}`"
    if source.get("modified_core"):
        text += f", uncommitted changes in {', '.join(source['modified_core'])}"
    if source.get("modified_other"):
        text += f" and {source['modified_other']} other files"
    if source.get("core_module_built"):
        text += f"; `lviq._core` built {source['core_module_built']}"
    return text + "."


def _current_rss_mb() -> float:
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * resource.getpagesize() / 2**20


def _health_arrays(estimates) -> Dict[str, np.ndarray]:
    records = [dict(e.health) for e in estimates]
    keys = sorted({k for r in records for k, v in r.items() if isinstance(v, (int, float)) and not isinstance(v, bool)})
    return {k: np.array([float(r.get(k, np.nan)) for r in records]) for k in keys}


def run_mode(recording_dir, mode: str, max_seconds: Optional[float] = None, overrides: Tuple[str, ...] = ()) -> ModeRun:
    """Mode `mode` on DIR/recording.mcap in this process (peak RSS is then the process's so far)."""
    recording, pipe = mode_pipeline(recording_dir, mode, max_seconds, overrides)
    rss_t, rss_mb, last = [], [], [None]

    def sample(m, _new, _pipe):
        if m is not None and (last[0] is None or m.t - last[0] >= RSS_SAMPLE_EVERY_S):
            last[0] = m.t
            rss_t.append(m.t)
            rss_mb.append(_current_rss_mb())

    pipe.listeners.append(sample)
    cpu0 = process_cpu_seconds()
    result = pipe.run(recording, ground_truth=False)
    cpu = process_cpu_seconds() - cpu0
    return _mode_run(mode, result, cpu, rss_t=np.array(rss_t), rss_mb=np.array(rss_mb))


def mode_pipeline(recording_dir, mode: str, max_seconds: Optional[float], overrides: Tuple[str, ...],
                  config_file: Optional[Path] = None):
    """DIR/recording.mcap and a Pipeline of mode `mode` for it (the config as `lviq run` builds it:
    the recording's preset, then `config_file`, then `overrides`, then the mode)."""
    from lviq.pipeline import Pipeline, build_config

    recording = Path(recording_dir) / "recording.mcap"
    config, _ = build_config(recording, config_file=config_file, overrides=overrides, mode=mode,
                             options={"max_seconds": max_seconds})
    return recording, Pipeline(config)


def _mode_run(mode: str, result, cpu_seconds: float, **rss) -> ModeRun:
    """A ModeRun of a finished RunResult (`rss`: the rss_t and rss_mb samples, if taken)."""
    traj = result.trajectory
    return ModeRun(mode, traj.stamps, traj.positions, traj.quaternions,
                   np.array([e.t for e in result.estimates]), [str(e.module) for e in result.estimates],
                   _health_arrays(result.estimates), result.timings, result.wall_seconds,
                   result.recording_seconds, _peak_rss_mb(), problems=result.problems(), cpu_seconds=cpu_seconds,
                   **rss)


def run_mode_from_memory(recording_dir, mode: str, max_seconds: Optional[float] = None,
                         overrides: Tuple[str, ...] = (), window_s: float = MEMORY_WINDOW_S) -> ModeRun:
    """As run_mode, but the reader does not run beside the core: the recording is read
    `window_s` seconds at a time into memory, then those measurements are fed to
    `Pipeline.process`, and so on. Same measurements in the same order, so the same estimate;
    the core's per-scan times are then those of a machine whose cores it does not share with
    the reader (as when the measurements arrive from a live driver in another process).
    wall_seconds and cpu_seconds count the feeding only."""
    import time

    from lviq.pipeline.pipeline import RecordingTimeLimit
    from lviq.pipeline.result import RunResult

    recording, pipe = mode_pipeline(recording_dir, mode, max_seconds, overrides)
    opened = pipe.open_recording(recording, ground_truth=False)
    messages, window, limit = opened.messages(), [], RecordingTimeLimit(max_seconds)
    wall = cpu = 0.0

    def feed():
        nonlocal wall, cpu
        w0, c0 = time.perf_counter(), process_cpu_seconds()
        for m in window:
            pipe.process(m)
        wall += time.perf_counter() - w0
        cpu += process_cpu_seconds() - c0
        window.clear()

    try:
        for m in messages:
            if limit.reached(m.t):
                break
            if window and m.t - window[0].t > window_s:
                feed()
            window.append(m)
        feed()
    finally:
        opened.close()
    w0, c0 = time.perf_counter(), process_cpu_seconds()
    pipe.finish()
    wall += time.perf_counter() - w0
    cpu += process_cpu_seconds() - c0
    result = RunResult.collect(pipe, opened.report, wall, limit.stopped_by, getattr(opened, "duration", None))
    return _mode_run(mode, result, cpu)


def _kiss_child(recording_dir: str, gt_path: str, max_seconds: Optional[float]):
    from lviq.bench.table import run_kiss_icp
    from lviq.trajectory import read_tum

    gt = read_tum(gt_path)
    cpu0 = process_cpu_seconds()
    row = run_kiss_icp(Path(recording_dir).name, Path(recording_dir), gt, max_seconds)
    return row, _peak_rss_mb(), process_cpu_seconds() - cpu0


def _guarded(fn, args):
    """In the child: the result, or the error as text (an exception that does not pickle back
    would leave the parent waiting forever)."""
    import traceback

    try:
        return True, fn(*args)
    except Exception as exc:  # handed to the parent, raised there
        return False, f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"


def in_child(fn, *args):
    # spawn: a fresh interpreter, nothing inherited from the parent's heap.
    with multiprocessing.get_context("spawn").Pool(1, maxtasksperchild=1) as pool:
        ok, value = pool.apply(_guarded, (fn, args))
    if not ok:
        raise RuntimeError(f"the run in the child process failed: {value}")
    return value


def run_mode_in_child(recording_dir: Path, mode: str, max_seconds: Optional[float] = None,
                      overrides: Tuple[str, ...] = ()) -> ModeRun:
    """Mode `mode` of the real estimator on DIR/recording.mcap in a child process."""
    return in_child(run_mode, str(recording_dir), mode, max_seconds, tuple(overrides))


def run_mode_from_memory_in_child(recording_dir: Path, mode: str, max_seconds: Optional[float] = None,
                                  overrides: Tuple[str, ...] = ()) -> ModeRun:
    """run_mode_from_memory in a child process."""
    return in_child(run_mode_from_memory, str(recording_dir), mode, max_seconds, tuple(overrides))


def run_kiss_icp_in_child(recording_dir: Path, gt_path: Path, max_seconds: Optional[float] = None):
    """`lviq.bench.table.run_kiss_icp` in a child process: (BenchRow, peak RSS MB, CPU s of the run)."""
    return in_child(_kiss_child, str(recording_dir), str(gt_path), max_seconds)
