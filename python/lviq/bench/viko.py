"""Per-frame time of the VIKO module on the EuRoC frames: front end (stereo tracking), depth
consistency (SEEDS + NDT cells + factors), window solve and covariance.

VIO runs over the 20 stereo pairs of ../shared/data/euroc_v101_micro with their real IMU from the
static initialisation, `--repeats` times. EuRoC has no LiDAR: depth consistency gets the synthetic
16-beam room of `lviq.bench.vision` (`--scans` sweeps), placed in the world at the camera. Prints
median and p95 over the frames that were solved.

    python -m lviq.bench.viko [--data DIR] [--repeats 3] [--scans 3]

With `--recording DIR` (a simulator scenario such as ~/.cache/lviq/sim/campus_trot) it runs
instead a whole-estimator mode on DIR/recording.mcap fed from memory (`run_mode_from_memory`:
the reader does not compete for the cores) and prints the per-frame split of the VIKO steps
from the health record, the CPU seconds per recording second, the feeding's realtime factor and
the ATE aligned on the first `--align-seconds` and on all poses (a span in seconds is fair to
modes of any pose rate; docs/viko_time.md "Stopping rule"):

    python -m lviq.bench.viko --recording ~/.cache/lviq/sim/campus_trot [--mode full]
        [--max-seconds S] [--set viko.function_tolerance=1e-6 ...]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from lviq import viko
from lviq.bench.table import ALIGN_SECONDS, score_spans
from lviq.bench.vision import DEFAULT_DATA, T_CAM_LIDAR, percentiles, synthetic_scans


def on_recording(recording: Path, mode: str, max_seconds, overrides, align_seconds: float) -> int:
    """The per-frame VIKO split of an estimator run on a recording (module docstring)."""
    import os

    from lviq.bench.child_run import run_mode_from_memory
    from lviq.trajectory import read_tum

    if not (recording / "recording.mcap").is_file():
        print(f"bench viko: no recording.mcap in {recording}", file=sys.stderr)
        return 1
    load0 = os.getloadavg()[0]
    run = run_mode_from_memory(recording, mode, max_seconds, tuple(overrides))
    load1 = os.getloadavg()[0]
    solved = [k for k, u in enumerate(run.health.get("viko_updated", [])) if u == 1]
    def col(name):
        values = np.asarray(run.health.get(name, []))[solved]
        return list(values[np.isfinite(values)])
    print(f"viko bench: {recording.name} mode {mode}, {run.recording_seconds:.1f} s recorded, {len(solved)} frames "
          f"solved, 1-min load {load0:.1f} -> {load1:.1f}")
    for label, name in [("front end (worker thread)", "viko_front_end"),
                        ("superpixels (worker thread)", "viko_superpixels"), ("depth consistency", "viko_depth"),
                        ("solve + covariance + slide", "viko_solve")]:
        if run.timings.get(name):
            print(f"  {label:34s} {percentiles(run.timings[name])}")
    for label, name in [("window solve (incl. outlier gate)", "solve_ms"), ("  of which Ceres' setup", "solve_setup_ms"),
                        ("  of which Jacobians", "solve_jacobian_ms"), ("  of which linear solves", "solve_linear_ms"),
                        ("covariance", "covariance_ms"), ("slide", "slide_ms")]:
        if col(name):
            print(f"  {label:34s} {percentiles(col(name))}")
    if col("solve_iterations"):
        # the mean too: the iterations are the machine-independent share of the solve's time
        print(f"  median {np.median(col('solve_iterations')):.0f} iterations (mean "
              f"{np.mean(col('solve_iterations')):.2f}), "
              f"{np.median(col('window_features')):.0f} window features per frame")
    if col("solve_linear_solves"):
        # steps computed, taken or not: the steps a solve discards show here, not in its iterations
        print(f"  mean {np.mean(col('solve_linear_solves')):.2f} linear solves per frame")
    print(f"  CPU {run.cpu_seconds / run.recording_seconds:.2f} s per recording s, "
          f"realtime {run.realtime_factor:.2f}x (fed from memory)")
    gt_path = recording / "groundtruth.tum"
    if gt_path.is_file():
        first, every = score_spans(run.trajectory(), read_tum(gt_path), align_seconds)
        for label, score in [(f"first {align_seconds:g} s aligned", first), ("all poses aligned", every)]:
            print(f"  ATE {label:24s} {1e3 * score.ate_rmse_m:.2f} mm")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--scans", type=int, default=3)
    parser.add_argument("--recording", type=Path, help="a simulator scenario directory (see above)")
    parser.add_argument("--mode", default="full")
    parser.add_argument("--max-seconds", type=float, default=None)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="config override")
    parser.add_argument("--align-seconds", type=float, default=ALIGN_SECONDS)
    args = parser.parse_args(argv)
    if args.recording is not None:
        return on_recording(args.recording.expanduser(), args.mode, args.max_seconds, args.set, args.align_seconds)
    if not (args.data / "mav0" / "cam0" / "data.csv").is_file():
        print(f"bench viko: skipped, no EuRoC fragment at {args.data}")
        return 0
    from lviq._core.state import StateIndex as I
    from lviq.imu import StaticInitializer

    frames, rig, noise, (t, gyro, accel) = viko.load_stereo_inertial(args.data)
    init = StaticInitializer()
    if init.add_batch(t, gyro, accel) < 0:
        print("bench viko: no still interval in the IMU", file=sys.stderr)
        return 1
    x0 = init.result.initial_state()
    P0 = init.result.initial_covariance(accel_bias_std=0.1, gyro_bias_std=1e-3, yaw_std=0.0)
    P0[I.V:I.V + 3, I.V:I.V + 3] = np.eye(3) * 1e-4
    T_world_cam = x0.pose() @ rig.T_imu_left
    cam_points = (T_CAM_LIDAR[:3, :3] @ synthetic_scans(args.scans).T).T
    world_points = cam_points @ T_world_cam[:3, :3].T + T_world_cam[:3, 3]
    config = viko.VikoConfig()
    config.use_depth_consistency = True
    rows, drift, updated = [], [], 0
    for _ in range(args.repeats):
        run = viko.run_vio(frames, t, gyro, accel, rig, noise, x0, P0, config, lidar_world=world_points)
        rows += [h for h, u in zip(run.health, run.updated) if u]
        updated += int(run.updated.sum())
        drift.append(np.linalg.norm(run.p - run.p[0], axis=1).max())
    def col(name):
        return [h[name] for h in rows]
    print(f"viko bench: {len(frames)} EuRoC stereo pairs x {args.repeats}, window {config.window_size}, "
          f"{updated} frames solved, max drift {100 * max(drift):.2f} cm")
    print(f"  front end (track stereo pair)      {percentiles(col('front_end_ms'))}")
    print(f"  superpixels (SEEDS, in track)      {percentiles(col('superpixels_ms'))}")
    print(f"  depth consistency (NDT + factors)  {percentiles(col('depth_ms'))}   "
          f"{len(world_points)} points, {np.mean(col('depth_factors')):.0f} factors/frame")
    print(f"  window solve (incl. outlier gate)  {percentiles(col('solve_ms'))}   "
          f"{np.mean(col('solve_iterations')):.1f} iterations, {np.mean(col('window_features')):.0f} features "
          f"(+{np.mean(col('pending_features')):.0f} pending)")
    print(f"    of which Ceres' setup            {percentiles(col('solve_setup_ms'))}")
    print(f"    of which Jacobians               {percentiles(col('solve_jacobian_ms'))}")
    print(f"    of which linear solves           {percentiles(col('solve_linear_ms'))}")
    print(f"  covariance (Schur complement)      {percentiles(col('covariance_ms'))}")
    print(f"  slide (marginalise or drop)        {percentiles(col('slide_ms'))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
