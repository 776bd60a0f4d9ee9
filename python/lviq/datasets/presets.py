"""Presets: what a robot's or a dataset's recordings contain and how its sensors sit.

A preset is a YAML file shipped in `lviq/datasets/presets/` (or any path): topic names, robot
model, extrinsics, intrinsics, noise. For the simulator's recordings, `calibration.yaml` beside
the recording (schema in docs/recording_format.md) overrides the preset's values.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Dict, List, Literal, Optional, Union

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, ValidationError, field_validator

from .report import RecordingError

ROLES = ("imu", "lidar", "cam0", "cam1", "cam0_info", "cam1_info", "joints", "ground_truth")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


TopicChoice = Optional[Union[str, List[str]]]  # a topic, or candidates: the first one present is used


class Topics(_Strict):
    imu: TopicChoice = None
    lidar: TopicChoice = None
    cam0: TopicChoice = None
    cam1: TopicChoice = None
    cam0_info: TopicChoice = None
    cam1_info: TopicChoice = None
    joints: TopicChoice = None
    ground_truth: TopicChoice = None

    def candidates(self, role: str) -> list:
        v = getattr(self, role)
        return [] if v is None else [v] if isinstance(v, str) else list(v)


class Robot(_Strict):
    name: str = ""
    urdf: Optional[str] = None  # file name, resolved against the robots search path
    base_link: str = "base"
    imu_link: str = "imu_link"
    feet: List[str] = []
    joints: List[str] = []  # the model's actuated joints, in the model's order
    joint_aliases: Dict[str, str] = {}  # recording's joint name -> model's joint name


class Camera(_Strict):
    width: int
    height: int
    intrinsics: List[float]  # fx, fy, cx, cy
    distortion_model: str = "plumb_bob"
    distortion: List[float] = []

    @field_validator("intrinsics")
    @classmethod
    def _four(cls, v):
        if len(v) != 4:
            raise ValueError("intrinsics are [fx, fy, cx, cy]")
        return v


def _check_transform(v):
    if v is None:
        return v
    T = np.asarray(v, dtype=np.float64)
    if T.shape != (4, 4) or not np.allclose(T[3], [0, 0, 0, 1]):
        raise ValueError("a transform is a 4x4 row-major matrix with last row 0 0 0 1")
    R = T[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-5) or np.linalg.det(R) < 0:
        raise ValueError("the rotation block of a transform must be orthonormal, det +1")
    return T.tolist()


class Extrinsics(_Strict):
    """`T_a_b` maps points from frame b to frame a: p_a = T_a_b p_b."""

    T_imu_lidar: Optional[List[List[float]]] = None
    T_imu_cam0: Optional[List[List[float]]] = None
    T_imu_cam1: Optional[List[List[float]]] = None

    @field_validator("T_imu_lidar", "T_imu_cam0", "T_imu_cam1")
    @classmethod
    def _transform(cls, v):
        return _check_transform(v)


class Noise(_Strict):
    imu_rate_hz: Optional[float] = None
    accel_noise_density: Optional[float] = None  # m/s^2/sqrt(Hz)
    gyro_noise_density: Optional[float] = None  # rad/s/sqrt(Hz)
    accel_random_walk: Optional[float] = None  # m/s^3/sqrt(Hz)
    gyro_random_walk: Optional[float] = None  # rad/s^2/sqrt(Hz)
    gravity: float = 9.81
    joint_position_noise: Optional[float] = None  # rad
    joint_velocity_noise: Optional[float] = None  # rad/s
    # m/s: how fast a planted foot's kinematic point may move (rolling, flex); legs.stance_velocity_sigma
    stance_velocity_sigma: Optional[float] = None


class Lidar(_Strict):
    model: Optional[str] = None
    header_stamp: Literal["start", "end"] = "start"  # used only when a cloud has no per-point time


class Preset(_Strict):
    name: str
    description: str = ""
    provenance: str = ""  # where the topic names and values come from
    topics: Topics = Topics()
    robot: Robot = Robot()
    extrinsics: Extrinsics = Extrinsics()
    cameras: Dict[str, Camera] = {}  # cam0, cam1
    noise: Noise = Noise()
    lidar: Lidar = Lidar()
    ground_truth_frames: Optional[List[str]] = None  # [parent, child] when ground truth is tf
    stereo_tolerance: float = 2e-3  # s between a left and a right stamp of one pair
    # role -> s added to that role's stamps, for sensors not on the recording's common clock
    # (CEAR: every sensor's offset to the event camera's clock, the ground truth's); bags only
    time_offsets: Dict[str, float] = {}

    @field_validator("time_offsets")
    @classmethod
    def _roles(cls, v):
        unknown = sorted(set(v) - set(ROLES))
        if unknown:
            raise ValueError(f"time_offsets for unknown roles {unknown}; roles are {', '.join(ROLES)}")
        return v

    def with_calibration(self, calibration: dict, source: str = "calibration.yaml") -> "Preset":
        """This preset with the values of a simulator calibration.yaml (docs/recording_format.md)."""
        data = self.model_dump()
        try:
            robot = calibration.get("robot") or {}
            data["robot"].update({k: robot[k] for k in ("name", "urdf", "base_link", "imu_link", "feet") if k in robot})
            imu = calibration.get("imu") or {}
            noise = data["noise"]
            if "rate_hz" in imu:
                noise["imu_rate_hz"] = imu["rate_hz"]
            for k in ("accel_noise_density", "gyro_noise_density", "accel_random_walk", "gyro_random_walk", "gravity"):
                if k in imu:
                    noise[k] = imu[k]
            joints = calibration.get("joints") or {}
            for k in ("position_noise", "velocity_noise"):
                if k in joints:
                    noise["joint_" + k] = joints[k]
            lidar = calibration.get("lidar") or {}
            if "model" in lidar:
                data["lidar"]["model"] = lidar["model"]
            if "T_imu_lidar" in lidar:
                data["extrinsics"]["T_imu_lidar"] = lidar["T_imu_lidar"]
            for cam, c in (calibration.get("cameras") or {}).items():
                if "T_imu_cam" in c:
                    data["extrinsics"][f"T_imu_{cam}"] = c["T_imu_cam"]
                data["cameras"][cam] = {k: c[k] for k in ("width", "height", "intrinsics", "distortion_model",
                                                          "distortion") if k in c}
            return Preset.model_validate(data)
        except (ValidationError, AttributeError, TypeError) as exc:
            raise RecordingError(f"{source}: not a valid calibration ({_first_error(exc)})") from None


def _first_error(exc: Exception) -> str:
    if isinstance(exc, ValidationError):
        e = exc.errors()[0]
        return f"{'.'.join(str(p) for p in e['loc'])}: {e['msg']}"
    return str(exc)


def available_presets() -> list:
    folder = resources.files("lviq.datasets") / "presets"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml"))


def load_preset(name_or_path) -> Preset:
    """A shipped preset by name (`go1`, `euroc`, ...) or a preset YAML file by path."""
    if isinstance(name_or_path, Preset):
        return name_or_path
    path = Path(str(name_or_path))
    if path.suffix in (".yaml", ".yml") and path.is_file():
        text, source = path.read_text(encoding="utf-8"), str(path)
    else:
        res = resources.files("lviq.datasets") / "presets" / f"{name_or_path}.yaml"
        if not res.is_file():
            raise RecordingError(f"unknown preset {str(name_or_path)!r}; shipped presets: "
                                 f"{', '.join(available_presets())} (or give a preset .yaml path)")
        text, source = res.read_text(encoding="utf-8"), f"preset {name_or_path}"
    try:
        return Preset.model_validate(yaml.safe_load(text))
    except (ValidationError, yaml.YAMLError) as exc:
        raise RecordingError(f"{source}: invalid preset ({_first_error(exc)})") from None


def calibration_beside(recording: Path) -> Optional[Path]:
    """The simulator's calibration.yaml inside a recording folder, or next to the recording."""
    places = ([recording] if recording.is_dir() else []) + [recording.parent]
    return next((f / "calibration.yaml" for f in places if (f / "calibration.yaml").is_file()), None)


def resolve_preset(preset, recording: Path) -> tuple:
    """(preset or None, calibration path used or None)."""
    p = load_preset(preset) if preset is not None else None
    calib = calibration_beside(recording)
    if calib is None:
        return p, None
    try:
        data = yaml.safe_load(calib.read_text(encoding="utf-8")) or {}
    except yaml.YAMLError as exc:
        raise RecordingError(f"{calib}: not valid YAML ({exc})") from None
    if not isinstance(data, dict):
        raise RecordingError(f"{calib}: not a calibration mapping")
    if p is None:
        name = (data.get("robot") or {}).get("name")
        p = load_preset(name) if name in available_presets() else Preset(name=name or "calibration")
    return p.with_calibration(data, str(calib)), calib
