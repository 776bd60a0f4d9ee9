"""Deserialized messages out of a ROS 1 bag, a rosbag2 folder (sqlite3 or mcap) or a bare MCAP.

`MessageSource` wraps rosbags' AnyReader. When AnyReader cannot open a file or breaks while
reading it, the source says where (`truncation`) and, for ROS 1 and MCAP files, falls back on
the front-to-back scanners of salvage.py so every complete message before the damage is kept.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Optional

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from . import fixed_messages, livox, salvage
from .livox import livox_types
from .report import RecordingError, Truncation


@dataclass(frozen=True)
class Skipped:
    """Stands for a message counted but not deserialized; `stamp` is its header stamp, read
    from the bytes when its type begins with a std_msgs/Header (None otherwise)."""

    stamp: Optional[float] = None


SKIPPED = Skipped()


def fast_parser(fielddefs: dict, msgtype: str, cdr: bool):
    """raw -> message without rosbags, for the types whose layout is fixed (Livox CustomMsg:
    livox.py; Imu, JointState: fixed_messages.py) when the recording defines them as usual;
    None for every other type."""
    if msgtype in livox.LIVOX_TYPES:
        return (lambda raw: livox.parse_custom_msg(raw, cdr)) if livox.has_fixed_layout(fielddefs, msgtype) else None
    return fixed_messages.parser_for(fielddefs, msgtype, cdr)


def _deserialize(raw, msgtype: str, fast, deserialize):
    """A message from its bytes: by its fast parser when it has one, else (or when the parser
    cannot take the bytes: big-endian CDR, damage) by rosbags."""
    if fast is not None:
        try:
            return fast(raw)
        except ValueError:
            pass
    return deserialize(raw, msgtype)


def _starts_with_header(fielddefs: dict, msgtype: str) -> bool:
    try:
        first = fielddefs[msgtype][1][0]
        return first[0] == "header" and first[1][1] == "std_msgs/msg/Header"
    except (KeyError, IndexError, TypeError):
        return False


def _peek_stamp(raw, cdr: bool) -> Optional[float]:
    """The header stamp of a serialized message that begins with one: bytes 4..12 hold it in
    ROS 1 (after seq) and in little-endian CDR (after the encapsulation header)."""
    if len(raw) < 12 or (cdr and raw[1] != 1):
        return None
    sec, nsec = struct.unpack_from("<iI" if cdr else "<II", raw, 4)
    return sec + nsec * 1e-9


@dataclass
class TopicIndex:
    topic: str
    msgtype: str
    count: int  # from the index; -1 when unknown (salvaged file)


def storage_of(path: Path) -> str:
    if path.is_dir():
        if (path / "mav0").is_dir() or path.name == "mav0":
            return "euroc"
        if (path / "vectornav.txt").is_file():
            return "cear"
        if (path / "metadata.yaml").is_file():
            ids = [p.suffix for p in path.iterdir()]
            return "rosbag2-mcap" if ".mcap" in ids else "rosbag2-sqlite3"
        raise RecordingError(f"{path}: a folder that is neither a rosbag2 bag (no metadata.yaml), "
                             "an EuRoC ASL folder (no mav0/) nor a CEAR sequence (no vectornav.txt)")
    head = path.open("rb").read(13)
    if head.startswith(b"#ROSBAG V2.0"):
        return "ros1"
    if head.startswith(b"\x89MCAP0\r\n"):
        return "mcap"
    if head.startswith(b"SQLite format"):
        raise RecordingError(f"{path}: a rosbag2 .db3 file; open the bag's folder (with metadata.yaml) instead")
    hint = _trajectory_hint(path)
    raise RecordingError(f"{path}: unknown recording format (not a ROS 1 bag, MCAP, rosbag2 folder or EuRoC folder)"
                         + hint)


def _trajectory_hint(path: Path) -> str:
    """For a trajectory file given as a recording: say so, and what reads it."""
    try:
        from lviq.trajectory import detect_format, read_trajectory

        fmt = detect_format(path)
        read_trajectory(path, fmt)
    except (ImportError, ValueError, UnicodeDecodeError, OSError):  # TrajectoryFormatError is a ValueError
        return ""
    name = {"tum": "TUM", "kitti": "KITTI", "euroc": "EuRoC csv"}[fmt]
    return f"; it reads as a {name} trajectory: score it with `lviq eval`"


class MessageSource:
    def __init__(self, path: Path):
        self.path = path
        self.storage = storage_of(path)
        self.truncation: Optional[Truncation] = None
        self.topics: dict = {}  # topic -> TopicIndex
        self.start: Optional[float] = None
        self.end: Optional[float] = None
        self._reader: Optional[AnyReader] = None
        self._salvage_file: Optional[Path] = None
        try:
            reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
            reader.open()
        except Exception as exc:  # rosbags raises several types on damaged files
            self._open_salvage(exc)
            return
        self._reader = reader
        missing = {}
        for c in reader.connections:
            for pkg in ("livox_ros_driver", "livox_ros_driver2"):
                if c.msgtype == f"{pkg}/msg/CustomMsg" and c.msgtype not in reader.typestore.fielddefs:
                    missing.update(livox_types(pkg))
        if missing:
            reader.typestore.register(missing)
        for name, info in reader.topics.items():
            self.topics[name] = TopicIndex(name, info.msgtype or "?", info.msgcount)
        if reader.message_count:
            self.start, self.end = reader.start_time * 1e-9, reader.end_time * 1e-9

    def _salvage_target(self) -> Optional[Path]:
        """What the front-to-back scanners read: the file, the sqlite3 bag folder, or the .mcap
        inside a rosbag2-mcap folder."""
        if self.path.is_file() or self.storage == "rosbag2-sqlite3":
            return self.path
        return next(iter(sorted(self.path.glob("*.mcap"))), None)

    def _open_salvage(self, exc: Exception) -> None:
        target = self._salvage_target()
        if target is None:
            raise RecordingError(f"{self.path}: cannot be read ({exc})") from None
        self._salvage_file = target
        self.truncation = Truncation(f"unreadable as a whole ({exc}); read front to back")
        # one scan for the topic list, so a missing topic can name the ones that exist
        conns: dict = {}
        broken = salvage.Broken()
        counts: dict = {}
        for cid, t, _ in self._scan()(self._salvage_file, broken, conns):
            counts[cid] = counts.get(cid, 0) + 1
            self.start = t * 1e-9 if self.start is None else self.start
            self.end = t * 1e-9
        for cid, c in conns.items():
            if c.topic in self.topics:
                self.topics[c.topic].count += counts.get(cid, 0)
            else:
                self.topics[c.topic] = TopicIndex(c.topic, c.msgtype, counts.get(cid, 0))

    def _scan(self):
        return {"ros1": salvage.scan_ros1, "rosbag2-sqlite3": salvage.scan_sqlite}.get(self.storage, salvage.scan_mcap)

    def close(self) -> None:
        if self._reader is not None:
            self._reader.close()
            self._reader = None

    def messages(self, topics, count_only=()) -> Iterator[tuple]:
        """(topic, msgtype, log time s, message) in recording order, for the given topics; for
        the `count_only` topics the message is a `Skipped` (not deserialized)."""
        if self._reader is None:
            yield from self._salvaged(set(topics), set(count_only))
            return
        reader = self._reader
        conns = [c for c in reader.connections if c.topic in topics or c.topic in count_only]
        fast = {c.id: fast_parser(reader.typestore.fielddefs, c.msgtype, reader.is2) for c in conns}
        deserialize = reader.deserialize
        stamped = {c.id for c in conns if c.topic not in topics
                   and _starts_with_header(reader.typestore.fielddefs, c.msgtype)}
        log_t, last_ns, at_last = None, None, {}  # at_last: topic -> messages yielded at last_ns
        try:
            for conn, t, raw in reader.messages(connections=conns):
                log_t = t * 1e-9
                if t != last_ns:
                    last_ns, at_last = t, {}
                at_last[conn.topic] = at_last.get(conn.topic, 0) + 1
                if conn.topic not in topics:
                    stamp = _peek_stamp(raw, reader.is2) if conn.id in stamped else None
                    yield conn.topic, conn.msgtype, log_t, SKIPPED if stamp is None else Skipped(stamp)
                    continue
                try:
                    msg = _deserialize(raw, conn.msgtype, fast[conn.id], deserialize)
                except Exception:  # noqa: BLE001  a message its own definition cannot decode
                    yield conn.topic, conn.msgtype, log_t, None
                    continue
                yield conn.topic, conn.msgtype, log_t, msg
        except Exception as exc:  # noqa: BLE001  damaged data found by the index-based reader
            why = f"{type(exc).__name__}: {exc}"
            self.truncation = Truncation(why, None, log_t)
            self._salvage_file = self._salvage_target()
            if self._salvage_file is not None:  # the rest, front to back, up to the damage
                yield from self._salvaged(set(topics), set(count_only), (last_ns, at_last), why)

    def _salvaged(self, topics: set, count_only: set, after=(None, {}), why: str = "") -> Iterator[tuple]:
        """Messages by the front-to-back scanners. `after` = (t_ns, {topic: n}) skips what an
        index-based read already yielded: every message before t_ns and n per topic at t_ns."""
        from rosbags.typesys import get_typestore as _ts

        conns: dict = {}
        broken = salvage.Broken()
        scan = self._scan()
        store, known, fast = _ts(Stores.ROS1_NOETIC if self.storage == "ros1" else Stores.ROS2_HUMBLE), set(), {}
        deser = store.deserialize_ros1 if self.storage == "ros1" else store.deserialize_cdr
        last = None
        after_ns, at_after = after[0], dict(after[1])
        for cid, t, raw in scan(self._salvage_file, broken, conns):
            c = conns.get(cid)
            if after_ns is not None and c is not None and t <= after_ns:
                if t < after_ns or at_after.get(c.topic, 0) > 0:
                    at_after[c.topic] = at_after.get(c.topic, 0) - (t == after_ns)
                    continue
            if c is not None and c.topic in count_only and c.topic not in topics:
                yield c.topic, c.msgtype, t * 1e-9, SKIPPED
            if c is None or c.topic not in topics:
                continue
            if c.msgtype not in known:
                typs = {k: v for k, v in salvage.types_from_definitions([c]).items() if k not in store.fielddefs}
                for pkg in ("livox_ros_driver", "livox_ros_driver2"):
                    if c.msgtype.startswith(pkg + "/") and c.msgtype not in store.fielddefs and not typs:
                        typs = livox_types(pkg)
                if typs:
                    store.register(typs)
                known.add(c.msgtype)
            last = t * 1e-9
            if c.msgtype not in fast:
                fast[c.msgtype] = fast_parser(store.fielddefs, c.msgtype, self.storage != "ros1")
            try:
                msg = _deserialize(raw, c.msgtype, fast[c.msgtype], deser)
            except Exception:  # noqa: BLE001
                msg = None
            yield c.topic, c.msgtype, last, msg
        if why:
            reason = f"{why}; read on front to back: {broken.reason or 'no damage found after it'}"
        else:
            reason = broken.reason or "index unreadable"
        self.truncation = Truncation(reason, broken.offset, last if last is not None else self.truncation.time)
