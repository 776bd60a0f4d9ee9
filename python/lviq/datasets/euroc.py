"""The EuRoC ASL folder layout (`mav0/imu0`, `mav0/cam0`, `mav0/cam1`, ground truth), read as
the same time-ordered measurements as a bag: ImuSample, StereoFrame, GroundTruthPose.

Calibration comes from the folder's own `sensor.yaml` files (ASL: the body frame is the IMU
frame, so a camera's T_BS is T_imu_cam), over the `euroc` preset's values.

Ground truth, the first of: `state_groundtruth_estimate0` (body poses); `vicon0` (the
marker's poses, brought to the body by its sensor.yaml T_BS: T_W_B = T_W_S T_BS^-1);
`leica0` (the prism's positions only: quaternions NaN, since without the body's orientation
the prism's lever arm T_BS cannot be removed; compare an estimate moved to the prism,
`Trajectory.attached(rec.ground_truth_T_BS)`); else a `*groundtruth*` trajectory file beside
`mav0/` (TUM, or EuRoC csv), as the shared fragment ships it.
"""

from __future__ import annotations

import csv
import heapq
from pathlib import Path
from typing import Iterator, Optional

import numpy as np
import yaml

from .folder import FolderRecording
from .images import StereoPairer
from .measurements import CameraInfo, GroundTruthPose, ImuSample
from .presets import Preset, load_preset
from .report import ReadReport, RecordingError, TopicStats


def read_sensor_yaml(path: Path) -> dict:
    """An ASL sensor.yaml (an OpenCV-style file whose `%YAML:1.0` first line PyYAML rejects)."""
    text = path.read_text(encoding="utf-8")
    if text.startswith("%YAML"):
        text = text.split("\n", 1)[1]
    return yaml.safe_load(text) or {}


def _csv_rows(path: Path) -> Iterator[list]:
    with open(path, newline="", encoding="utf-8") as f:
        for row in csv.reader(f):
            if row and not row[0].lstrip().startswith("#"):
                yield [c.strip() for c in row]


# ground-truth folders of the ASL layout, in order of preference
_GT_FOLDERS = (("state_groundtruth_estimate0", "state"), ("vicon0", "vicon"), ("leica0", "leica"))


def _find_ground_truth(root: Path) -> tuple:
    """(file, kind): kind state | vicon | leica for mav0's folders, file for a trajectory file
    beside mav0/; (None, None) when there is no ground truth."""
    for folder, kind in _GT_FOLDERS:
        f = root / folder / "data.csv"
        if f.is_file():
            return f, kind
    beside = sorted(p for p in root.parent.glob("*groundtruth*")
                    if p.is_file() and p.suffix.lower() in (".tum", ".txt", ".csv"))
    return (beside[0], "file") if beside else (None, None)


def _sec(ns: str) -> float:
    n = int(ns)
    return n // 1_000_000_000 + (n % 1_000_000_000) * 1e-9


def euroc_root(path: Path) -> Path:
    """The folder holding imu0/, cam0/, ...: `path/mav0` when there is one, else `path`."""
    return path / "mav0" if (path / "mav0").is_dir() else path


def euroc_preset(path: Path, preset: Optional[Preset] = None) -> Preset:
    """The preset an EuRoC folder is read with: its cam*/ and imu0/ sensor.yaml files over
    `preset` (default `euroc`)."""
    root = euroc_root(path)
    data = (preset or load_preset("euroc")).model_dump()
    for cam in ("cam0", "cam1"):
        f = root / cam / "sensor.yaml"
        if not f.is_file():
            continue
        y = read_sensor_yaml(f)
        T = np.asarray(y["T_BS"]["data"], dtype=np.float64).reshape(4, 4)
        data["extrinsics"][f"T_imu_{cam}"] = T.tolist()
        model = {"radial-tangential": "radtan"}.get(y.get("distortion_model"), y.get("distortion_model"))
        data["cameras"][cam] = {"width": y["resolution"][0], "height": y["resolution"][1],
                                "intrinsics": y["intrinsics"], "distortion_model": model,
                                "distortion": y["distortion_coefficients"]}
    f = root / "imu0" / "sensor.yaml"
    if f.is_file():
        y = read_sensor_yaml(f)
        n = data["noise"]
        n.update(imu_rate_hz=y.get("rate_hz"), gyro_noise_density=y.get("gyroscope_noise_density"),
                 gyro_random_walk=y.get("gyroscope_random_walk"),
                 accel_noise_density=y.get("accelerometer_noise_density"),
                 accel_random_walk=y.get("accelerometer_random_walk"))
    return Preset.model_validate(data)


