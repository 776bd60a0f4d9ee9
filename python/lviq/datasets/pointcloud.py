"""LiDAR messages -> `LidarScan`: sensor_msgs/PointCloud2 in any field layout, Livox CustomMsg.

Drivers disagree on everything but x, y, z: the per-point time is called `time`, `t`,
`timestamp` or `offset_time`; it is in s, ms, us or ns; relative to the header stamp (which may
be the scan's start or its end) or absolute. `PointLayout` detects all of that once per topic
from the first non-empty cloud and says what it found (`describe()`), so a wrong guess is visible.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from .decoders import stamp_of
from .livox import LivoxCloud, point_dtype
from .measurements import LidarScan
from .report import ReadReport

# sensor_msgs/PointField datatypes
_DTYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
TIME_FIELDS = ("time", "t", "timestamp", "offset_time")
INTENSITY_FIELDS = ("intensity", "reflectivity", "i")
RING_FIELDS = ("ring", "channel", "line")
_UNITS = ((1.0, "s"), (1e-3, "ms"), (1e-6, "us"), (1e-9, "ns"))


def cloud_array(msg) -> np.ndarray:
    """The points of a PointCloud2 as a numpy structured array (one record per point)."""
    order = ">" if msg.is_bigendian else "<"
    names, formats, offsets = [], [], []
    for f in msg.fields:
        if f.datatype not in _DTYPES or f.name in names:
            continue
        names.append(f.name)
        base = order + _DTYPES[f.datatype]
        formats.append(base if f.count <= 1 else (base, (f.count,)))
        offsets.append(f.offset)
    dtype = np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": msg.point_step})
    data = np.asarray(msg.data, dtype=np.uint8)
    n_rows, width = msg.height, msg.width
    if n_rows * width == 0 or len(data) < n_rows * msg.row_step:
        return np.zeros(0, dtype=dtype)
    rows = data[: n_rows * msg.row_step].reshape(n_rows, msg.row_step)[:, : width * msg.point_step]
    return np.ascontiguousarray(rows).view(dtype).reshape(-1)


def xyz_of(arr: np.ndarray) -> np.ndarray:
    """(N, 3) float64 coordinates of a structured point array (one copy, column by column)."""
    xyz = np.empty((len(arr), 3), dtype=np.float64)
    for k, name in enumerate("xyz"):
        xyz[:, k] = arr[name]
    return xyz


@dataclass
class PointLayout:
    """What the fields of one LiDAR topic mean; fixed at the first non-empty cloud."""

    fields: tuple
    xyz_type: str
    intensity: Optional[str]
    ring: Optional[str]
    time: Optional[str]
    unit: float = 1.0  # seconds per unit of the time field
    unit_name: str = "s"
    absolute: bool = False
    header_is: str = "start"  # relative times: the header stamp is the scan's start or end
    derived: str = ""  # how times were made when the cloud has none
    unit_guessed: bool = False

    def describe(self) -> str:
        parts = [f"x,y,z {self.xyz_type}"]
        parts += [f"intensity '{self.intensity}'"] if self.intensity else ["no intensity"]
        parts += [f"ring '{self.ring}'"] if self.ring else ["no ring"]
        if self.time:
            conv = "absolute" if self.absolute else f"relative to the header stamp (header = scan {self.header_is})"
            guess = " (unit guessed from the field type: the scan is too short to tell)" if self.unit_guessed else ""
            parts.append(f"per-point time '{self.time}' in {self.unit_name}, {conv}{guess}")
        else:
            parts.append(f"NO per-point time: {self.derived}")
        return "; ".join(parts)


def detect_layout(arr: np.ndarray, header_t: float, xyz_type: str) -> PointLayout:
    names = arr.dtype.names
    pick = lambda options: next((n for n in options if n in names), None)  # noqa: E731
    layout = PointLayout(tuple(names), xyz_type, pick(INTENSITY_FIELDS), pick(RING_FIELDS), pick(TIME_FIELDS))
    if layout.time is None:
        return layout
    v = arr[layout.time].astype(np.float64)
    v = v[np.isfinite(v)]
    if len(v) == 0:
        layout.time = None
        return layout
    mid, span = float(np.median(v)), float(v.max() - v.min())
    for unit, name in _UNITS:  # absolute: values near the header's time, spanning one scan
        if abs(mid * unit - header_t) < 1.0 and mid * unit > 2.0 and span * unit <= 2.0:
            layout.unit, layout.unit_name, layout.absolute = unit, name, True
            return layout
    # A spinning or Livox scan lasts 5 ms .. 2 s: exactly one unit puts the span in that range.
    fits = [(u, n) for u, n in _UNITS if 5e-3 <= span * u <= 2.0]
    if fits:
        layout.unit, layout.unit_name = fits[0]
    else:  # degenerate span: fall back on what drivers of that type use
        is_int = arr.dtype[layout.time].kind in "iu"
        layout.unit, layout.unit_name = (1e-9, "ns") if is_int else (1.0, "s")
        layout.unit_guessed = True
    if v.max() * layout.unit <= 1e-4 and v.min() < 0:
        layout.header_is = "end"
    return layout


def _azimuth_times(points: np.ndarray, ring: Optional[np.ndarray], period: float) -> tuple:
    """Per-point time of a spinning sensor from the azimuth swept since the scan's first point,
    in firing order (per ring when rings are known). Returns (times, description)."""
    yaw = np.arctan2(points[:, 1], points[:, 0])
    swept = np.zeros(len(points))
    groups = [np.flatnonzero(ring == r) for r in np.unique(ring)] if ring is not None else [np.arange(len(points))]
    steps = []
    for idx in groups:
        if len(idx) > 1:
            u = np.unwrap(yaw[idx])
            steps.append(np.sign(np.median(np.diff(u))))
    direction = -1.0 if steps and np.mean(steps) < 0 else 1.0  # Velodyne spins clockwise: yaw falls
    for idx in groups:
        if len(idx):
            u = np.unwrap(yaw[idx]) * direction
            swept[idx] = u - u[0]
    frac = np.clip(swept / (2 * np.pi), 0.0, 1.0)
    sense = "clockwise" if direction < 0 else "counter-clockwise"
    return frac * period, f"derived from azimuth ({sense}, period {period:.3f} s, header = scan start)"


class PointCloudDecoder:
    """Decodes one topic's PointCloud2 messages, keeping the layout detected on the first."""

    def __init__(self, topic: str, report: ReadReport, period: float = 0.1):
        self.topic, self.report, self.period = topic, report, period
        self.layout: Optional[PointLayout] = None
        self._last_header: Optional[float] = None

    def _update_period(self, header_t: float) -> None:
        if self._last_header is not None and 0.0 < header_t - self._last_header < 2.0:
            self.period = 0.9 * self.period + 0.1 * (header_t - self._last_header)
        self._last_header = header_t

    def decode(self, msg) -> Optional[LidarScan]:
        header_t = stamp_of(msg)
        arr = cloud_array(msg)
        names = arr.dtype.names or ()
        if not {"x", "y", "z"} <= set(names):
            self.report.undecodable += 1
            self.report.warn(f"{self.topic}: PointCloud2 without x, y, z fields ({', '.join(names)})")
            return None
        xyz = xyz_of(arr)
        self._update_period(header_t)
        return self._scan(arr, xyz, header_t, msg.header.frame_id, arr.dtype["x"].name)

    def _scan(self, arr, xyz, header_t, frame, xyz_type) -> Optional[LidarScan]:
        # per column: numpy's reductions along a 3-wide axis cost more than the rest of a scan
        x, y, z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
        finite = np.isfinite(x) & np.isfinite(y) & np.isfinite(z)
        zero = finite & (x == 0) & (y == 0) & (z == 0)
        keep = finite & ~zero
        kept = int(np.count_nonzero(keep))
        self.report.dropped_nan_points += len(xyz) - int(np.count_nonzero(finite))
        self.report.dropped_zero_points += int(np.count_nonzero(zero))
        if kept == 0:
            self.report.empty_scans += 1
            return None
        every = kept == len(xyz)
        if not every:
            xyz = xyz[keep]
        field = (lambda name: arr[name]) if every else (lambda name: arr[name][keep])  # noqa: E731
        if self.layout is None or self.layout.fields != arr.dtype.names:
            self.layout = detect_layout(arr if every else arr[keep], header_t, xyz_type)
            self.report.point_layouts[self.topic] = self.layout.describe()
        lay = self.layout
        ring = field(lay.ring).astype(np.uint16) if lay.ring else None
        intensity = field(lay.intensity).astype(np.float32) if lay.intensity else None
        if lay.time:
            v = field(lay.time).astype(np.float64) * lay.unit
            abs_t = v if lay.absolute else header_t + v
            t_start = float(abs_t.min())
            times = abs_t - t_start
        else:
            spinning = ring is not None or np.ptp(np.arctan2(xyz[:, 1], xyz[:, 0])) > 1.5 * np.pi
            if spinning:
                times, lay.derived = _azimuth_times(xyz, ring, self.period)
            else:
                times, lay.derived = np.zeros(len(xyz)), "none derived (not a spinning sensor): all points at the header stamp"
            self.report.point_layouts[self.topic] = lay.describe()
            t_start = header_t
        return LidarScan(t_start, t_start + float(times.max()), xyz, times, intensity, ring, frame)

    def decode_livox(self, msg) -> Optional[LidarScan]:
        """livox_ros_driver(2)/CustomMsg: offset_time (ns) relative to timebase (ns, absolute).
        `msg` is a `livox.LivoxCloud` (points already one array) or a deserialized message."""
        if isinstance(msg, LivoxCloud):
            arr = msg.points
        else:  # a recording's own, different definition: one Python object per point
            pts = msg.points
            arr = np.zeros(len(pts), dtype=point_dtype(19))
            for name in arr.dtype.names:
                arr[name] = np.fromiter((getattr(p, name) for p in pts), dtype=np.float64, count=len(pts))
        base = msg.timebase * 1e-9 if msg.timebase else stamp_of(msg)
        xyz = xyz_of(arr)
        if self.layout is None:
            self.layout = PointLayout(arr.dtype.names, "float32", "reflectivity", "line", "offset_time",
                                      1e-9, "ns", False, "start")
            self.report.point_layouts[self.topic] = ("Livox CustomMsg; " + self.layout.describe()
                                                     .replace("the header stamp", "timebase"))
        return self._scan(arr, xyz, base, msg.header.frame_id, "float32")
