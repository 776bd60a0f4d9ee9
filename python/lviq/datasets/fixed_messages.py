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
_U32, _TIME = struct.Struct("<I"), struct.Struct("<iI")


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


def _body(raw, cdr: bool) -> memoryview:
    """The bytes after CDR's encapsulation header (which must say little-endian), or ROS 1's."""
    buf = memoryview(raw).cast("B")
    if not cdr:
        return buf
    if len(buf) < 4 or buf[0] != 0 or buf[1] != 1:
        raise ValueError("not little-endian CDR")
    return buf[4:]


# CDR aligns each value to its size, counted from the start of the body; ROS 1 packs.
def _string(buf: memoryview, pos: int, cdr: bool) -> tuple:
    """(a string's bytes, the position after it); CDR's terminating NUL must be there."""
    if cdr:
        pos = (pos + 3) & -4
    (n,) = _U32.unpack_from(buf, pos)
    start, end = pos + 4, pos + 4 + n
    if end > len(buf) or (cdr and (n < 1 or buf[end - 1] != 0)):
        raise ValueError("bad string")
    return bytes(buf[start:end - 1 if cdr else end]), end


def _header(buf: memoryview, cdr: bool) -> tuple:
    if cdr:
        sec, nanosec = _TIME.unpack_from(buf, 0)
        frame, pos = _string(buf, 8, cdr)
    else:  # after a uint32 seq
        sec, nanosec = _TIME.unpack_from(buf, 4)
        frame, pos = _string(buf, 12, cdr)
    return Header(Stamp(sec, nanosec), frame.decode()), pos


def _float64s(buf: memoryview, pos: int, cdr: bool) -> tuple:
    """(a float64[] as a view of the bytes, the position after it)."""
    if cdr:
        pos = (pos + 3) & -4
    (n,) = _U32.unpack_from(buf, pos)
    pos += 4
    if n and cdr:
        pos = (pos + 7) & -8
    if pos + 8 * n > len(buf):
        raise ValueError("float64 sequence past the end")
    return np.frombuffer(buf, dtype=np.float64, count=n, offset=pos), pos + 8 * n


def _check_size(buf: memoryview, pos: int, cdr: bool) -> None:
    """rosbags' own size checks: ROS 1 exact; CDR at most 3 bytes of padding after."""
    left = len(buf) - pos
    if left > 3 or (left != 0 and not cdr):
        raise ValueError("message size mismatch")


def parse_imu(raw, cdr: bool) -> ImuReading:
    try:
        buf = _body(raw, cdr)
        header, pos = _header(buf, cdr)
        if cdr:
            pos = (pos + 7) & -8
        v = _IMU_TAIL.unpack_from(buf, pos)
        _check_size(buf, pos + _IMU_TAIL.size, cdr)
    except struct.error as exc:
        raise ValueError(f"Imu too short: {exc}") from None
    return ImuReading(header, np.array(v[13:16]), np.array(v[25:28]))


class _NameList:
    """The last name list read, as (alignment phase, its bytes, tuple): a robot sends the same
    list in every message, and the same bytes at the same phase parse to the same list."""

    last: tuple = (-1, b"", ())


def _names(buf: memoryview, start: int, cdr: bool) -> tuple:
    phase, key, names = _NameList.last
    if start % 4 == phase and buf[start:start + len(key)] == key:
        return names, start + len(key)
    pos = (start + 3) & -4 if cdr else start
    (n,) = _U32.unpack_from(buf, pos)
    pos += 4
    out = []
    for _ in range(n):
        name, pos = _string(buf, pos, cdr)
        out.append(name.decode())
    names = tuple(out)
    _NameList.last = (start % 4, bytes(buf[start:pos]), names)
    return names, pos


def parse_joint_state(raw, cdr: bool) -> JointReading:
    try:
        buf = _body(raw, cdr)
        header, pos = _header(buf, cdr)
        name, pos = _names(buf, pos, cdr)
        position, pos = _float64s(buf, pos, cdr)
        velocity, pos = _float64s(buf, pos, cdr)
        effort, pos = _float64s(buf, pos, cdr)
        _check_size(buf, pos, cdr)
    except struct.error as exc:
        raise ValueError(f"JointState too short: {exc}") from None
    return JointReading(header, name, position, velocity, effort)
