"""Livox CustomMsg read straight from its bytes equals what rosbags deserializes, for ROS 1
(packed) and CDR (aligned) with every frame_id length modulo 8; damaged bytes are an error; a
recording whose own definition differs is still read, through rosbags."""

import numpy as np
import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

import lviq.datasets as ds
from datasets_fixtures import LIVOX_MSG, T0, Msgs, typestore, write_bag
from lviq.datasets import livox

FIELDS = ("offset_time", "x", "y", "z", "reflectivity", "tag", "line")


def _msg(m: Msgs, pkg: str, n: int, frame: str):
    rng = np.random.default_rng(n)
    msg = m.livox(T0 + 0.123456789, pkg, rng.normal(size=(n, 3)) * 10, rng.integers(0, 10**8, n),
                  rng.integers(0, 256, n))
    msg.header.frame_id = frame
    return msg


@pytest.mark.parametrize("storage", ["ros1", "cdr"])
def test_parse_equals_rosbags_deserialization(storage):
    ts = typestore("ros1" if storage == "ros1" else "sqlite3")
    pkg = "livox_ros_driver" if storage == "ros1" else "livox_ros_driver2"
    msgtype = f"{pkg}/msg/CustomMsg"
    ser = ts.serialize_ros1 if storage == "ros1" else ts.serialize_cdr
    deser = ts.deserialize_ros1 if storage == "ros1" else ts.deserialize_cdr
    assert livox.has_fixed_layout(ts.fielddefs, msgtype)
    m = Msgs(ts)
    for flen in range(9):  # every alignment of what follows frame_id
        for n in (0, 1, 2, 7):
            raw = ser(_msg(m, pkg, n, "f" * flen), msgtype)
            ref = deser(raw, msgtype)
            got = livox.parse_custom_msg(raw, cdr=storage == "cdr")
            assert got.header.frame_id == ref.header.frame_id and got.timebase == ref.timebase
            assert (got.header.stamp.sec, got.header.stamp.nanosec) == (ref.header.stamp.sec, ref.header.stamp.nanosec)
            assert len(got.points) == n
            for f in FIELDS:
                want = np.array([getattr(p, f) for p in ref.points], dtype=got.points.dtype[f])
                np.testing.assert_array_equal(got.points[f], want)
            if n:
                with pytest.raises(ValueError):
                    livox.parse_custom_msg(raw[:-4], cdr=storage == "cdr")


def test_a_different_definition_is_left_to_rosbags(tmp_path):
    point = "uint32 offset_time\nfloat32 x\nfloat32 y\nfloat32 z\nuint8 reflectivity\nuint8 tag\nuint8 line\nfloat32 extra\n"
    ts = get_typestore(Stores.ROS1_NOETIC)
    ts.register(get_types_from_msg(point, "livox_ros_driver/msg/CustomPoint"))
    ts.register(get_types_from_msg(LIVOX_MSG.format(pkg="livox_ros_driver"), "livox_ros_driver/msg/CustomMsg"))
    assert not livox.has_fixed_layout(ts.fielddefs, "livox_ros_driver/msg/CustomMsg")
    P, M = ts.types["livox_ros_driver/msg/CustomPoint"], ts.types["livox_ros_driver/msg/CustomMsg"]
    pts = [P(offset_time=i * 1000, x=1.0 + i, y=2.0, z=0.5, reflectivity=7, tag=0, line=i % 4, extra=0.0)
           for i in range(50)]
    msgs = []
    for k in range(2):
        t = T0 + 0.1 * k
        msgs.append(("/livox/lidar", "livox_ros_driver/msg/CustomMsg", t + 0.1,
                     M(header=Msgs(ts).header(t, "livox"), timebase=int(round(t * 1e9)), point_num=len(pts),
                       lidar_id=0, rsvd=np.zeros(3, np.uint8), points=pts)))
    path = write_bag(tmp_path / "custom", "ros1", ts, msgs)
    with ds.open(path) as rec:
        scans = [s for s in rec if isinstance(s, ds.LidarScan)]
    assert len(scans) == 2 and rec.report.undecodable == 0
    np.testing.assert_allclose(scans[0].points[:, 0], 1.0 + np.arange(50))
    np.testing.assert_allclose(scans[1].t_start + scans[1].times, T0 + 0.1 + np.arange(50) * 1e-6, atol=1e-7)


def test_big_endian_cdr_is_left_to_rosbags():
    from lviq.datasets.source import _deserialize, fast_parser

    ts = typestore("sqlite3")
    msgtype = "livox_ros_driver2/msg/CustomMsg"
    raw = ts.serialize_cdr(_msg(Msgs(ts), "livox_ros_driver2", 5, "livox"), msgtype, little_endian=False)
    with pytest.raises(ValueError, match="big-endian"):
        livox.parse_custom_msg(raw, cdr=True)
    fast = fast_parser(ts.fielddefs, msgtype, True)
    assert fast is not None
    msg = _deserialize(raw, msgtype, fast, ts.deserialize_cdr)
    assert len(msg.points) == 5 and msg.header.frame_id == "livox"
