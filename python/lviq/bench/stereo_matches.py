"""The stereo tracker's left-to-right matches for each KLT window (docs/viko_time.md "The KLT window").

On the EuRoC fragment (real images, real distortion) against the calibration: how many features
are matched in the right image, how many of those lie behind the rig (non-positive disparity
after rectification) and the vertical disparity's median and p95 after rectification:

    python -m lviq.bench.stereo_matches [--data ../shared/data/euroc_v101_micro] [--windows 21,17]

On a simulator recording against the simulator's own depth: every `--every`-th frame between
`--from` and `--to` s (scenario time) is rendered again as a depth image, each matched feature's
left pixel is put at that depth, projected into the right camera, and the right match's x error
is taken; its median, as px and as a share of the disparity, is the matches' disparity bias:

    python -m lviq.bench.stereo_matches --recording ~/.cache/lviq/sim/corridor_trot --from 40 --to 52
        [--windows 21,24,17] [--every 10]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Dict, List

import numpy as np

from lviq import vision
from lviq.bench.vision import DEFAULT_DATA


def tracker_for(rig: vision.StereoRig, window: int) -> vision.StereoFeatureTracker:
    options = vision.FeatureTrackerOptions()
    options.window_size = window
    return vision.StereoFeatureTracker(rig.left, rig.right, rig.T_left_right, options)


def _K(camera) -> np.ndarray:
    fx, fy, cx, cy = camera.intrinsics
    return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])


def rectifier(rig: vision.StereoRig):
    """pixels (N, 2), right? -> undistorted pixels of the rectified pair (cv2.stereoRectify)."""
    import cv2

    T_right_left = np.linalg.inv(rig.T_left_right)
    K1, K2 = _K(rig.left), _K(rig.right)
    D1, D2 = np.array(rig.left.distortion), np.array(rig.right.distortion)
    size = (rig.left.width, rig.left.height)
    R1, R2, P1, P2 = cv2.stereoRectify(K1, D1, K2, D2, size, T_right_left[:3, :3].copy(),
                                       T_right_left[:3, 3].reshape(3, 1).copy())[:4]
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-12)

    def rectify(px: np.ndarray, right: bool) -> np.ndarray:
        K, D, R, P = (K2, D2, R2, P2) if right else (K1, D1, R1, P1)
        return cv2.undistortPoints(px.reshape(-1, 1, 2).astype(np.float64), K, D, None, R, P, criteria).reshape(-1, 2)

    return rectify


def euroc_matches(data: Path, window: int) -> Dict[str, float]:
    import lviq.datasets as ds

    with ds.open(data) as rec:
        frames = [m for m in rec if isinstance(m, ds.StereoFrame)]
        rig = vision.stereo_rig_from_preset(rec.preset)
    rectify, tracker = rectifier(rig), tracker_for(rig, window)
    matched = behind = 0
    dy: List[np.ndarray] = []
    for f in frames:
        t = tracker.track(f.t, f.left, f.right)
        ok = t["has_right"]
        left, right = rectify(t["left_pixels"][ok], False), rectify(t["right_pixels"][ok], True)
        matched += int(ok.sum())
        behind += int((left[:, 0] - right[:, 0] <= 0).sum())
        dy.append(np.abs(left[:, 1] - right[:, 1]))
    d = np.concatenate(dy)
    return {"frames": len(frames), "matched": matched, "behind": behind,
            "dy_median": float(np.median(d)), "dy_p95": float(np.percentile(d, 95))}


def rendered_depth_bias(recording_dir: Path, t_from: float, t_to: float, windows: List[int],
                        every: int = 10) -> Dict[int, Dict[str, float]]:
    """Per window: matches compared, median right-x error (px) and disparity error (‰)."""
    import lviq.datasets as ds
    from lviq.sim import Plan
    from lviq.sim.camera import StereoCamera, render_fovy_deg
    from lviq.sim.robot import NOMINAL_Q
    from lviq.sim.scene import Scene

    plan = Plan.from_scenario(recording_dir / "scenario.yaml")
    sc = plan.scenario
    with ds.open(recording_dir / "recording.mcap") as rec:
        rig = vision.stereo_rig_from_preset(rec.preset)
        frames = [m for m in rec if isinstance(m, ds.StereoFrame) and t_from <= m.t - sc.t0 <= t_to]
    if not frames:
        raise ValueError(f"no stereo frame between {t_from} and {t_to} s")
    scene = Scene.build(sc, plan.rig, plan.path.xy, render_fovy_deg(sc.cameras, plan.rig))
    camera = StereoCamera(scene, sc.cameras, sc.lighting, plan.rig, sc.seed, noise=False)
    try:
        # the legs at their standing posture: they do not reach into the cameras' view
        depths = {k: camera.render_depth(plan.body.transforms(f.t - sc.t0), NOMINAL_Q)
                  for k, f in enumerate(frames) if k % every == every // 2}
    finally:
        camera.close()
    T_right_left = np.linalg.inv(rig.T_left_right)
    R, t = T_right_left[:3, :3], T_right_left[:3, 3]
    f_px = rig.left.intrinsics[0]
    out = {}
    for window in windows:
        tracker = tracker_for(rig, window)
        errors, relative = [], []
        for k, f in enumerate(frames):
            tr = tracker.track(f.t, f.left, f.right)
            if k not in depths:
                continue
            ok = np.isfinite(tr["right_normalized"][:, 0])
            for (u, v), xl, xr in zip(tr["left_pixels"][ok], tr["left_normalized"][ok], tr["right_normalized"][ok]):
                z = depths[k][int(round(v)), int(round(u))]
                if not 0.2 < z < 30.0:  # the sky, or too close to judge
                    continue
                q = R @ (z * np.array([xl[0], xl[1], 1.0])) + t
                error = f_px * (xr[0] - q[0] / q[2])
                errors.append(error)
                relative.append(-error / (f_px * (xl[0] - q[0] / q[2])))
        out[window] = {"matches": len(errors), "x_error_px": float(np.median(errors)),
                       "disparity_error_permil": 1e3 * float(np.median(relative))}
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA, help="the EuRoC fragment")
    parser.add_argument("--recording", type=Path, help="a simulator scenario folder instead")
    parser.add_argument("--from", dest="t_from", type=float, default=0.0, help="scenario time (s)")
    parser.add_argument("--to", dest="t_to", type=float, default=10.0, help="scenario time (s)")
    parser.add_argument("--every", type=int, default=10, help="render every N-th frame's depth")
    parser.add_argument("--windows", default="21,17", help="KLT windows (px), comma-separated")
    args = parser.parse_args(argv)
    try:
        windows = [int(w) for w in args.windows.split(",")]
    except ValueError:
        print(f"bench stereo_matches: --windows takes integers, got {args.windows!r}", file=sys.stderr)
        return 2
    if min(windows) < 3 or args.every < 1:
        print("bench stereo_matches: windows must be >= 3 px and --every >= 1", file=sys.stderr)
        return 2
    if args.recording is not None:
        if not (args.recording / "scenario.yaml").is_file():
            print(f"bench stereo_matches: {args.recording} is not a simulator scenario folder", file=sys.stderr)
            return 1
        try:
            result = rendered_depth_bias(args.recording, args.t_from, args.t_to, windows, args.every)
        except ValueError as exc:
            print(f"bench stereo_matches: {exc}", file=sys.stderr)
            return 1
        print(f"{args.recording}, {args.t_from:g}-{args.t_to:g} s, every {args.every}th frame against the rendered depth")
        for w, r in result.items():
            print(f"window {w}: {r['matches']} matches, right-x error median {r['x_error_px']:+.4f} px, "
                  f"disparity {r['disparity_error_permil']:+.2f} permil")
        return 0
    if not (args.data / "mav0").is_dir():
        print(f"bench stereo_matches: no EuRoC fragment at {args.data}", file=sys.stderr)
        return 1
    print(f"{args.data}: left-to-right matches after rectification")
    for w in windows:
        r = euroc_matches(args.data, w)
        print(f"window {w}: {r['matched']} matches in {r['frames']} frames, {r['behind']} behind the rig, "
              f"vertical disparity median {r['dy_median']:.3f} px, p95 {r['dy_p95']:.3f} px")
    return 0


if __name__ == "__main__":
    sys.exit(main())
