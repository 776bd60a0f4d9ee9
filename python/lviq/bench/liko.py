"""The LIKO figures of issue #6 on the simulator's long recordings, each run in its own process.

campus_trot: time per scan of LIKO (preprocess, update, map insertion) against the 5 ms target in
two regimes, side by side: through `lviq.Pipeline` as a user runs it (its reader decoding the
recording on a thread beside the core, on the same cores), and the core fed from memory (the
recording read 10 s at a time, then fed: no reader competing; the same estimate); KISS-ICP on the same scans (ratios of per-scan time and of ATE), LIKO's ATE as % of the
path length (target 0.2 %), realtime factors, peak RSS and RSS over the run.
corridor_trot: LIO vs LIKO ATE, and the degeneracy measure per scan (smallest eigenvalue of the
LiDAR position information, its direction against the corridor axis) with the error along it.

    python -m lviq.bench.liko [--out results/liko] [--only campus|corridor] [--max-seconds S]

Writes OUT/<scenario>.md, .json, .png and OUT/<scenario>_<mode>.tum per scenario. Recordings
come from the cache of `lviq bench` (simulated first when missing: slow for these scenarios).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import sys
from pathlib import Path

import numpy as np

from lviq.bench.child_run import (MEMORY_WINDOW_S, ModeRun, provenance, provenance_line, run_kiss_icp_in_child,
                                  run_mode_from_memory_in_child, run_mode_in_child)
from lviq.bench.command import DEFAULT_CACHE, cached_recording
from lviq.bench.imu_check import imu_consistency
from lviq.bench.plots import corridor_figure, timing_figure
from lviq.pipeline.result import timing_summary

TARGET_MS = 5.0        # issue #6: median time per scan on this 2-core machine
TARGET_ATE_PCT = 0.2   # issue #6: LIKO ATE on campus_trot, % of the path length
CORRIDOR_AXIS = np.array([1.0, 0.0, 0.0])  # lviq.sim.world builds the corridor along world x
SCAN_PHASES = ("preprocess", "liko_update", "map_insert")
TRACKING_M = 0.1       # an estimate this far from the ground truth (after alignment) has lost track
TRACK_ALIGN_POSES = 100  # poses (10 s of scans) the error-over-time alignment uses


def _score(run_traj, gt):
    from lviq.eval import evaluate

    return evaluate(run_traj, gt)


def first_turn_time(gt, degrees: float = 1.0) -> float:
    """Stamp at which the ground-truth heading first differs from the initial one by `degrees`."""
    from scipy.spatial.transform import Rotation

    yaw = np.unwrap(Rotation.from_quat(gt.quaternions).as_euler("ZYX")[:, 0])
    k = np.flatnonzero(np.abs(yaw - yaw[0]) > np.deg2rad(degrees))
    return float(gt.stamps[k[0]]) if k.size else float(gt.stamps[-1])


def _per_scan_ms(run: ModeRun) -> dict:
    """Per scan: each phase and their sum (the three are timed once per scan, in this order)."""
    phases = {k: np.asarray(run.timings.get(k, []), dtype=np.float64) for k in SCAN_PHASES}
    n = min(len(v) for v in phases.values())
    out = {k: v[:n] for k, v in phases.items()}
    out["update"] = out["preprocess"] + out["liko_update"]
    out["scan_total"] = out["update"] + out["map_insert"]
    return out


def _stats(ms: np.ndarray) -> dict:
    return {"median_ms": float(np.median(ms)), "p95_ms": float(np.percentile(ms, 95)), "calls": int(ms.size)}


def _mode_summary(run: ModeRun, score) -> dict:
    return {"ate_rmse_m": score.ate_rmse_m, "rpe_trans_rmse_m": score.rpe_trans_rmse_m,
            "path_length_m": score.path_length_m, "ate_pct_of_path": 100 * score.ate_rmse_m / score.path_length_m,
            "realtime_factor": run.realtime_factor, "peak_rss_mb": run.peak_rss_mb,
            "cpu_seconds": run.cpu_seconds, "recording_seconds": run.recording_seconds,
            "rss_first_last_mb": [float(run.rss_mb[0]), float(run.rss_mb[-1])] if run.rss_mb.size else None,
            "estimates": int(len(run.stamps)), "problems": run.problems}


def bench_campus(name: str, cache: Path, out: Path, max_seconds) -> dict:
    from lviq.trajectory import read_tum, write_tum

    folder = cached_recording(name, cache)
    gt = read_tum(folder / "groundtruth.tum")
    load = [os.getloadavg()[0]]
    liko = run_mode_in_child(folder, "liko", max_seconds)
    load.append(os.getloadavg()[0])
    memory = run_mode_from_memory_in_child(folder, "liko", max_seconds)
    load.append(os.getloadavg()[0])
    kiss, kiss_rss, kiss_cpu = run_kiss_icp_in_child(folder, folder / "groundtruth.tum", max_seconds)
    load.append(os.getloadavg()[0])
    score = _score(liko.trajectory(), gt)
    write_tum(out / f"{name}_liko.tum", liko.trajectory())
    scan = _per_scan_ms(liko)
    timing = {k: _stats(v) for k, v in scan.items()}
    timing_memory = {k: _stats(v) for k, v in _per_scan_ms(memory).items()}
    same_estimate = bool(np.array_equal(memory.positions, liko.positions)
                         and np.array_equal(memory.quaternions, liko.quaternions))
    summary = _mode_summary(liko, score)
    imu = imu_consistency(folder)
    t_turn = first_turn_time(gt)
    # The scans before the estimate first leaves the ground truth by TRACKING_M: their timing is
    # that of a map built from a good trajectory (after a divergence the map fills with junk).
    # Aligned on the first TRACK_ALIGN_POSES only, so that poses after a divergence do not
    # skew the alignment of the good part (the ATE above keeps the paper's 500).
    from lviq.eval import EvalSettings, evaluate

    track = evaluate(liko.trajectory(), gt, EvalSettings(n_to_align=TRACK_ALIGN_POSES)).arrays
    err = track.ate_m
    lost = np.flatnonzero(err > TRACKING_M)
    t_lost = track.stamps_s[lost[0]] if lost.size else np.inf
    t_scans = liko.estimate_t[np.isfinite(liko.health["scan_points"])][-len(scan["scan_total"]):]
    tracking = t_scans < t_lost
    timing_tracking = {k: _stats(v[tracking]) for k, v in scan.items()} if tracking.any() else None
    kiss_t = kiss.timing_ms.get("kiss_icp_scan")
    result = {"scenario": name, "liko": {**summary, "timing": timing, "timing_while_tracking": timing_tracking,
                                         "from_memory": {"timing": timing_memory, "window_s": MEMORY_WINDOW_S,
                                                         "same_estimate": same_estimate,
                                                         "cpu_seconds": memory.cpu_seconds,
                                                         "realtime_factor": memory.realtime_factor},
                                         "lost_at_s": None if not lost.size else float(t_lost - liko.estimate_t[0]),
                                         "tracking_m": TRACKING_M, "first_turn_s": t_turn - gt.stamps[0]},
              "imu_check": {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in imu.items()},
              "load_average_1min": load,
              "kiss_icp": {"ate_rmse_m": kiss.ate_rmse_m, "unavailable": kiss.unavailable, "timing": kiss_t,
                           "realtime_factor": kiss.realtime_factor, "peak_rss_mb": kiss_rss,
                           "cpu_seconds": kiss_cpu}}
    if kiss.ate_rmse_m is not None and kiss_t:
        result["ratios_liko_over_kiss"] = {
            "median_scan_time": timing["scan_total"]["median_ms"] / kiss_t["median_ms"],
            "p95_scan_time": timing["scan_total"]["p95_ms"] / kiss_t["p95_ms"],
            "ate": score.ate_rmse_m / kiss.ate_rmse_m}
    result["targets"] = {"median_scan_ms": TARGET_MS, "scan_total_met": timing["scan_total"]["median_ms"] <= TARGET_MS,
                         "scan_total_met_from_memory": timing_memory["scan_total"]["median_ms"] <= TARGET_MS,
                         "update_met": timing["update"]["median_ms"] <= TARGET_MS,
                         "ate_pct": TARGET_ATE_PCT, "ate_met": summary["ate_pct_of_path"] <= TARGET_ATE_PCT}
    # Where the update's time goes: iterations and points per scan (health of the LiDAR estimates).
    h = liko.health
    lidar = np.isfinite(h.get("scan_points", np.array([])))
    result["liko"]["per_scan"] = {k: float(np.nanmedian(h[k][lidar])) for k in
                                  ("scan_points", "matched_points", "iterations", "map_planes") if k in h}
    timing_figure(out / f"{name}.png", name, liko, scan, kiss_t, result,
                  (track.stamps_s, err), imu)
    return result


def bench_corridor(name: str, cache: Path, out: Path, max_seconds) -> dict:
    from lviq.trajectory import read_tum, write_tum

    folder = cached_recording(name, cache)
    gt = read_tum(folder / "groundtruth.tum")
    t_turn = first_turn_time(gt)
    result, series = {"scenario": name, "corridor_axis_world": CORRIDOR_AXIS.tolist(),
                      "first_turn_s": t_turn - gt.stamps[0], "first_turn_t": t_turn, "imu_check": None}, {}
    for mode in ("lio", "liko"):
        run = run_mode_in_child(folder, mode, max_seconds)
        score = _score(run.trajectory(), gt)
        write_tum(out / f"{name}_{mode}.tum", run.trajectory())
        from lviq.eval import EvalSettings, evaluate

        track = evaluate(run.trajectory(), gt, EvalSettings(n_to_align=TRACK_ALIGN_POSES))
        R = np.asarray(track.alignment.rotation)  # x_gt ≈ R x_est + t
        axis_est = R.T @ CORRIDOR_AXIS
        h = run.health
        lidar = np.isin(run.modules, ("lio", "liko"))  # scans the LiDAR residuals were used in
        direction = np.stack([h[f"degenerate_direction_{c}"][lidar] for c in "xyz"], axis=1)
        along = (track.arrays.est_xyz - track.arrays.gt_xyz) @ CORRIDOR_AXIS
        series[mode] = {"t": run.estimate_t[lidar], "degeneracy": h["degeneracy"][lidar],
                        "cos_axis": np.abs(direction @ axis_est),
                        "err_t": track.arrays.stamps_s, "err_along": along}
        s = _mode_summary(run, score)
        before = track.arrays.stamps_s < t_turn
        s["error_along_axis_m"] = {"rmse": float(np.sqrt(np.mean(along ** 2))), "max_abs": float(np.abs(along).max()),
                                   "max_abs_before_first_turn": float(np.abs(along[before]).max()),
                                   "at_first_turn": float(along[before][-1])}
        s["degeneracy"] = {"median": float(np.median(series[mode]["degeneracy"])),
                           "median_cos_to_axis": float(np.median(series[mode]["cos_axis"]))}
        s["timing"] = timing_summary(run.timings)
        result[mode] = s
    imu = imu_consistency(folder)
    result["imu_check"] = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in imu.items()}
    corridor_figure(out / f"{name}.png", name, series, result)
    return result


def _imu_line(part: dict) -> str:
    imu = part["imu_check"]
    bad = [f"{a:.0f}-{a + imu['window_s']:.0f} s ({e:.1f} m/s)" for a, e in zip(imu["t_start"], imu["dv_error"])
           if e > 5 * imu["median_dv_error"]]
    return (f"IMU check (`python -m lviq.bench.imu_check {part['scenario']}`): accelerometer vs ground-truth velocity "
            f"change per {imu['window_s']:g} s, median {imu['median_dv_error']:.2f} m/s; more than 5× that in "
            + (", ".join(bad) if bad else "no window") + ".")


def _markdown(res: dict, command: str, date: str) -> str:
    lines = ["# LIKO benchmark (issue #6)", "", f"`{command}` on {date}, {os.cpu_count()} cores; each run in "
             "its own process. Single runs; the 1-min load average around them is given (other jobs share the machine).",
             provenance_line(res["source"]), ""]
    c = res.get("campus")
    if c:
        L, K, T = c["liko"], c["kiss_icp"], c["liko"]["timing"]
        W = L["timing_while_tracking"]
        lost = "never" if L["lost_at_s"] is None else f"{L['lost_at_s']:.1f} s"
        M = L["from_memory"]["timing"]
        lines += [f"## {c['scenario']}", "", "Wall ms per scan in two regimes: **pipeline**, `lviq.Pipeline` as a user "
                  "runs it, its reader decoding the recording on a thread beside the core (same process, same "
                  f"cores); **from memory**, the core fed measurements read {L['from_memory']['window_s']:g} s at a "
                  "time into memory beforehand (no reader competing; "
                  + ("the same estimate" if L["from_memory"]["same_estimate"] else "**a different estimate**")
                  + f"). Tracking: the pipeline's scans before LIKO first left the ground truth by {L['tracking_m']} m "
                  f"(at {lost}; alignment on the first {TRACK_ALIGN_POSES} poses).", "",
                  "| per scan | pipeline median ms | p95 ms | from memory median ms | p95 ms | scans "
                  "| pipeline median ms (tracking) | p95 ms (tracking) |",
                  "|---|---|---|---|---|---|---|---|"]
        for key, label in (("preprocess", "preprocess (deskew, downsample, leg windows)"),
                           ("liko_update", "update (eq. 5 iterations)"), ("update", "preprocess + update"),
                           ("map_insert", "map insertion + eviction"), ("scan_total", "LIKO total"),):
            w = W[key] if W else None
            lines.append(f"| {label} | {T[key]['median_ms']:.2f} | {T[key]['p95_ms']:.2f} | {M[key]['median_ms']:.2f} "
                         f"| {M[key]['p95_ms']:.2f} | {T[key]['calls']} | "
                         + (f"{w['median_ms']:.2f} | {w['p95_ms']:.2f} |" if w else "- | - |"))
        if K["timing"]:
            lines.append(f"| KISS-ICP register_frame | {K['timing']['median_ms']:.2f} | {K['timing']['p95_ms']:.2f} "
                         f"| | | {K['timing']['calls']} | | |")
        lines += ["", f"First turn at {L['first_turn_s']:.1f} s. " + _imu_line(c)]
        tg = c["targets"]
        met = lambda ok: "met" if ok else "missed"  # noqa: E731
        lines += ["", f"- target ≤ {tg['median_scan_ms']:.0f} ms median per scan (LIKO total): through the pipeline "
                  f"{T['scan_total']['median_ms']:.2f} ms, {met(tg['scan_total_met'])}; from memory "
                  f"{M['scan_total']['median_ms']:.2f} ms, {met(tg['scan_total_met_from_memory'])}. Preprocess + update "
                  f"through the pipeline {met(tg['update_met'])}.",
                  f"- LIKO ATE RMSE {L['ate_rmse_m']:.4f} m over {L['path_length_m']:.1f} m = "
                  f"{L['ate_pct_of_path']:.3f} % of the path (target ≤ {tg['ate_pct']} %: "
                  f"{'met' if tg['ate_met'] else 'missed'}); KISS-ICP ATE "
                  + ("n/a" if K["ate_rmse_m"] is None else f"{K['ate_rmse_m']:.4f} m") + "."]
        r = c.get("ratios_liko_over_kiss")
        if r:
            lines.append(f"- LIKO / KISS-ICP: median scan time {r['median_scan_time']:.2f}×, p95 "
                         f"{r['p95_scan_time']:.2f}×, ATE {r['ate']:.3f}×.")
        lines += [f"- realtime factor (recording s / wall s, reading included): LIKO {L['realtime_factor']:.2f}×, "
                  f"KISS-ICP {K['realtime_factor']:.2f}×.",
                  f"- peak RSS (getrusage of the run's process): LIKO {L['peak_rss_mb']:.0f} MB "
                  f"(RSS {L['rss_first_last_mb'][0]:.0f} MB after 1 s, {L['rss_first_last_mb'][1]:.0f} MB at the end), "
                  f"KISS-ICP {K['peak_rss_mb']:.0f} MB.",
                  f"- CPU time of the run's process (all threads, reading and decoding included; less load-dependent "
                  f"than wall time): LIKO {L['cpu_seconds']:.1f} s = {1e3 * L['cpu_seconds'] / T['scan_total']['calls']:.1f} "
                  f"ms per scan (from memory, feeding only: {L['from_memory']['cpu_seconds']:.1f} s = "
                  f"{1e3 * L['from_memory']['cpu_seconds'] / max(M['scan_total']['calls'], 1):.1f} ms, realtime "
                  f"{L['from_memory']['realtime_factor']:.1f}×), KISS-ICP {K['cpu_seconds']:.1f} s = "
                  f"{1e3 * K['cpu_seconds'] / max(K['timing']['calls'] if K['timing'] else 1, 1):.1f} ms per scan.",
                  "- per scan (median): " + ", ".join(f"{k} {v:.0f}" for k, v in L["per_scan"].items()) + ".",
                  f"- load average: {', '.join(f'{x:.2f}' for x in c['load_average_1min'])} (before LIKO, "
                  "after it, after LIKO from memory, after KISS-ICP).", *[f"- LIKO run reported: {p}" for p in L["problems"]],
                  "", f"Figure: `{c['scenario']}.png`.", ""]
    d = res.get("corridor")
    if d:
        lines += [f"## {d['scenario']}", "", f"First turn (ground-truth heading 1° off the start) at "
                  f"{d['first_turn_s']:.1f} s.", "",
                  "| mode | ATE RMSE m | % of path | error along axis RMSE / max m | along axis at the first turn m "
                  "| median smallest eigenvalue 1/m² | median cos(weakest, axis) | realtime |",
                  "|---|---|---|---|---|---|---|---|"]
        for mode in ("lio", "liko"):
            m = d[mode]
            lines.append(f"| {mode} | {m['ate_rmse_m']:.4f} | {m['ate_pct_of_path']:.3f} | "
                         f"{m['error_along_axis_m']['rmse']:.4f} / {m['error_along_axis_m']['max_abs']:.4f} | "
                         f"{m['error_along_axis_m']['at_first_turn']:+.4f} | "
                         f"{m['degeneracy']['median']:.3g} | {m['degeneracy']['median_cos_to_axis']:.3f} | "
                         f"{m['realtime_factor']:.2f}× |")
        lines += ["", "Smallest eigenvalue: of the LiDAR position information Σ n nᵀ/σ² of the scan (health "
                  "`degeneracy`); cos: |weakest eigenvector · corridor axis| with the axis taken into the "
                  f"estimate's frame by an alignment on the first {TRACK_ALIGN_POSES} poses (also used for the "
                  f"error along the axis). Figure: `{d['scenario']}.png`.", _imu_line(d), ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=Path("results/liko"))
    ap.add_argument("--cache", type=Path, default=DEFAULT_CACHE)
    ap.add_argument("--campus", default="campus_trot")
    ap.add_argument("--corridor", default="corridor_trot")
    ap.add_argument("--only", choices=("campus", "corridor"))
    ap.add_argument("--max-seconds", type=float, default=None)
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    command = ("python -m lviq.bench.liko " + " ".join(argv if argv is not None else sys.argv[1:])).strip()
    source = provenance()
    for part, bench, name in (("campus", bench_campus, args.campus), ("corridor", bench_corridor, args.corridor)):
        if args.only not in (None, part):
            continue
        # One file set per scenario, written as soon as it is done (--only reruns one part).
        r = bench(name, args.cache, args.out, args.max_seconds)
        date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        stem = args.out / r["scenario"]
        stem.with_suffix(".json").write_text(json.dumps({"command": command, "date": date, "source": source, **r},
                                                        indent=2) + "\n")
        md = _markdown({part: r, "source": source}, command, date)
        stem.with_suffix(".md").write_text(md)
        print(md)
        print(f"written: {stem}.md, .json, .png and the trajectories (TUM)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
