"""What a run produced and what went wrong on the way: `RunResult`, `SensorLog`."""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np

from lviq.trajectory import Trajectory

# A sensor whose last measurement is this long before the end of the stream has stopped.
STOPPED_AFTER_S = 1.0


def _by_stamp(stamps, positions, quaternions) -> Trajectory:
    """Poses sorted by stamp; of poses sharing a stamp the last one is kept."""
    last = {float(t): i for i, t in enumerate(stamps)}
    keep = [last[t] for t in sorted(last)]
    pos = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    quat = np.asarray(quaternions, dtype=np.float64).reshape(-1, 4)
    return Trajectory(np.array(sorted(last), dtype=np.float64), pos[keep], quat[keep])


def trajectory_of(estimates) -> Trajectory:
    """The core's estimates (t, position, quaternion_xyzw) as a trajectory."""
    return _by_stamp([e.t for e in estimates], [e.position for e in estimates],
                     [e.quaternion_xyzw for e in estimates])


def ground_truth_of(poses) -> Optional[Trajectory]:
    """The recording's ground-truth poses (GroundTruthPose) as a trajectory, or None."""
    if not poses:
        return None
    return _by_stamp([p.t for p in poses], [p.position for p in poses], [p.quaternion for p in poses])


@dataclass
class SensorSpan:
    first: float
    last: float
    count: int = 0


@dataclass
class SensorLog:
    """Per sensor: the first and last stamp fed and how many; what was skipped and why."""

    spans: Dict[str, SensorSpan] = field(default_factory=dict)
    skipped: Dict[str, Counter] = field(default_factory=dict)  # sensor -> reason -> count
    notes: List[str] = field(default_factory=list)

    def saw(self, sensor: str, t: float) -> None:
        span = self.spans.get(sensor)
        if span is None:
            span = self.spans[sensor] = SensorSpan(t, t)
        span.last = max(span.last, t)
        span.count += 1

    def skip(self, sensor: str, reason: str) -> None:
        self.skipped.setdefault(sensor, Counter())[reason] += 1

    def note(self, sensor: str, message: str) -> None:
        line = f"{sensor}: {message}"
        if line not in self.notes:
            self.notes.append(line)

    @property
    def start(self) -> Optional[float]:
        return min((s.first for s in self.spans.values()), default=None)

    @property
    def end(self) -> Optional[float]:
        return max((s.last for s in self.spans.values()), default=None)

    def problems(self) -> List[str]:
        lines = []
        for sensor, span in sorted(self.spans.items()):
            if self.end - span.last > STOPPED_AFTER_S:
                lines.append(f"{sensor} stopped at +{span.last - self.start:.2f} s, "
                             f"{self.end - span.last:.2f} s before the end of the stream")
        for sensor, reasons in sorted(self.skipped.items()):
            lines += [f"{sensor}: {n} skipped: {reason}" for reason, n in reasons.items()]
        return lines + self.notes


def timing_summary(timings: Dict[str, List[float]]) -> Dict[str, dict]:
    """Median and p95 (ms) per module of the core's per-call timings."""
    out = {}
    for module, values in sorted(timings.items()):
        ms = np.asarray(values, dtype=np.float64)
        if ms.size:
            out[module] = {"calls": int(ms.size), "median_ms": float(np.median(ms)),
                           "p95_ms": float(np.percentile(ms, 95)), "total_ms": float(ms.sum())}
    return out


# The estimator's counters of measurements it could not use (see cpp/lviq/estimator/estimate.hpp).
CORE_DROPS = {"imu_rejected": "IMU samples rejected (non-finite, out of order or a time jump)",
              "joints_rejected": "joint states rejected (wrong size or non-finite)",
              "late": "measurements arrived too late and were dropped",
              "scans_before_init": "scans before initialisation dropped",
              "scans_without_imu": "scans dropped: the IMU did not reach their end",
              "stereo_ignored": "stereo frames ignored",
              "stereo_before_init": "stereo frames before initialisation dropped",
              "stereo_without_imu": "stereo frames dropped: the IMU did not reach them",
              "viko_failures": "stereo frames VIKO could not use (see reasons)"}


