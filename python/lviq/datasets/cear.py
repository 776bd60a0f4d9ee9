"""A CEAR sequence folder (Mini Cheetah; daroslab.github.io/cear) as it is downloaded, without
the ROS 1 converter: the same time-ordered measurements as a bag.

The layout, from the dataset's "Data Structure" page:
- `vectornav.txt`: `timestamp(us) gx gy gz ax ay az magx magy magz qw qx qy qz` -> ImuSample;
- `mini_cheetah_joint.txt`: `timestamp(us)` and 12 angles (rad), FR, FL, HR, HL x (abduction,
  hip, knee) -> JointState, named by the preset's `robot.joints` in that order;
- `MoCap.txt` or `FasterLIO.txt`: `timestamp(s) x y z qx qy qz qw` -> GroundTruthPose;
- `rgb/`: the RealSense colour images, named `<timestamp(us)>_...png` -> monocular StereoFrame;
- `lidar.bag`: a ROS 1 bag with sensor_msgs/PointCloud2 on `/velodyne_points` -> LidarScan,
  read by the bag reader.
The preset's `time_offsets` (cheetah_cear: the dataset's offsets to the event camera's clock,
on which the ground truth is) are added to each stream's stamps.
"""

from __future__ import annotations

import heapq
from pathlib import Path
from typing import Iterator, Optional

import numpy as np

from .folder import FolderRecording
from .measurements import GroundTruthPose, ImuSample, JointState, LidarScan, StereoFrame
from .presets import Preset, load_preset
from .report import ReadReport, TopicStats

IMU_FILE, JOINT_FILE, GT_FILES, RGB_DIR, LIDAR_BAG = ("vectornav.txt", "mini_cheetah_joint.txt",
                                                       ("MoCap.txt", "FasterLIO.txt"), "rgb", "lidar.bag")


def is_cear_folder(path: Path) -> bool:
    return path.is_dir() and (path / IMU_FILE).is_file()


def _rows(path: Path, report: ReadReport, width: int) -> Iterator[np.ndarray]:
    """Whitespace-separated numeric rows with at least `width` values; others counted."""
    with open(path, encoding="utf-8") as f:
        for line in f:
            if not line.strip() or line.lstrip().startswith("#"):
                continue
            try:
                v = np.array(line.split(), dtype=np.float64)
            except ValueError:
                v = np.zeros(0)
            if len(v) < width:
                report.undecodable += 1
                report.warn(f"{path.name}: a line with fewer than {width} numbers skipped")
                continue
            yield v


def _stamp_of_name(name: str) -> Optional[float]:
    """`1700000000123456_rgb.png` -> 1700000000.123456 s (the name's leading microseconds)."""
    head = name.split("_")[0].split(".")[0]
    return int(head) * 1e-6 if head.isdigit() else None


def cear_preset(preset: Optional[Preset] = None) -> Preset:
    """The preset a CEAR folder is read with: `preset`, default `cheetah_cear`."""
    return preset or load_preset("cheetah_cear")


