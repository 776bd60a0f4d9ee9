"""The accuracy/timing table of `lviq bench`: every requested mode through `lviq.Pipeline` and
KISS-ICP (PyPI `kiss-icp`) as a baseline, on simulated recordings, scored by `lviq.eval`.

    rows = bench_scenario("smoke", recording_dir, ["lio", "legs"])
    write_bench(rows, out_dir)          # bench.md (Table-I style) and bench.json

With `repeats`, every method runs that many times, in rounds (each method once per round, so a
slow spell of a shared machine falls on all of them); a row then holds the median realtime
factor and per-module times, all runs' realtime factors, and says so if the runs' trajectories
were not the same. Each row also gives the CPU its runs took (all threads of the process) per
second of recording, which bounds the realtime factor (2 cores: at most 2 / CPU per s); how
close a row comes says how well its threads keep the cores busy.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np
import yaml

from .child_run import process_cpu_seconds

KISS_ICP = "kiss_icp"

# The bench aligns every method over the same motion: the poses of its first 50 s, which are the
# paper's 500 poses (Sec. IV) at the 10 Hz of a LiDAR odometry. Counted in poses, an estimate that
# also emits a pose per camera frame (~25 Hz) would be aligned on its first 20 s only — on
# campus_trot a straight walk that leaves the alignment's roll to the noise (docs/viko_time.md "Stopping rule").
ALIGN_SECONDS = 50.0


@dataclass(frozen=True)
class Settings:
    """The estimator's settings of every mode's run (`lviq bench --config/--set`): a YAML config file
    and SECTION.KEY=VALUE overrides over the recording's preset, as `lviq run` layers them; the mode
    is each row's own. KISS-ICP runs with its own defaults."""

    config_file: Optional[Path] = None
    overrides: Tuple[str, ...] = ()


@dataclass
class BenchRow:
    """One method on one scenario: its scores, or why it has none (`unavailable`)."""

    scenario: str
    method: str
    ate_rmse_m: Optional[float] = None  # aligned on the first ALIGN_SECONDS
    ate_all_aligned_rmse_m: Optional[float] = None  # aligned on all poses
    rpe_trans_rmse_m: Optional[float] = None
    unavailable: Optional[str] = None
    realtime_factor: Optional[float] = None
    timing_ms: Dict[str, dict] = field(default_factory=dict)  # module -> median_ms, p95_ms, calls
    poses: int = 0
    notes: List[str] = field(default_factory=list)  # what the estimator dropped or could not do
    trajectory_digest: Optional[str] = None  # sha256 of the stamps and poses (float64 bytes)
    repeats: int = 1
    realtime_factors: List[float] = field(default_factory=list)  # each run's, with repeats
    cpu_per_recording_s: Optional[float] = None  # process CPU s (all threads) per recording s; median of the runs
    cpu_per_recording_s_runs: List[float] = field(default_factory=list)  # each run's, with repeats

    @property
    def cell(self) -> str:
        if self.unavailable is not None:
            return f"n/a ({self.unavailable})"
        rpe = "-" if self.rpe_trans_rmse_m is None else f"{self.rpe_trans_rmse_m:.4f}"
        return f"{self.ate_rmse_m:.4f}/{rpe}"


def score_spans(trajectory, gt, seconds: float = ALIGN_SECONDS):
    """The bench's two scores of an estimate: aligned on its first `seconds` (the table's
    figure, fair to estimates of any pose rate) and on all poses."""
    from lviq.eval import EvalSettings, evaluate

    return (evaluate(trajectory, gt, EvalSettings(align="first_seconds", seconds_to_align=seconds)),
            evaluate(trajectory, gt, EvalSettings(align="all")))


def trajectory_digest(trajectory) -> str:
    """sha256 of a trajectory's stamps, positions and quaternions as float64: equal digests, the
    same trajectory to the bit."""
    h = hashlib.sha256()
    for a in (trajectory.stamps, trajectory.positions, trajectory.quaternions):
        if a is not None:
            h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()


