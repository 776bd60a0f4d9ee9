"""The filter's state along a simulator recording, against the calibration and the ground truth
(docs/viko_time.md "The KLT window").

Feeds DIR/recording.mcap through `Pipeline.process` and reads `Estimator.state()` every
`--every` recording seconds: the left camera's extrinsic against the calibration (translation in
mm, rotation in millidegrees), the stereo baseline against the calibration's (‰), the
accelerometer bias, and the velocity's error against the ground truth's (central differences of
its positions over ±50 ms) with the filter's σ; then the mean velocity error per 10 s. The
central difference smooths the gait's bounce, so the vertical error says more about that
smoothing than about the filter; the horizontal components are the ones to read. Last, at the
end of every 10 s, the position's error (the estimate's displacement since the first reading
against the ground truth's) beside the filter's position σ. Read it along the direction of
travel: the world frame's tilt and yaw from the start (which the filter's σ of a position does not
hold, the map being built in that frame) turn distance walked into error across it, e.g. 0.2° of
pitch over 4 m into 14 mm of height.

    python -m lviq.bench.state_trace --recording ~/.cache/lviq/sim/corridor_trot [--mode full]
        [--every 5] [--set viko.klt_window=24 ...]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import List

import numpy as np
import yaml

GT_HALF_SPAN_S = 0.05


def rotation_angle_mdeg(R: np.ndarray) -> float:
    from lviq.geometry import so3

    return float(np.rad2deg(np.linalg.norm(so3.log(R))) * 1e3)


def trace(recording_dir: Path, mode: str, every: float, overrides=()) -> List[dict]:
    from lviq.bench.child_run import mode_pipeline
    from lviq.state import StateIndex
    from lviq.trajectory import read_tum

    velocity = slice(StateIndex.V, StateIndex.V + 3)
    position = slice(StateIndex.P, StateIndex.P + 3)

    cameras = yaml.safe_load((recording_dir / "calibration.yaml").read_text())["cameras"]
    T0, T1 = (np.array(cameras[c]["T_imu_cam"]) for c in ("cam0", "cam1"))
    baseline0 = np.linalg.norm((np.linalg.inv(T0) @ T1)[:3, 3])
    gt = read_tum(recording_dir / "groundtruth.tum")

    def gt_position(t: float) -> np.ndarray:
        return np.array([np.interp(t, gt.stamps, gt.positions[:, k]) for k in range(3)])

    def gt_velocity(t: float) -> np.ndarray:
        p = [gt_position(s) for s in (t - GT_HALF_SPAN_S, t + GT_HALF_SPAN_S)]
        return (p[1] - p[0]) / (2 * GT_HALF_SPAN_S)

    recording, pipe = mode_pipeline(recording_dir, mode, None, tuple(overrides))
    rows, next_t = [], None
    with pipe.open_recording(recording, ground_truth=False) as rec:
        for m in rec.messages():
            pipe.process(m)
            if not pipe.estimator.initialized:
                continue
            if next_t is None:
                next_t = m.t
            if m.t < next_t:
                continue
            next_t += every
            s = pipe.estimator.state()
            T = s["T_imu_cam0"]
            error = s["velocity"] - gt_velocity(s["t"])
            sigma = np.sqrt(np.diag(s["covariance"][velocity, velocity]))
            position_error = s["position"] - gt_position(s["t"])
            position_sigma = np.sqrt(np.diag(s["covariance"][position, position]))
            rows.append({"t": s["t"], "extrinsic_mm": (T[:3, 3] - T0[:3, 3]) * 1e3,
                         "extrinsic_mdeg": rotation_angle_mdeg(T0[:3, :3].T @ T[:3, :3]),
                         "baseline_permil": 1e3 * (np.linalg.norm((np.linalg.inv(T) @ s["T_imu_cam1"])[:3, 3]) / baseline0 - 1),
                         "accel_bias_mm_s2": s["accel_bias"] * 1e3, "velocity_error": error, "velocity_sigma": sigma,
                         "position_error": position_error, "position_sigma": position_sigma})
    pipe.finish()
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--recording", type=Path, required=True, help="a simulator scenario folder")
    parser.add_argument("--mode", default="full")
    parser.add_argument("--every", type=float, default=5.0, help="recording seconds between readings")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="config override")
    args = parser.parse_args(argv)
    if not all((args.recording / f).is_file() for f in ("recording.mcap", "calibration.yaml", "groundtruth.tum")):
        print(f"bench state_trace: {args.recording} needs recording.mcap, calibration.yaml and groundtruth.tum",
              file=sys.stderr)
        return 1
    if not args.every > 0:
        print("bench state_trace: --every must be positive", file=sys.stderr)
        return 2
    from lviq.pipeline import ConfigError, build_config

    try:
        build_config(args.recording / "recording.mcap", mode=args.mode, overrides=tuple(args.set))
    except ConfigError as exc:
        print(f"bench state_trace: {exc}", file=sys.stderr)
        return 2
    rows = trace(args.recording, args.mode, args.every, args.set)
    if not rows:
        print("bench state_trace: the estimator never initialised", file=sys.stderr)
        return 1
    t0 = rows[0]["t"]
    print(f"{args.recording}, mode {args.mode}" + (f", {' '.join(args.set)}" if args.set else ""))
    print("    t s | extrinsic dx dy dz mm, rot mdeg | baseline permil | accel bias x y z mm/s2 | v error x y z mm/s")
    for r in rows:
        print(f"  {r['t'] - t0:5.1f} | " + " ".join(f"{v:+6.2f}" for v in r["extrinsic_mm"]) + f" {r['extrinsic_mdeg']:6.1f}"
              f" | {r['baseline_permil']:+6.2f} | " + " ".join(f"{v:+6.1f}" for v in r["accel_bias_mm_s2"])
              + " | " + " ".join(f"{1e3 * v:+6.1f}" for v in r["velocity_error"]))
    t = np.array([r["t"] - t0 for r in rows])
    e = np.array([r["velocity_error"] for r in rows]) * 1e3
    sigma = np.median(np.array([r["velocity_sigma"] for r in rows]), axis=0) * 1e3
    print(f"  velocity error RMS x y z {np.sqrt((e ** 2).mean(0)).round(1)} mm/s, median sigma {sigma.round(1)} mm/s")
    # the readings of each 10 s with any (indices), for the velocity's and the position's lines
    windows = [(a, w) for a in range(0, int(t[-1]) + 1, 10) if len(w := np.flatnonzero((t >= a) & (t < a + 10)))]
    for a, w in windows:
        print(f"  {a:3d}-{a + 10:3d} s: mean velocity error x {e[w, 0].mean():+5.1f} y {e[w, 1].mean():+5.1f} "
              f"z {e[w, 2].mean():+5.1f} mm/s ({len(w)} readings)")
    # The displacement since the first reading against the ground truth's, beside the filter's
    # position σ: an error many σ wide says the estimate is surer along that axis than it is right
    # (docs/viko_time.md "The corridor's axis and the weight of the images").
    p = np.array([r["position_error"] for r in rows]) * 1e3
    p -= p[0]
    ps = np.array([r["position_sigma"] for r in rows]) * 1e3
    for a, w in windows:
        k = w[-1]
        print(f"  {a:3d}-{a + 10:3d} s: position error since the first reading x {p[k, 0]:+6.1f} y {p[k, 1]:+6.1f} "
              f"z {p[k, 2]:+6.1f} mm at {t[k]:5.1f} s, sigma x {ps[k, 0]:5.1f} y {ps[k, 1]:5.1f} z {ps[k, 2]:5.1f} mm")
    if len(rows) > 1:  # the first reading is the origin of the displacement
        print(f"  position error over sigma, largest x y z {(np.abs(p[1:]) / ps[1:]).max(0).round(1)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
