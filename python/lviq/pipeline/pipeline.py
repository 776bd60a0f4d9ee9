"""`Pipeline`: lviq.datasets measurements in, estimates out, through the core's `Estimator`.

    pipe = Pipeline(config)
    for m in measurements:            # ImuSample, LidarScan, StereoFrame, JointState, ...
        for e in pipe.process(m):     # the estimates this measurement completed
            print(e.t, e.position)
    pipe.finish()

`run(recording)` does the same over a whole recording and returns a `RunResult`. The pipeline
only converts and forwards: every estimate comes from the core. Sensors the mode does not use
are not fed (nor decoded by `run`).
"""

from __future__ import annotations

import time
from array import array
from pathlib import Path
from typing import Callable, List, Optional

import numpy as np

from lviq.datasets import GroundTruthPose, ImuSample, JointState, LidarScan, StereoFrame
from lviq.datasets.stamps import JUMP_S

from .config import ConfigError, PipelineConfig, resolved, stereo_cameras, to_estimator_config
from .prefetch import Prefetch
from .result import RunResult, SensorLog, trajectory_of
from .robot import JointOrder, load_robot


def _gray8(image: np.ndarray) -> np.ndarray:
    """The core takes 8-bit gray: 16-bit images keep their high byte."""
    if image.dtype == np.uint8:
        return np.ascontiguousarray(image)
    return np.ascontiguousarray((image >> 8).astype(np.uint8))


class RecordingTimeLimit:
    """Ends a measurement stream `seconds` of recording time after its first measurement
    (None: never); `stopped_by` then says why, in the words of the CLI's option."""

    def __init__(self, seconds: Optional[float]):
        self.seconds, self.first_t, self.stopped_by = seconds, None, None

    def reached(self, t: float) -> bool:
        if self.first_t is None:
            self.first_t = t
        if self.seconds is not None and t - self.first_t > self.seconds:
            self.stopped_by = f"--max-seconds {self.seconds:g}"
            return True
        return False


class Playback:
    """Hands measurements over no sooner than the recording's own clock says, `rate` times its
    speed (None: at once), the way `rosbag play -r` feeds a live estimator. `lag_ms` records how
    far behind that clock each measurement was handed over: near zero while the estimator keeps
    up, growing when it cannot (its CPU, or the reader's, is the limit). A step of the stamps
    longer than `MAX_STEP_S` (a paused logger, a sensor clock that stepped) is not waited for:
    the clock starts again there, like `rosbag play --skip-empty`, and `gaps_skipped` counts it."""

    MAX_STEP_S = JUMP_S  # the reader's clock jump: no sensor of a running robot is this silent

    def __init__(self, rate: Optional[float], clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], None] = time.sleep):
        self.rate, self.clock, self.sleep = rate, clock, sleep
        self.start: Optional[tuple] = None  # (recording t, wall t) the clock runs from
        # One per measurement (~1,000 a second on a legged robot): doubles, not float objects.
        self.newest, self.lag_ms, self.gaps_skipped = None, array("d"), 0

    def wait(self, t: float) -> None:
        if self.rate is None:
            return
        if self.start is None or t - self.newest > self.MAX_STEP_S:
            self.gaps_skipped += self.start is not None
            self.start, self.newest = (t, self.clock()), t
        # A scan is stamped by its end, so stamps may step back a little: pace by the newest seen.
        self.newest = max(self.newest, t)
        due = self.start[1] + (self.newest - self.start[0]) / self.rate
        early = due - self.clock()
        if early > 0:
            self.sleep(early)
        self.lag_ms.append(max(0.0, -early) * 1e3)

    def summary(self) -> Optional[dict]:
        """What timing.json says of the playback (None when there was none)."""
        if self.rate is None:
            return None
        lag = np.asarray(self.lag_ms or [0.0])
        return {"rate": self.rate, "lag_median_ms": float(np.median(lag)),
                "lag_p95_ms": float(np.percentile(lag, 95)), "lag_max_ms": float(lag.max()),
                "gaps_skipped": self.gaps_skipped}