def merge_repeats(runs: List[BenchRow]) -> BenchRow:
    """One row from repeated runs of a method: the first run's scores (the same in every run of
    a deterministic method, noted when not), the median realtime factor and, per module, the
    median of the runs' median and p95 times."""
    row = runs[0]
    if len(runs) == 1:
        return row
    row.repeats = len(runs)
    row.realtime_factors = [r.realtime_factor for r in runs if r.realtime_factor is not None]
    if row.realtime_factors:
        row.realtime_factor = float(np.median(row.realtime_factors))
    row.cpu_per_recording_s_runs = [r.cpu_per_recording_s for r in runs if r.cpu_per_recording_s is not None]
    if row.cpu_per_recording_s_runs:
        row.cpu_per_recording_s = float(np.median(row.cpu_per_recording_s_runs))
    for module, t in row.timing_ms.items():
        for key in ("median_ms", "p95_ms", "total_ms"):
            values = [r.timing_ms[module][key] for r in runs if key in r.timing_ms.get(module, {})]
            if values:
                t[key] = float(np.median(values))
    digests = {r.trajectory_digest for r in runs}
    if len(digests) > 1:
        ates = [r.ate_rmse_m for r in runs if r.ate_rmse_m is not None]
        spread = f" (ATE {1e3 * min(ates):.2f}-{1e3 * max(ates):.2f} mm)" if ates else ""
        row.notes.append(f"the {len(runs)} runs' trajectories differ{spread}; the scores are the first run's")
    return row


def _score(row: BenchRow, trajectory, gt, trajectories: Optional[Path] = None) -> BenchRow:
    """Scores `trajectory`; with `trajectories`, also writes it there as SCENARIO_METHOD.tum so
    any figure of the table can be scored again by `lviq eval`."""
    from lviq.eval import EvalInputError
    from lviq.trajectory import write_tum

    row.poses = len(trajectory)
    row.trajectory_digest = trajectory_digest(trajectory)
    if trajectories is not None:
        Path(trajectories).mkdir(parents=True, exist_ok=True)
        write_tum(Path(trajectories) / f"{row.scenario}_{row.method}.tum", trajectory)
    try:
        result, every = score_spans(trajectory, gt)
    except EvalInputError as exc:
        row.unavailable = f"not scored: {exc}"
        return row
    row.ate_rmse_m, row.rpe_trans_rmse_m = result.ate_rmse_m, result.rpe_trans_rmse_m
    row.ate_all_aligned_rmse_m = every.ate_rmse_m
    return row


def run_mode(scenario: str, recording_dir: Path, mode: str, gt, max_seconds=None,
             trajectories: Optional[Path] = None, settings: Settings = Settings()) -> BenchRow:
    """One mode of the real estimator; a mode the build refuses becomes an n/a row."""
    from lviq.pipeline import ConfigError
    from lviq.pipeline.result import timing_summary

    from .child_run import mode_pipeline

    row = BenchRow(scenario, mode)
    try:
        recording, pipeline = mode_pipeline(recording_dir, mode, max_seconds, settings.overrides,
                                            settings.config_file)
        cpu0 = process_cpu_seconds()
        result = pipeline.run(recording, ground_truth=False)
        cpu = process_cpu_seconds() - cpu0
    except ConfigError as exc:
        row.unavailable = str(exc).strip().splitlines()[0]
        return row
    row.realtime_factor = result.realtime_factor
    if result.recording_seconds > 0:
        row.cpu_per_recording_s = cpu / result.recording_seconds
    row.notes = result.problems()
    row.timing_ms = timing_summary(result.timings)
    if len(result.trajectory) == 0:
        row.unavailable = "nothing estimated"
        return row
    return _score(row, result.trajectory, gt, trajectories)


def _T_imu_lidar(recording_dir: Path) -> np.ndarray:
    calib = yaml.safe_load((recording_dir / "calibration.yaml").read_text())
    return np.asarray(calib["lidar"]["T_imu_lidar"], dtype=np.float64)


