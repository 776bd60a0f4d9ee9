"""Imu and JointState read straight from their bytes (fixed_messages.py) equal what rosbags
deserializes from the same bytes, for ROS 1 and CDR and every frame_id alignment; bytes they
cannot take are an error (left to rosbags); a recording read with them gives the same
measurements as one read by rosbags alone; a recording's own, different definition is not
parsed by them."""

import dataclasses

import numpy as np
import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

import lviq.datasets as ds
from datasets_fixtures import GO1_JOINTS, T0, Msgs, typestore, write_bag
from lviq.datasets import fixed_messages as fm
from lviq.datasets import source

STORES = {"ros1": "ros1", "cdr": "sqlite3"}


def _serde(storage):
    ts = typestore(STORES[storage])
    cdr = storage == "cdr"
    if cdr:
        return ts, cdr, ts.serialize_cdr, ts.deserialize_cdr
    return ts, cdr, ts.serialize_ros1, ts.deserialize_ros1


def _same_header(got, ref):
    assert (got.header.stamp.sec, got.header.stamp.nanosec, got.header.frame_id) == \
        (ref.header.stamp.sec, ref.header.stamp.nanosec, ref.header.frame_id)


def _exact(a, b):
    assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("storage", ["ros1", "cdr"])
def test_imu_equals_rosbags(storage):
    ts, cdr, ser, deser = _serde(storage)
    assert fm.parser_for(ts.fielddefs, fm.IMU, cdr) is not None
    m, rng = Msgs(ts), np.random.default_rng(1)
    for flen in range(9):  # every alignment of the float64 that follow frame_id
        msg = m.imu(T0 + 0.123456789 * flen, rng.normal(size=3), rng.normal(size=3))
        msg.header.frame_id = "é" * (flen // 2) + "f" * (flen % 2)
        msg.orientation_covariance = rng.normal(size=9)
        raw = bytes(ser(msg, fm.IMU))
        ref, got = deser(raw, fm.IMU), fm.parse_imu(raw, cdr)
        _same_header(got, ref)
        for name in ("angular_velocity", "linear_acceleration"):
            v = getattr(ref, name)
            _exact(getattr(got, name), np.array([v.x, v.y, v.z]))
        for bad in (raw[:-1], raw[:20], raw + b"\0" * 4):
            with pytest.raises(ValueError):
                fm.parse_imu(bad, cdr)
    if cdr:
        with pytest.raises(ValueError):  # big-endian CDR: rosbags' business
            fm.parse_imu(b"\0\0" + raw[2:], cdr)


@pytest.mark.parametrize("storage", ["ros1", "cdr"])
def test_joint_state_equals_rosbags(storage):
    ts, cdr, ser, deser = _serde(storage)
    assert fm.parser_for(ts.fielddefs, fm.JOINT_STATE, cdr) is not None
    m, rng = Msgs(ts), np.random.default_rng(2)
    cases = [(GO1_JOINTS, 12, 12, 0), (GO1_JOINTS, 12, 12, 0), (GO1_JOINTS[::-1], 12, 0, 12), ([], 0, 0, 0),
             (["a", "bc", "def", "ghij"], 4, 3, 5), (["a", "bc", "def", "ghij"], 4, 3, 5), (GO1_JOINTS, 12, 12, 0)]
    for flen in range(5):  # the name list and float64 lists at every alignment
        for names, n_pos, n_vel, n_eff in cases:  # repeated lists: parsed again or reused, same result
            msg = m.joints(T0 + flen, names, rng.normal(size=n_pos), rng.normal(size=n_vel))
            msg.effort = rng.normal(size=n_eff)
            msg.header.frame_id = "b" * flen
            raw = bytes(ser(msg, fm.JOINT_STATE))
            ref, got = deser(raw, fm.JOINT_STATE), fm.parse_joint_state(raw, cdr)
            _same_header(got, ref)
            assert got.name == tuple(ref.name)
            for f in ("position", "velocity", "effort"):
                _exact(getattr(got, f), getattr(ref, f))
            for bad in (raw[:-1], raw + b"\0" * 4):
                with pytest.raises(ValueError):
                    fm.parse_joint_state(bad, cdr)


def test_a_different_definition_is_not_parsed_here():
    ts = get_typestore(Stores.ROS2_HUMBLE)
    assert fm.parser_for(ts.fielddefs, "geometry_msgs/msg/PoseStamped", True) is None  # not a type of its
    other = get_typestore(Stores.ROS2_HUMBLE)
    other.fielddefs = dict(other.fielddefs)
    other.fielddefs.update(get_types_from_msg("std_msgs/Header header\nstring[] name\nfloat32[] position\n"
                                              "float64[] velocity\nfloat64[] effort\n", "sensor_msgs/msg/JointState"))
    assert fm.parser_for(other.fielddefs, fm.JOINT_STATE, True) is None
    assert fm.parser_for(ts.fielddefs, fm.JOINT_STATE, False) is None  # a ROS 1 header has a seq


def _stream(path):
    with ds.open(path, preset="go1") as rec:
        out = [dataclasses.astuple(x) if not isinstance(x, ds.LidarScan) else x for x in rec]
        return out, rec.report.counters()


@pytest.mark.parametrize("storage", ["ros1", "sqlite3", "mcap"])
def test_a_recording_reads_the_same_without_them(tmp_path, storage, monkeypatch):
    ts = typestore(storage)
    m, rng = Msgs(ts), np.random.default_rng(3)
    msgs = []
    for i in range(40):
        t = T0 + i * 0.005
        msgs.append(("/imu/data", fm.IMU, t, m.imu(t, rng.normal(size=3), rng.normal(size=3))))
        msgs.append(("/joint_states", fm.JOINT_STATE, t + 1e-4,
                     m.joints(t, GO1_JOINTS[:11] if i == 7 else GO1_JOINTS, rng.normal(size=11 if i == 7 else 12),
                              rng.normal(size=12))))
    path = write_bag(tmp_path / storage, storage, ts, msgs)
    parsed = []
    for name in ("parse_imu", "parse_joint_state"):
        real = getattr(fm, name)
        monkeypatch.setattr(fm, name, lambda raw, cdr, real=real: parsed.append(real) or real(raw, cdr))
    fast, fast_counts = _stream(path)
    assert len(parsed) == 80  # every message went through them
    monkeypatch.setattr(source, "fast_parser", lambda *a: None)
    slow, slow_counts = _stream(path)
    assert len(fast) == len(slow) == 80 and fast_counts == slow_counts
    for a, b in zip(fast, slow):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            if isinstance(x, np.ndarray):
                np.testing.assert_array_equal(x, y)
                assert x.dtype == y.dtype
            else:
                assert x == y
