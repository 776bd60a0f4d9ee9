"""Two settings of the VIKO front end's tracker side by side on the same stereo frames.

Both trackers take each frame in turn, the order alternating from frame to frame (A then B,
B then A), so a machine whose speed swings within minutes slows both alike; each call's time
is the process's CPU time (OpenCV's worker threads included). Prints the median and mean CPU
per frame of each, their ratio, and the features each tracked.

    python -m lviq.bench.tracker_ab --recording ~/.cache/lviq/sim/campus_trot --frames 400 \\
        --b klt_max_iterations=10 --b klt_epsilon=0.03
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import List

import numpy as np

from lviq import vision


def tracker_options(settings: List[str]) -> vision.FeatureTrackerOptions:
    """`name=value` items over the defaults; an unknown name or a value that is no number is a
    ValueError naming what exists."""
    options = vision.FeatureTrackerOptions()
    for item in settings:
        name, sep, text = item.partition("=")
        known = sorted(n for n in dir(options) if not n.startswith("_"))
        if not sep or name not in known:
            raise ValueError(f"{item!r}: expected NAME=VALUE with NAME one of {', '.join(known)}")
        current = getattr(options, name)
        if isinstance(current, bool):
            if text.lower() not in ("true", "false", "1", "0"):
                raise ValueError(f"{item!r}: {text!r} is not true or false")
            value = text.lower() in ("true", "1")
        else:
            try:
                value = type(current)(text)
            except ValueError:
                raise ValueError(f"{item!r}: {text!r} is not {'an integer' if isinstance(current, int) else 'a number'}") from None
        setattr(options, name, value)
    return options


def stereo_frames(recording: Path, count: int) -> tuple:
    """(the first `count` stereo frames, the recording's stereo rig); a simulator folder stands
    for the recording.mcap in it."""
    import lviq.datasets as ds

    if (recording / "recording.mcap").is_file():
        recording = recording / "recording.mcap"
    frames = []
    off = {role: None for role in ("imu", "joints", "lidar", "ground_truth")}  # only the images are wanted
    with ds.open(recording, topics=off) as rec:
        rig = vision.stereo_rig_from_preset(rec.preset)
        for m in rec:
            if isinstance(m, ds.StereoFrame) and m.right is not None:
                frames.append(m)
                if len(frames) >= count:
                    break
    return frames, rig


def side_by_side(frames: list, rig, a: vision.FeatureTrackerOptions, b: vision.FeatureTrackerOptions) -> dict:
    """CPU ms per frame (arrays) and features tracked per frame of trackers with options a, b."""
    trackers = [vision.StereoFeatureTracker(rig.left, rig.right, rig.T_left_right, o) for o in (a, b)]
    cpu: list = [[], []]
    features: list = [[], []]
    for k, frame in enumerate(frames):
        for which in ((0, 1) if k % 2 == 0 else (1, 0)):
            c0 = time.process_time()
            out = trackers[which].track(frame.t, frame.left, frame.right)
            cpu[which].append(1e3 * (time.process_time() - c0))
            features[which].append(len(out["ids"]))
    return {"cpu_ms": [np.array(c) for c in cpu], "features": [np.array(f) for f in features]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--recording", type=Path, required=True, help="a recording with a stereo camera (or a simulator folder)")
    parser.add_argument("--frames", type=int, default=400)
    parser.add_argument("--a", action="append", default=[], metavar="NAME=VALUE", help="setting A (default: the defaults)")
    parser.add_argument("--b", action="append", default=[], metavar="NAME=VALUE", help="setting B")
    args = parser.parse_args(argv)
    try:
        a, b = tracker_options(args.a), tracker_options(args.b)
        frames, rig = stereo_frames(args.recording, args.frames)
    except Exception as exc:  # noqa: BLE001  a user error: one line, no traceback
        print(f"bench tracker_ab: {exc}", file=sys.stderr)
        return 2
    if not frames:
        print(f"bench tracker_ab: {args.recording} has no stereo frames", file=sys.stderr)
        return 1
    r = side_by_side(frames, rig, a, b)
    for name, settings, cpu, n in zip("AB", (args.a, args.b), r["cpu_ms"], r["features"]):
        label = ", ".join(settings) or "defaults"
        print(f"{name} ({label}): CPU median {np.median(cpu):6.2f} ms, mean {cpu.mean():6.2f} ms per frame; "
              f"{n.mean():.1f} features per frame")
    print(f"B/A: {r['cpu_ms'][1].mean() / r['cpu_ms'][0].mean():.3f} of the CPU (means), "
          f"{len(frames)} frames of {args.recording}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