class EurocRecording(FolderRecording):
    """Iterate for measurements; `report`, `preset`, `duration` as for a bag `Recording`."""

    def __init__(self, path: Path, preset: Optional[Preset] = None, window: float = 0.5):
        self.root = euroc_root(path)
        if not (self.root / "imu0" / "data.csv").is_file():
            raise RecordingError(f"{path}: an EuRoC folder needs mav0/imu0/data.csv")
        self.path, self.window = path, window
        self.calibration = self.root
        self.preset = euroc_preset(path, preset)
        self.report = ReadReport(str(path), "euroc")
        self.cams = [c for c in ("cam0", "cam1") if (self.root / c / "data.csv").is_file()]
        self.gt_file, self.gt_kind = _find_ground_truth(self.root)
        self.ground_truth_T_BS = self._ground_truth_extrinsics()
        self.roles = {"imu": "imu0", **{c: c for c in self.cams}}
        if self.gt_file is not None:
            self.roles["ground_truth"] = self._gt_name()
        self.report.roles = dict(self.roles)
        gt_type = {"leica": "asl/position", "file": "trajectory file"}.get(self.gt_kind, "asl/pose")
        for role, name in self.roles.items():
            self.report.topics[name] = TopicStats("asl/imu" if role == "imu" else gt_type if role == "ground_truth"
                                                  else "asl/image")
        if self.gt_kind == "leica":
            lever = 0.0 if self.ground_truth_T_BS is None else float(np.linalg.norm(self.ground_truth_T_BS[:3, 3]))
            self.report.warn(f"leica0: ground truth is the Leica prism's position only ({lever:.3f} m from the "
                             "body): ATE by positions, no RPE; for an exact comparison move the estimate to "
                             "the prism, Trajectory.attached(rec.ground_truth_T_BS)")
        self.static_transforms: dict = {}
        stamps = [_sec(r[0]) for r in _csv_rows(self.root / "imu0" / "data.csv")]
        self.start, self.end = (stamps[0], stamps[-1]) if stamps else (None, None)
        self.report.topics["imu0"].indexed = len(stamps)
        for cam in self.cams:
            self.report.topics[cam].indexed = sum(1 for _ in _csv_rows(self.root / cam / "data.csv"))
        if self.gt_file is not None:
            with open(self.gt_file, encoding="utf-8") as f:
                self.report.topics[self._gt_name()].indexed = sum(
                    1 for line in f if line.strip() and not line.lstrip().startswith("#"))

    def camera_info(self, cam: str) -> Optional[CameraInfo]:
        c = self.preset.cameras.get(cam)
        if c is None:
            return None
        fx, fy, cx, cy = c.intrinsics
        K = np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1.0]])
        return CameraInfo(c.width, c.height, K, c.distortion_model, np.asarray(c.distortion), cam)

    def _imu(self) -> Iterator[tuple]:
        for r in _csv_rows(self.root / "imu0" / "data.csv"):
            v = np.array([float(x) for x in r[1:7]])
            t = _sec(r[0])
            self.report.topics["imu0"].saw(t, t)
            yield t, 0, ImuSample(t, v[0:3], v[3:6], "imu0")

    def _images(self, cam: str) -> Iterator[tuple]:
        import cv2

        for r in _csv_rows(self.root / cam / "data.csv"):
            t = _sec(r[0])
            img = cv2.imread(str(self.root / cam / "data" / r[1]), cv2.IMREAD_UNCHANGED)
            self.report.topics[cam].saw(t, t)
            if img is None:
                self.report.undecodable += 1
                self.report.warn(f"{cam}: image {r[1]} missing or unreadable")
                continue
            if img.ndim == 3:
                img = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
            yield t, 1, (int(cam[3]), img)

    def _gt_name(self) -> str:
        return self.gt_file.name if self.gt_kind == "file" else self.gt_file.parent.name

    def _ground_truth_extrinsics(self) -> Optional[np.ndarray]:
        """T_BS of the ground-truth sensor (body -> marker or prism), from its sensor.yaml."""
        if self.gt_kind not in ("vicon", "leica"):
            return None
        f = self.gt_file.parent / "sensor.yaml"
        if not f.is_file():
            self.report.warn(f"{self._gt_name()}: no sensor.yaml, so no T_BS: its poses are taken as the body's")
            return None
        try:
            return np.asarray(read_sensor_yaml(f)["T_BS"]["data"], dtype=np.float64).reshape(4, 4)
        except (KeyError, TypeError, ValueError, yaml.YAMLError) as exc:
            raise RecordingError(f"{f}: no readable T_BS ({exc})") from None

    def _ground_truth(self) -> Iterator[tuple]:
        name = self._gt_name()
        if self.gt_kind == "file":
            yield from self._ground_truth_file(name)
            return
        from lviq.trajectory import Trajectory

        width = 4 if self.gt_kind == "leica" else 8
        T_SB = None if self.ground_truth_T_BS is None else np.linalg.inv(self.ground_truth_T_BS)
        nan_q = np.full(4, np.nan)
        for r in _csv_rows(self.gt_file):
            try:
                t, v = _sec(r[0]), np.array([float(x) for x in r[1:width]])
            except (ValueError, IndexError):
                v = np.zeros(0)
            if len(v) < width - 1:
                self.report.undecodable += 1
                self.report.warn(f"{self.gt_file}: a row with fewer than {width} values skipped")
                continue
            self.report.topics[name].saw(t, t)
            if self.gt_kind == "leica":
                yield t, 2, GroundTruthPose(t, v[0:3], nan_q.copy(), "world", "leica0")
                continue
            pose = GroundTruthPose(t, v[0:3], v[[4, 5, 6, 3]], "world", "body")
            if T_SB is not None:  # the marker's pose -> the body's
                T = Trajectory(None, v[None, 0:3], v[None, [4, 5, 6, 3]]).matrices()[0] @ T_SB
                body = Trajectory.from_matrices(None, T[None])
                pose = GroundTruthPose(t, body.positions[0], body.quaternions[0], "world", "body")
            yield t, 2, pose

    def _ground_truth_file(self, name: str) -> Iterator[tuple]:
        from lviq.trajectory import TrajectoryFormatError, read_trajectory

        try:
            traj = read_trajectory(self.gt_file, "euroc" if self.gt_file.suffix == ".csv" else "tum")
        except (TrajectoryFormatError, ValueError) as exc:
            self.report.undecodable += 1
            self.report.warn(f"{self.gt_file}: ground truth not read ({exc})")
            return
        for t, p, q in zip(traj.stamps, traj.positions, traj.quaternions):
            self.report.topics[name].saw(t, t)
            yield float(t), 2, GroundTruthPose(float(t), p, q, "world", "body")

    def messages(self, progress: bool = False, count_all: bool = False) -> Iterator:
        streams = [self._imu()] + [self._images(c) for c in self.cams]
        if self.gt_file is not None:
            streams.append(self._ground_truth())
        pairer = StereoPairer(self.report, stereo=len(self.cams) == 2, tolerance=self.preset.stereo_tolerance,
                              window=self.window)
        pairer.info = {0: self.camera_info("cam0"), 1: self.camera_info("cam1")}
        try:
            for t, kind, item in heapq.merge(*streams, key=lambda x: (x[0], x[1])):
                if kind == 1:
                    yield from pairer.add(item[0], t, item[1])
                else:
                    yield item
        finally:
            pairer.finish()