class Pipeline:
    """Streams measurements into one `_core.Estimator` built from a `PipelineConfig`.

    `robot`: a `lviq.kinematics.RobotModel` (default: the config's URDF, for modes using legs).
    `cameras`: (left, right) `lviq.vision.Camera` (default: the config's `cameras`, for modes
    using them). `estimator`: an object with `_core.Estimator`'s interface, used instead of
    building one. Raises ConfigError for a config the core refuses (e.g. vio without cameras).
    """

    def __init__(self, config: PipelineConfig, robot=None, *, cameras=None, estimator=None):
        self.sensors = SensorLog()
        self.robot = robot if robot is not None else load_robot(config)
        if cameras is None and config.uses_cameras:
            cameras = stereo_cameras(config)
        if estimator is None:
            from lviq import _core

            core_config = to_estimator_config(config)
            try:
                estimator = _core.Estimator(core_config, self.robot._model if self.robot is not None else None,
                                            cameras)
            except ValueError as exc:  # e.g. "mode vio needs the stereo camera calibration ..."
                raise ConfigError(str(exc)) from None
            config = resolved(config)
        self.config = config
        self.estimator = estimator
        self.estimates: list = []
        self.ground_truth: List[GroundTruthPose] = []
        use_joints = config.uses_legs and self.robot is not None
        if config.uses_legs and self.robot is None:
            self.sensors.note("joints", f"no robot model configured: mode {config.mode} runs without legs")
        self._joints = JointOrder(self.robot.joint_names) if use_joints else None
        self._last_joints: Optional[JointState] = None
        self.listeners: List[Callable] = []  # called as f(measurement, new_estimates, pipeline)

    # -- streaming ---------------------------------------------------------------------
    def process(self, m) -> list:
        """Feed one measurement (in time order); returns the estimates it produced."""
        if isinstance(m, GroundTruthPose):
            self.ground_truth.append(m)
            return []
        if not self._feed(m):
            return []
        new = list(self.estimator.take_estimates())
        self.estimates.extend(new)
        for listener in self.listeners:
            listener(m, new, self)
        return new

    def _feed(self, m) -> bool:
        cfg, log = self.config, self.sensors
        if isinstance(m, ImuSample):
            self.estimator.add_imu(m.t, np.asarray(m.gyro, np.float64), np.asarray(m.accel, np.float64))
            log.saw("imu", m.t)
        elif isinstance(m, LidarScan) and cfg.uses_lidar:
            intensity = None if m.intensity is None else np.asarray(m.intensity, np.float64)
            self.estimator.add_scan(m.t_start, np.ascontiguousarray(m.points, np.float64),
                                    np.ascontiguousarray(m.times, np.float64), intensity)
            log.saw("lidar", m.t)
        elif isinstance(m, StereoFrame) and cfg.uses_cameras:
            if m.right is None:
                log.skip("stereo", "monocular frames (no right image) cannot be used")
                return False
            self.estimator.add_stereo(m.t, _gray8(m.left), _gray8(m.right))
            log.saw("stereo", m.t)
        elif isinstance(m, JointState) and self._joints is not None:
            return self._feed_joints(m)
        else:
            return False
        return True

    def _feed_joints(self, m: JointState) -> bool:
        q = self._joints(m.names, m.position)
        if q is None:
            self.sensors.skip("joints", f"joint states lack {', '.join(self._joints.missing)}")
            return False
        if m.velocity is not None and len(m.velocity) == len(m.position):
            dq = self._joints(m.names, m.velocity)
        elif self._last_joints is not None and m.t > self._last_joints.t:
            # No velocities recorded: finite differences of the positions.
            prev = self._joints(self._last_joints.names, self._last_joints.position)
            dq = (q - prev) / (m.t - self._last_joints.t) if prev is not None else np.zeros_like(q)
            self.sensors.note("joints", "no joint velocities recorded: finite differences of positions used")
        else:
            dq = np.zeros_like(q)
        self._last_joints = m
        self.estimator.add_joints(m.t, q, dq)
        self.sensors.saw("joints", m.t)
        return True

    def finish(self) -> list:
        """Flush the estimator (end of the stream); returns the last estimates."""
        self.estimator.finish()
        new = list(self.estimator.take_estimates())
        self.estimates.extend(new)
        for listener in self.listeners:
            listener(None, new, self)
        return new

    @property
    def trajectory(self):
        return trajectory_of(self.estimates)

    # -- batch -------------------------------------------------------------------------
    def run(self, recording, progress: bool = False, ground_truth: bool = True) -> RunResult:
        """Process a recording (a path, opened with lviq.datasets, or an open recording) to its
        end, or to `config.pipeline.max_seconds`, or to Ctrl-C; the result keeps all it got. With
        `config.pipeline.playback_rate` the measurements are fed at that multiple of the recording's
        speed (`Playback`). `ground_truth=False` does not read the recording's ground-truth topic (known otherwise)."""
        opened = None
        if isinstance(recording, (str, Path)):
            opened = recording = self.open_recording(recording, ground_truth)
        stream = Prefetch(recording.messages(progress=progress))
        limit = RecordingTimeLimit(self.config.pipeline.max_seconds)
        playback = Playback(self.config.pipeline.playback_rate)
        stopped_by, wall0 = None, time.perf_counter()
        try:
            for m in stream:
                if limit.reached(m.t):
                    break
                playback.wait(m.t)
                self.process(m)
            stopped_by = limit.stopped_by
        except KeyboardInterrupt:
            stopped_by = "interrupted (Ctrl-C)"
        finally:
            stream.close()
            if opened is not None:
                opened.close()
        try:
            self.finish()
        except KeyboardInterrupt:
            stopped_by = "interrupted (Ctrl-C)"
        return RunResult.collect(self, recording.report, time.perf_counter() - wall0, stopped_by,
                                 getattr(recording, "duration", None), playback.summary())

    def open_recording(self, path, ground_truth: bool = True):
        """The recording at `path` opened with lviq.datasets as `run` reads it: this config's
        preset, the sensors this mode does not use switched off (and the ground-truth topic with
        `ground_truth=False`)."""
        import lviq.datasets as ds

        topics = self.unused_topics() | ({} if ground_truth else {"ground_truth": None})
        return ds.open(path, preset=self.config.preset, topics=topics)

    def unused_topics(self) -> dict:
        """lviq.datasets role overrides that switch off the sensors this mode does not use."""
        off = []
        if not self.config.uses_lidar:
            off.append("lidar")
        if not self.config.uses_cameras:
            off += ["cam0", "cam1", "cam0_info", "cam1_info"]
        if self._joints is None:
            off.append("joints")
        return {role: None for role in off}