def run_kiss_icp(scenario: str, recording_dir: Path, gt, max_seconds=None,
                 trajectories: Optional[Path] = None) -> BenchRow:
    """KISS-ICP on the raw scans (its own deskewing off), its LiDAR poses taken to the IMU by
    T_imu_lidar: T_imu0_imuk = T_imu_lidar · T_lidar0_lidark · T_lidar_imu."""
    import lviq.datasets as ds
    from lviq.pipeline.result import timing_summary
    from lviq.trajectory import Trajectory
    from scipy.spatial.transform import Rotation

    row = BenchRow(scenario, KISS_ICP)
    try:
        from kiss_icp.config import KISSConfig
        from kiss_icp.kiss_icp import KissICP
    except ImportError as exc:
        row.unavailable = f"kiss-icp not installed: {exc}"
        return row
    config = KISSConfig()
    config.data.deskew = False
    config.mapping.voxel_size = config.data.max_range / 100.0  # KISS-ICP's own default rule
    odometry = KissICP(config)
    T_il = _T_imu_lidar(recording_dir)
    T_li = np.linalg.inv(T_il)
    stamps, poses, ms, first_t, wall0, cpu0 = [], [], [], None, time.perf_counter(), process_cpu_seconds()
    with ds.open(recording_dir / "recording.mcap", preset="go1",
                 topics={r: None for r in ("cam0", "cam1", "cam0_info", "cam1_info", "joints",
                                           "ground_truth")}) as rec:
        for m in rec:
            first_t = m.t if first_t is None else first_t
            if max_seconds is not None and m.t - first_t > max_seconds:
                break
            if not isinstance(m, ds.LidarScan):
                continue
            points = np.asarray(m.points, dtype=np.float64)
            points = points[np.isfinite(points).all(axis=1)]
            t0 = time.perf_counter()
            odometry.register_frame(points, np.zeros(len(points)))
            ms.append((time.perf_counter() - t0) * 1e3)
            stamps.append(m.t)
            poses.append(T_il @ odometry.last_pose @ T_li)
    wall, cpu = time.perf_counter() - wall0, process_cpu_seconds() - cpu0
    if not poses:
        row.unavailable = "no LiDAR scans"
        return row
    P = np.asarray(poses)
    row.timing_ms = timing_summary({"kiss_icp_scan": ms})
    row.realtime_factor = (stamps[-1] - first_t) / wall if wall > 0 else None
    if stamps[-1] > first_t:
        row.cpu_per_recording_s = cpu / (stamps[-1] - first_t)
    traj = Trajectory(np.asarray(stamps), P[:, :3, 3], Rotation.from_matrix(P[:, :3, :3]).as_quat())
    return _score(row, traj, gt, trajectories)


def bench_scenario(scenario: str, recording_dir: Path, modes: List[str], kiss_icp: bool = True,
                   max_seconds=None, trajectories: Optional[Path] = None, repeats: int = 1,
                   settings: Settings = Settings()) -> List[BenchRow]:
    from lviq.trajectory import read_tum

    gt = read_tum(recording_dir / "groundtruth.tum")
    methods = list(modes) + ([KISS_ICP] if kiss_icp else [])
    runs: Dict[str, List[BenchRow]] = {m: [] for m in methods}
    for round_ in range(max(1, repeats)):
        # The first run's trajectory is kept: the row's scores are the first run's.
        keep = trajectories if round_ == 0 else None
        for m in methods:
            runs[m].append(run_kiss_icp(scenario, recording_dir, gt, max_seconds, keep) if m == KISS_ICP
                           else run_mode(scenario, recording_dir, m, gt, max_seconds, keep, settings))
    return [merge_repeats(runs[m]) for m in methods]


