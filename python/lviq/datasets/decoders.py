"""Deserialized ROS messages -> measurements: IMU, joints, ground truth.

Works on the objects rosbags deserializes, for ROS 1 and ROS 2 alike (rosbags gives both the
same `header.stamp.sec/nanosec`). LiDAR lives in pointcloud.py, images in images.py.
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from .fixed_messages import ImuReading
from .measurements import GroundTruthPose, ImuSample, JointState
from .report import ReadReport

# the message types each role reads: roles.ROLE_TYPES


def stamp_of(msg) -> Optional[float]:
    """The header stamp in s (a tf message's: its first transform's); None without a header."""
    header = getattr(msg, "header", None)
    if header is None:
        transforms = getattr(msg, "transforms", None)
        if not transforms:
            return None
        header = transforms[0].header
    return header.stamp.sec + header.stamp.nanosec * 1e-9


def _vec(v) -> np.ndarray:
    return np.array([v.x, v.y, v.z], dtype=np.float64)


def _quat(q) -> np.ndarray:
    return np.array([q.x, q.y, q.z, q.w], dtype=np.float64)


def decode_imu(msg, t: float) -> ImuSample:
    if isinstance(msg, ImuReading):  # fixed_messages.py: gyro and accel already (3,) arrays
        return ImuSample(t, msg.angular_velocity, msg.linear_acceleration, msg.header.frame_id)
    return ImuSample(t, _vec(msg.angular_velocity), _vec(msg.linear_acceleration), msg.header.frame_id)


def has_motor_state(msgtype_fields: Sequence[str]) -> bool:
    """unitree_legged_msgs LowState/HighState carry the joints as motorState[]."""
    return "motorState" in msgtype_fields


class JointMatcher:
    """Puts JointState messages into the robot model's joint order, matching by name.

    `model` is the model's joint names in order (None: keep the message's names and order);
    `aliases` maps a recording's joint names to the model's (e.g. CEAR's FR_abduct -> FR_hip_joint).
    A model joint the recording lacks is NaN and is reported once in `report.missing_joints`.
    """

    def __init__(self, model: Optional[Sequence[str]], report: ReadReport, aliases: Optional[dict] = None):
        self.model = list(model) if model else None
        self.aliases = dict(aliases or {})
        self.report = report
        self._index_cache: dict = {}

    def _index(self, names: tuple) -> tuple:
        """(gather index into the message's arrays, arrays' least length, any joint missing),
        worked out once per name list: index -1 is a model joint the message lacks."""
        if names not in self._index_cache:
            where = {self.aliases.get(n, n): i for i, n in enumerate(names)}
            idx = np.array([where.get(j, -1) for j in self.model], dtype=np.int64)
            missing = [j for j, i in zip(self.model, idx) if i < 0]
            for j in missing:
                if j not in self.report.missing_joints:
                    self.report.missing_joints.append(j)
            if missing:
                self.report.warn(f"joint states lack {len(missing)} of the model's {len(self.model)} joints "
                                 f"({', '.join(missing)}); present: {', '.join(names)}")
            self._index_cache[names] = (idx, int(idx.max(initial=-1)) + 1, bool(missing))
        return self._index_cache[names]

    @staticmethod
    def _pick(values, index: tuple) -> Optional[np.ndarray]:
        """The model's joints out of one of a message's arrays (NaN for a missing joint); None
        when the array is empty or too short for the names."""
        idx, needed, missing = index
        values = np.asarray(values, dtype=np.float64)
        if values.size == 0 or len(values) < needed:
            return None
        if not missing:
            return values[idx]
        return np.append(values, np.nan)[np.where(idx < 0, len(values), idx)]

    def decode(self, msg, t: float) -> JointState:
        names = tuple(msg.name)
        if self.model is None:
            arr = lambda v: np.asarray(v, dtype=np.float64) if len(v) else None  # noqa: E731
            return JointState(t, list(names), arr(msg.position), arr(msg.velocity), arr(msg.effort))
        idx = self._index(names)
        pos = self._pick(msg.position, idx)
        if pos is None:
            pos = np.full(len(self.model), np.nan)
        return JointState(t, list(self.model), pos, self._pick(msg.velocity, idx), self._pick(msg.effort, idx))

    def decode_motor_state(self, msg, t: float) -> JointState:
        """Unitree motorState[]: motors 0..11 are FR, FL, RR, RL x (hip, thigh, calf), which is
        the model order of the Unitree presets' `robot.joints`."""
        motors = list(msg.motorState)
        n = len(self.model) if self.model else min(12, len(motors))
        names = self.model or [f"motor_{i}" for i in range(n)]
        get = lambda attr: np.array([getattr(m, attr) for m in motors[:n]], dtype=np.float64)  # noqa: E731
        return JointState(t, list(names), get("q"), get("dq"), get("tauEst"))


class PoseDecoder:
    """Ground truth from PoseStamped, PoseWithCovarianceStamped, TransformStamped, Odometry or tf;
    PointStamped (EuRoC's /leica/position: the prism) is position only, its quaternion NaN.

    For tf, `frames` = (parent, child) picks the transform; without it the first transform seen
    on the topic picks the pair, and the report says which.
    """

    def __init__(self, topic: str, report: ReadReport, frames: Optional[Sequence[str]] = None):
        self.topic, self.report = topic, report
        self.frames = tuple(frames) if frames else None

    def decode(self, msg, msgtype: str, t: float) -> list:
        if msgtype == "tf2_msgs/msg/TFMessage":
            out = []
            for tr in msg.transforms:
                pair = (tr.header.frame_id.lstrip("/"), tr.child_frame_id.lstrip("/"))
                if self.frames is None:
                    self.frames = pair
                    self.report.warn(f"{self.topic}: ground truth from tf {pair[0]} -> {pair[1]} "
                                     "(the first transform seen; set ground_truth_frames to choose)")
                if pair == self.frames:
                    out.append(self._tf(tr))
            return out
        if msgtype == "geometry_msgs/msg/TransformStamped":
            return [self._tf(msg)]
        if msgtype == "geometry_msgs/msg/PointStamped":
            return [GroundTruthPose(t, _vec(msg.point), np.full(4, np.nan), msg.header.frame_id, "point")]
        pose = msg.pose.pose if msgtype in ("nav_msgs/msg/Odometry",
                                            "geometry_msgs/msg/PoseWithCovarianceStamped") else msg.pose
        child = getattr(msg, "child_frame_id", "")
        return [GroundTruthPose(t, _vec(pose.position), _quat(pose.orientation), msg.header.frame_id, child)]

    @staticmethod
    def all_transforms(msg) -> list:
        return [PoseDecoder._tf(tr) for tr in msg.transforms]

    @staticmethod
    def _tf(tr) -> GroundTruthPose:
        t = tr.header.stamp.sec + tr.header.stamp.nanosec * 1e-9
        return GroundTruthPose(t, _vec(tr.transform.translation), _quat(tr.transform.rotation),
                               tr.header.frame_id, tr.child_frame_id)