def _reason_kind(text: str) -> str:
    """A health string without its numbers in parentheses ("too few tracked features (3 < 20)"
    -> "too few tracked features"), so the summary counts kinds of problems, not values."""
    return re.sub(r"\s*\([^()]*\d[^()]*\)", "", text)


@dataclass
class RunResult:
    config: object  # PipelineConfig, fully resolved
    trajectory: Trajectory
    estimates: list
    report: object  # lviq.datasets.ReadReport
    sensors: SensorLog
    timings: Dict[str, List[float]]
    wall_seconds: float
    stopped_by: Optional[str] = None  # "--max-seconds 5", "interrupted (Ctrl-C)" or None (the end)
    recording_duration: Optional[float] = None
    ground_truth: Optional[Trajectory] = None  # from the recording's ground-truth topic
    initialized: bool = True
    core_counters: Dict[str, int] = field(default_factory=dict)  # the estimator's received/dropped counts
    playback: Optional[dict] = None  # `Playback.summary()` of a paced run

    @classmethod
    def collect(cls, pipeline, report, wall_seconds: float, stopped_by, duration, playback=None) -> "RunResult":
        est = pipeline.estimator
        return cls(pipeline.config, pipeline.trajectory, pipeline.estimates, report, pipeline.sensors,
                   {k: list(v) for k, v in est.timings().items()}, wall_seconds, stopped_by, duration,
                   ground_truth_of(pipeline.ground_truth), bool(getattr(est, "initialized", True)),
                   dict(est.counters()) if hasattr(est, "counters") else {}, playback)

    @property
    def recording_seconds(self) -> float:
        """Recording time the run went through (first to last measurement fed)."""
        start, end = self.sensors.start, self.sensors.end
        return 0.0 if start is None else end - start

    @property
    def realtime_factor(self) -> Optional[float]:
        """Recording seconds per wall-clock second (reading and decoding included)."""
        return self.recording_seconds / self.wall_seconds if self.wall_seconds > 0 else None

    @property
    def modules(self) -> Dict[str, int]:
        return dict(sorted(Counter(str(e.module) for e in self.estimates).items()))

    def problems(self) -> List[str]:
        """Everything the summary should say went wrong or was cut short, one line each."""
        lines = [f"stopped early: {self.stopped_by}"] if self.stopped_by else []
        if not self.initialized:
            lines.append(self._not_initialised())
        return lines + self.sensors.problems() + self.core_problems() + self.report.summary_lines()

    def _not_initialised(self) -> str:
        if self.core_counters.get("imu", 1) > 0:
            return "the estimator never initialised (not enough IMU data at rest?)"
        roles = getattr(self.report, "roles", None) or {}
        read = ", ".join(f"{role} {topic}" for role, topic in sorted(roles.items())) or "none"
        return ("the estimator never initialised: it received no IMU sample (topics read: " + read +
                "; a preset names the IMU topic, `lviq info RECORDING` lists the topics)")

    def core_problems(self) -> List[str]:
        """What the estimator dropped or could not do, from its counters and health records."""
        lines = [f"estimator: {self.core_counters[k]} {what}" for k, what in CORE_DROPS.items()
                 if self.core_counters.get(k)]
        flags = Counter((k, _reason_kind(v)) for e in self.estimates for k, v in dict(e.health).items()
                        if isinstance(v, str) and k != "event")
        return lines + [f"estimator: {k}: {v} ({n} of {len(self.estimates)} estimates)"
                        for (k, v), n in sorted(flags.items())]

    def timing(self) -> dict:
        """What timing.json holds."""
        return {"modules": timing_summary(self.timings), "recording_seconds": self.recording_seconds,
                "wall_seconds": self.wall_seconds, "realtime_factor": self.realtime_factor,
                "playback": self.playback, "estimates": len(self.trajectory), "estimates_per_module": self.modules,
                "estimator_counters": self.core_counters}