def markdown(rows: List[BenchRow], title: str = "lviq bench") -> str:
    """Accuracy table (rows methods, columns scenarios, cells ATE/RPE in m) and a timing table."""
    scenarios = list(dict.fromkeys(r.scenario for r in rows))
    methods = list(dict.fromkeys(r.method for r in rows))
    cell = {(r.method, r.scenario): r for r in rows}
    repeats = max((r.repeats for r in rows), default=1)
    runs = "single runs" if repeats == 1 else (f"scores of the first of {repeats} runs, times the medians of "
                                               "the runs (trajectories identical unless noted)")
    lines = [f"# {title}", "",
             f"ATE RMSE / RPE RMSE (translation, Δ 1 m), metres; {runs}. Every estimate is SE(3)-aligned "
             f"(Umeyama) on its poses of the first {ALIGN_SECONDS:g} s (the paper's 500 poses at 10 Hz); "
             "bench.json also holds the ATE with all poses aligned.", "",
             "| method | " + " | ".join(scenarios) + " |", "|---" * (len(scenarios) + 1) + "|"]
    for m in methods:
        lines.append(f"| {m} | " + " | ".join(cell[m, s].cell if (m, s) in cell else "-" for s in scenarios) + " |")
    lines += over_draws(rows)
    notes = [f"- {r.scenario} {r.method}: {n}" for r in rows for n in r.notes]
    lines += ["", "Notes (what each run reported):", "", *notes] if notes else []
    lines += ["", "Timing: median / p95 ms per call of each module; realtime factor = recording s / wall s; "
              "CPU = CPU s of the process (all threads) per recording s.", "",
              "| scenario | method | module | median ms | p95 ms | calls | realtime factor | CPU |",
              "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r.unavailable is not None and not r.timing_ms:
            continue
        rtf = "-" if r.realtime_factor is None else f"{r.realtime_factor:.2f}x"
        if len(r.realtime_factors) > 1:
            rtf += (f" ({min(r.realtime_factors):.2f}-{max(r.realtime_factors):.2f}x, "
                    f"{len(r.realtime_factors)} runs)")
        cpu = "-" if r.cpu_per_recording_s is None else f"{r.cpu_per_recording_s:.3f}"
        if len(r.cpu_per_recording_s_runs) > 1:
            cpu += f" ({min(r.cpu_per_recording_s_runs):.3f}-{max(r.cpu_per_recording_s_runs):.3f})"
        for module, t in r.timing_ms.items():
            lines.append(f"| {r.scenario} | {r.method} | {module} | {t['median_ms']:.2f} | {t['p95_ms']:.2f} "
                         f"| {t['calls']} | {rtf} | {cpu} |")
    return "\n".join(lines) + "\n"


def over_draws(rows: List[BenchRow]) -> List[str]:
    """Markdown lines: each method's median ATE (first ALIGN_SECONDS aligned) and range over the
    draws of every scenario the bench ran with more than one seed (rows SCENARIO and
    SCENARIO@seedN, `lviq bench --seeds`); none when no scenario has two draws."""
    draws: Dict[str, List[str]] = {}
    for r in rows:
        base = r.scenario.split("@seed")[0]
        if r.scenario not in draws.setdefault(base, []):
            draws[base].append(r.scenario)
    several = [base for base, labels in draws.items() if len(labels) > 1]
    if not several:
        return []
    methods = list(dict.fromkeys(r.method for r in rows))
    lines = ["", "Over the draws (`--seeds`): median ATE (first "
             f"{ALIGN_SECONDS:g} s aligned) and its range, millimetres (draws differ by tenths of one), of the "
             "draws with a score.", "",
             "| method | " + " | ".join(f"{b} ({len(draws[b])} draws)" for b in several) + " |",
             "|---" * (len(several) + 1) + "|"]
    for m in methods:
        cells = []
        for b in several:
            mm = [1e3 * r.ate_rmse_m for r in rows
                  if r.method == m and r.scenario in draws[b] and r.ate_rmse_m is not None]
            cells.append(f"{float(np.median(mm)):.2f} ({min(mm):.2f}-{max(mm):.2f}, {len(mm)})" if mm else "-")
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    return lines


def write_bench(rows: List[BenchRow], out_dir: Path, extra: Optional[dict] = None, title: str = "lviq bench") -> Path:
    """DIR/bench.md (headed `title`) and DIR/bench.json; returns the markdown file."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "bench.json").write_text(json.dumps({**(extra or {}), "rows": [asdict(r) for r in rows]},
                                                   indent=2) + "\n")
    md = out_dir / "bench.md"
    md.write_text(markdown(rows, title))
    return md
