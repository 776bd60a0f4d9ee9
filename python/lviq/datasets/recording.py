"""`Recording`: a recording opened with a preset, iterated as time-ordered measurements.

Messages go through one decoder per role (imu, lidar, cam0/cam1 + infos, joints, ground truth)
and then through a reorder window: a heap holding `window` seconds (0.5) of measurements, so a
message up to 0.5 s late is put back in order and an older one is dropped and counted. Memory
is bounded by that window, not by the file's size.
"""

from __future__ import annotations

import dataclasses
import heapq
import itertools
from pathlib import Path
from typing import Iterator, Optional

from . import decoders, images
from .measurements import LidarScan, sort_key
from .pointcloud import PointCloudDecoder
from .presets import Preset
from .report import ReadReport, TopicStats
from .roles import assign_roles
from .source import MessageSource, Skipped
from .stamps import StampGuard

NEVER = float("-inf")


class Recording:
    def __init__(self, path: Path, preset: Optional[Preset], topics: Optional[dict] = None,
                 calibration: Optional[Path] = None, window: float = 0.5):
        self.path, self.preset, self.calibration, self.window = path, preset, calibration, window
        self.source = MessageSource(path)
        self.report = ReadReport(str(path), self.source.storage)
        for name, idx in self.source.topics.items():
            self.report.topics[name] = TopicStats(idx.msgtype, indexed=idx.count)
        if self.source.truncation is not None:
            self.report.truncated_at = self.source.truncation
        self.roles = assign_roles(self.source.topics, preset, topics or {}, self.report)
        self.report.roles = dict(self.roles)
        self.static_transforms: dict = {}  # (parent, child) -> GroundTruthPose, from /tf_static

    # -- context manager ---------------------------------------------------------------
    def __enter__(self) -> "Recording":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self.source.close()

    @property
    def duration(self) -> float:
        s, e = self.source.start, self.source.end
        return 0.0 if s is None or e is None else e - s

    # -- decoding ----------------------------------------------------------------------
    def _decoders(self):
        rep, p = self.report, self.preset
        robot = p.robot if p else None
        joints = decoders.JointMatcher(robot.joints if robot and robot.joints else None, rep,
                                       robot.joint_aliases if robot else None)
        lidar = PointCloudDecoder(self.roles.get("lidar", ""), rep)
        gt = decoders.PoseDecoder(self.roles.get("ground_truth", ""), rep, p.ground_truth_frames if p else None)
        pairer = images.StereoPairer(rep, stereo="cam1" in self.roles, tolerance=p.stereo_tolerance if p else 2e-3,
                                     window=self.window)
        return joints, lidar, gt, pairer

    def _decode(self, role, msgtype, msg, t, dec) -> list:
        dt = self.preset.time_offsets.get(role, 0.0) if self.preset else 0.0
        if role in ("cam0", "cam1"):  # shifted before pairing: each side may have its own offset
            t += dt
        out = self._decode_at(role, msgtype, msg, t, dec)
        return out if dt == 0.0 or role in ("cam0", "cam1") else [_shifted(m, dt) for m in out]

    def _decode_at(self, role, msgtype, msg, t, dec) -> list:
        joints, lidar, gt, pairer = dec
        if role == "imu":
            return [decoders.decode_imu(msg, t)]
        if role == "lidar":
            scan = lidar.decode_livox(msg) if "livox" in msgtype else lidar.decode(msg)
            return [scan] if scan is not None else []
        if role == "joints":
            if hasattr(msg, "motorState"):
                return [joints.decode_motor_state(msg, t)]
            return [joints.decode(msg, t)]
        if role == "ground_truth":
            return gt.decode(msg, msgtype, t)
        if role in ("cam0_info", "cam1_info"):
            pairer.info[int(role[3])] = images.decode_camera_info(msg)
            return []
        if role in ("cam0", "cam1"):
            return pairer.add(int(role[3]), t, images.image_of(msg, msgtype))
        if role == "tf_static":
            for pose in decoders.PoseDecoder.all_transforms(msg):
                self.static_transforms[(pose.frame.lstrip("/"), pose.child_frame.lstrip("/"))] = pose
        return []

    def messages(self, progress: bool = False, count_all: bool = False) -> Iterator:
        """Time-ordered measurements (the same as iterating the recording). With `count_all`
        the topics no role reads are counted too (for `lviq info`), without decoding them."""
        by_topic = {topic: role for role, topic in self.roles.items()}
        if "/tf_static" in self.source.topics and "/tf_static" not in by_topic:
            by_topic["/tf_static"] = "tf_static"
        dec = self._decoders()
        rep = self.report
        last_stamp: dict = {}
        guards: dict = {}  # topic -> StampGuard
        heap: list = []
        seq = itertools.count()
        newest, emitted = NEVER, NEVER
        heappush, heappop, window = heapq.heappush, heapq.heappop, self.window
        bar = _Progress(self.source.start, self.source.end) if progress else None
        try:
            others = set(self.source.topics) - set(by_topic) if count_all else ()
            for topic, msgtype, log_t, msg in self.source.messages(set(by_topic), others):
                if bar:
                    bar.update(log_t)
                stats = rep.topics.get(topic)
                if stats is None:
                    stats = rep.topics[topic] = TopicStats(msgtype)
                if isinstance(msg, Skipped):
                    stats.saw(log_t, msg.stamp)
                    continue
                if msg is None:
                    stats.saw(log_t, None)
                    rep.undecodable += 1
                    continue
                stamp = decoders.stamp_of(msg)
                stats.saw(log_t, stamp)
                role = by_topic[topic]
                if stamp is None or stamp == 0.0:
                    rep.zero_stamps += stamp == 0.0 and role != "tf_static"  # tf_static is stamped 0 by design
                    stamp = log_t
                if role != "tf_static":
                    guard = guards.get(topic)
                    if guard is None:
                        guard = guards[topic] = StampGuard(topic, rep)
                    if not guard.accept(stamp, log_t):
                        continue
                try:
                    out = self._decode(role, msgtype, msg, stamp, dec)
                except (images.ImageError, ValueError, AttributeError, TypeError, IndexError) as exc:
                    rep.undecodable += 1
                    rep.warn(f"{topic}: a {msgtype} could not be decoded ({exc})")
                    continue
                last = last_stamp.get(topic, NEVER)
                if stamp < last:
                    if role != "tf_static":
                        if stamp < emitted:
                            rep.dropped_out_of_order += len(out) or 1
                            continue
                        rep.reordered += 1
                else:
                    last_stamp[topic] = stamp
                for m in out:
                    k = sort_key(m)
                    if k < emitted:
                        rep.dropped_out_of_order += 1
                        continue
                    heappush(heap, (k, next(seq), m))
                    if k > newest:
                        newest = k
                while heap and heap[0][0] < newest - window:
                    emitted, _, m = heappop(heap)
                    yield m
            while heap:
                emitted, _, m = heappop(heap)
                yield m
            self._check_counts(set(by_topic) | set(others))
        finally:
            dec[3].finish()
            if bar:
                bar.close()
            if self.source.truncation is not None:
                rep.truncated_at = self.source.truncation

    def _check_counts(self, read_topics: set) -> None:
        """After a whole read: messages the file's index lists but no reader delivered (a
        damaged chunk some readers skip without a word) are counted, per topic."""
        for topic in sorted(read_topics):
            idx, st = self.source.topics.get(topic), self.report.topics.get(topic)
            if idx is None or st is None or idx.count <= st.read:
                continue
            self.report.missing_messages += idx.count - st.read
            self.report.warn(f"{topic}: the index lists {idx.count} messages, {st.read} could be read")

    def __iter__(self) -> Iterator:
        return self.messages()


def _shifted(m, dt: float):
    """A measurement with its stamps moved by `dt` s (a preset's time offset)."""
    if isinstance(m, LidarScan):
        return dataclasses.replace(m, t_start=m.t_start + dt, t_end=m.t_end + dt)
    return dataclasses.replace(m, t=m.t + dt)


class _Progress:
    """A rich progress bar over recording time, with ETA (on stderr)."""

    def __init__(self, start: Optional[float], end: Optional[float]):
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

        self.start = start or 0.0
        total = max((end or 0.0) - self.start, 1e-9)
        self.bar = Progress(TextColumn("reading"), BarColumn(), TextColumn("{task.percentage:>5.1f}%"),
                            TimeRemainingColumn(), console=Console(stderr=True), transient=True)
        self.task = self.bar.add_task("read", total=total)
        self.bar.start()

    def update(self, t: float) -> None:
        self.bar.update(self.task, completed=t - self.start)

    def close(self) -> None:
        self.bar.stop()
