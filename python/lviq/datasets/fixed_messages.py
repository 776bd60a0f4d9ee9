"""sensor_msgs/Imu and sensor_msgs/JointState straight from their serialized bytes.

IMU (400 Hz) and joint states (500 Hz) are most of a legged recording's messages, and rosbags
builds each one as nested Python objects (header, stamp, vectors, covariances, one str per
joint name) that the decoders then take apart again. Both layouts are fixed by their
definitions: a header whose length depends only on frame_id, then 37 float64 (Imu), or a
string list and three float64 lists (JointState). `parser_for` returns a parser for a
connection only when the recording's own definition of the type is the standard one; bytes a
parser cannot take (big-endian CDR, damage, invalid text) raise ValueError and are left to
rosbags. tests/datasets/test_fixed_messages.py checks both parsers against rosbags' result for
the same bytes (ROS 1 and CDR, every frame_id alignment).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from functools import lru_cache
from typing import Callable, Optional

import numpy as np
from rosbags.typesys import Stores, get_typestore

IMU, JOINT_STATE = "sensor_msgs/msg/Imu", "sensor_msgs/msg/JointState"
_IMU_TAIL = struct.Struct("<37d")  # orientation, its covariance, gyro, its covariance, accel, its covariance
_U32 = struct.Struct("<I")


@dataclass
class Stamp:
    sec: int
    nanosec: int


@dataclass
class Header:
    stamp: Stamp
    frame_id: str


@dataclass
class ImuReading:
    """What the decoders read of an Imu: its header, gyro and accelerometer (3,) float64."""

    header: Header
    angular_velocity: np.ndarray
    linear_acceleration: np.ndarray


@dataclass
class JointReading:
    """A JointState: `name` a tuple; position, velocity, effort float64 views of the bytes
    (as rosbags gives them)."""

    header: Header
    name: tuple
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


def _flat(fielddefs: dict, msgtype: str) -> tuple:
    """A type's definition with every nested type expanded: ((field, kind, ...), ...)."""
    out = []
    for name, (node, arg) in fielddefs[msgtype][1]:
        if node.name == "NAME":
            out.append((name, _flat(fielddefs, arg)))
        elif node.name == "BASE":
            out.append((name, arg[0]))
        else:  # ARRAY / SEQUENCE of (node, arg), length
            (sub, subarg), length = arg
            inner = _flat(fielddefs, subarg) if sub.name == "NAME" else subarg[0]
            out.append((name, node.name, inner, length))
    return tuple(out)


@lru_cache(maxsize=None)
def _standard(msgtype: str, ros1: bool) -> tuple:
    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    return _flat(store.fielddefs, msgtype)


def parser_for(fielddefs: dict, msgtype: str, cdr: bool) -> Optional[Callable]:
    """raw bytes -> reading, for a type this module knows whose definition is the standard one."""
    parse = {IMU: parse_imu, JOINT_STATE: parse_joint_state}.get(msgtype)
    try:
        if parse is None or _flat(fielddefs, msgtype) != _standard(msgtype, not cdr):
            return None
    except (KeyError, ValueError, TypeError, AttributeError):
        return None
    return lambda raw: parse(raw, cdr)


class _Cursor:
    """Reads a message body front to back, aligning as CDR does (relative to the body)."""

    def __init__(self, raw, cdr: bool):
        buf = memoryview(raw).cast("B")
        if cdr and (len(buf) < 4 or buf[0] != 0 or buf[1] != 1):
            raise ValueError("not little-endian CDR")
        self.buf, self.cdr = (buf[4:], True) if cdr else (buf, False)
        self.pos = 0

    def align(self, n: int) -> None:
        if self.cdr:
            self.pos = (self.pos + n - 1) & -n

    def u32(self) -> int:
        self.align(4)
        (v,) = _U32.unpack_from(self.buf, self.pos)
        self.pos += 4
        return v

    def raw_string(self) -> bytes:
        """A string's bytes (without CDR's terminating NUL, which must be there)."""
        n = self.u32()
        start, end = self.pos, self.pos + n
        if end > len(self.buf) or (self.cdr and (n < 1 or self.buf[end - 1] != 0)):
            raise ValueError("bad string")
        self.pos = end
        return bytes(self.buf[start:end - 1 if self.cdr else end])

    def header(self) -> Header:
        if not self.cdr:
            self.u32()  # seq
        sec, nanosec = struct.unpack_from("<iI", self.buf, self.pos)
        self.pos += 8
        return Header(Stamp(sec, nanosec), self.raw_string().decode())

    def float64s(self) -> np.ndarray:
        n = self.u32()
        if n:
            self.align(8)
        if self.pos + 8 * n > len(self.buf):
            raise ValueError("float64 sequence past the end")
        v = np.frombuffer(self.buf, dtype=np.float64, count=n, offset=self.pos)
        self.pos += 8 * n
        return v

    def done(self) -> None:
        """rosbags' own size checks: ROS 1 exact; CDR at most 3 bytes of padding after."""
        left = len(self.buf) - self.pos
        if left > 3 or (left != 0 and not self.cdr):
            raise ValueError("message size mismatch")


def parse_imu(raw, cdr: bool) -> ImuReading:
    try:
        c = _Cursor(raw, cdr)
        header = c.header()
        c.align(8)
        v = _IMU_TAIL.unpack_from(c.buf, c.pos)
        c.pos += _IMU_TAIL.size
        c.done()
    except struct.error as exc:
        raise ValueError(f"Imu too short: {exc}") from None
    return ImuReading(header, np.array(v[13:16]), np.array(v[25:28]))


class _NameList:
    """The last name list read, as (alignment phase, its bytes, tuple): a robot sends the same
    list in every message, and the same bytes at the same phase parse to the same list."""

    last: tuple = (-1, b"", ())


def _names(c: _Cursor) -> tuple:
    start = c.pos
    phase, key, names = _NameList.last
    if start % 4 == phase and c.buf[start:start + len(key)] == key:
        c.pos = start + len(key)
        return names
    names = tuple(c.raw_string().decode() for _ in range(c.u32()))
    _NameList.last = (start % 4, bytes(c.buf[start:c.pos]), names)
    return names


def parse_joint_state(raw, cdr: bool) -> JointReading:
    try:
        c = _Cursor(raw, cdr)
        header = c.header()
        name = _names(c)
        position, velocity, effort = c.float64s(), c.float64s(), c.float64s()
        c.done()
    except struct.error as exc:
        raise ValueError(f"JointState too short: {exc}") from None
    return JointReading(header, name, position, velocity, effort)