class CearRecording(FolderRecording):
    """Iterate for measurements; `report`, `preset`, `roles`, `duration` as for a bag `Recording`."""

    def __init__(self, path: Path, preset: Optional[Preset] = None, window: float = 0.5):
        self.path, self.window = path, window
        self.preset = cear_preset(preset)
        self.calibration = None
        self.report = ReadReport(str(path), "cear")
        self.static_transforms: dict = {}
        gt = next((path / f for f in GT_FILES if (path / f).is_file()), None)
        rgb = sorted((path / RGB_DIR).glob("*.png")) if (path / RGB_DIR).is_dir() else []
        self._files = {"imu": path / IMU_FILE, "joints": path / JOINT_FILE, "ground_truth": gt}
        self._rgb = sorted((t, p) for p in rgb if (t := _stamp_of_name(p.name)) is not None)
        self._lidar = path / LIDAR_BAG
        self.roles = {"imu": IMU_FILE}
        if self._files["joints"].is_file():
            self.roles["joints"] = JOINT_FILE
        if gt is not None:
            self.roles["ground_truth"] = gt.name
        if self._rgb:
            self.roles["cam0"] = RGB_DIR + "/"
        if self._lidar.is_file():
            self.roles["lidar"] = LIDAR_BAG
        self.report.roles = dict(self.roles)
        kinds = {"imu": "cear/imu", "joints": "cear/joints", "ground_truth": "cear/pose", "cam0": "png",
                 "lidar": "ros1 bag"}
        for role, name in self.roles.items():
            self.report.topics[name] = TopicStats(kinds[role])
        stamps = [v[0] * 1e-6 for v in _rows(self._files["imu"], self.report, 7)]
        self.report.undecodable = 0  # counted again when the rows are read
        for role in ("joints", "ground_truth"):
            if role in self.roles:
                with open(self._files[role], encoding="utf-8") as f:
                    self.report.topics[self.roles[role]].indexed = sum(1 for line in f if line.strip())
        self.report.topics[IMU_FILE].indexed = len(stamps)
        if "cam0" in self.roles:
            self.report.topics[RGB_DIR + "/"].indexed = len(self._rgb)
        if "lidar" in self.roles:
            self.report.topics[LIDAR_BAG].indexed = -1  # known once the bag is read
        self.start, self.end = (stamps[0], stamps[-1]) if stamps else (None, None)

    def _dt(self, role: str) -> float:
        return self.preset.time_offsets.get(role, 0.0)

    def _imu(self) -> Iterator[tuple]:
        dt = self._dt("imu")
        for v in _rows(self._files["imu"], self.report, 7):
            t = v[0] * 1e-6 + dt
            self.report.topics[IMU_FILE].saw(t, t)
            yield t, 0, ImuSample(t, v[1:4], v[4:7], "vectornav")

    def _joints(self) -> Iterator[tuple]:
        dt, names = self._dt("joints"), list(self.preset.robot.joints) or [f"joint_{i}" for i in range(12)]
        for v in _rows(self._files["joints"], self.report, 13):
            t = v[0] * 1e-6 + dt
            self.report.topics[JOINT_FILE].saw(t, t)
            yield t, 1, JointState(t, names, v[1:13])

    def _ground_truth(self) -> Iterator[tuple]:
        f, dt = self._files["ground_truth"], self._dt("ground_truth")
        for v in _rows(f, self.report, 8):
            t = v[0] + dt
            self.report.topics[f.name].saw(t, t)
            yield t, 2, GroundTruthPose(t, v[1:4], v[4:8], "mocap" if f.name == "MoCap.txt" else "lidar", "body")

    def _images(self) -> Iterator[tuple]:
        import cv2

        dt = self._dt("cam0")
        for t0, p in self._rgb:
            t = t0 + dt
            img = cv2.imread(str(p), cv2.IMREAD_UNCHANGED)
            self.report.topics[RGB_DIR + "/"].saw(t, t)
            if img is None:
                self.report.undecodable += 1
                self.report.warn(f"{p.name}: missing or unreadable")
                continue
            yield t, 3, StereoFrame(t, cv2.cvtColor(img, cv2.COLOR_BGR2GRAY) if img.ndim == 3 else img)

    def _scans(self) -> Iterator[tuple]:
        """lidar.bag through the bag reader (its problems land in this report); the offset is
        the preset's, as for the text files."""
        from .presets import ROLES
        from .recording import Recording
        from .report import RecordingError
        from .source import storage_of

        bag_preset = self.preset.model_copy(update={"time_offsets": {"lidar": self._dt("lidar")}})
        try:
            storage_of(self._lidar)
            rec = Recording(self._lidar, bag_preset, {r: None for r in ROLES if r != "lidar"})
        except RecordingError as exc:
            self.report.warn(f"{LIDAR_BAG}: no scans read ({exc})")
            return
        try:
            for m in rec:
                if isinstance(m, LidarScan):
                    self.report.topics[LIDAR_BAG].saw(m.t, m.t_start)
                    yield m.t, 4, m
        finally:
            rec.close()
            self._merge(rec.report)

    def _merge(self, other: ReadReport) -> None:
        for name, n in other.counters().items():
            setattr(self.report, name, getattr(self.report, name) + n)
        self.report.point_layouts.update(other.point_layouts)
        self.report.missing_topics.update({r: f"{LIDAR_BAG}: {t}" for r, t in other.missing_topics.items()})
        self.report.truncated_at = self.report.truncated_at or other.truncated_at
        for w in other.warnings:
            self.report.warn(f"{LIDAR_BAG}: {w}")

    def messages(self, progress: bool = False, count_all: bool = False) -> Iterator:
        streams = [self._imu()]
        for role, stream in (("joints", self._joints), ("ground_truth", self._ground_truth),
                             ("cam0", self._images), ("lidar", self._scans)):
            if role in self.roles:
                streams.append(stream())
        for _, _, item in heapq.merge(*streams, key=lambda x: (x[0], x[1])):
            yield item
