"""Where a run's wall time goes, counted by the kernel: the caller's thread and the others.

Runs a mode through `Pipeline.run` (the reader beside the estimator, as `lviq run`), each run in
a fresh child process, and reads the caller's `/proc/thread-self/schedstat` around it (time on a
CPU, time runnable but waiting for one, the rest blocked: on the front end's result, the map's
job, the reader's queue, the GIL) and every thread's CPU by name at the end. The caller's thread
is the estimator's critical path, so `wall / caller CPU` ("stretch") says how much the other
threads and processes delay it; it moves little with the machine's speed, which the realtime
factor follows. With `--b` the runs alternate between two settings (A B, B A, ...), so a machine
whose speed swings within minutes slows both alike. Linux only.

    python -m lviq.bench.threads --recording ~/.cache/lviq/sim/campus_trot --mode full \\
        --max-seconds 60 --repeats 3 [--b viko.opencv_threads=true]
"""

from __future__ import annotations

import argparse
import os
import sys
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Tuple

import numpy as np

SCHEDSTAT = "/proc/thread-self/schedstat"
ENDED = "(ended before the run did: the reader)"
CALLER = "the caller (Pipeline.run)"


@dataclass
class ThreadRun:
    """One run's figures (seconds unless said)."""

    wall: float
    recording: float
    process_cpu: float
    caller_on_cpu: float
    caller_runnable: float
    caller_slices: int
    threads: Dict[str, float] = field(default_factory=dict)  # CPU by thread name (same names summed)
    digest: str = ""

    @property
    def realtime(self) -> float:
        return self.recording / self.wall

    @property
    def stretch(self) -> float:
        return self.wall / self.caller_on_cpu

    @property
    def caller_blocked(self) -> float:
        return max(0.0, self.wall - self.caller_on_cpu - self.caller_runnable)


def caller_schedstat() -> Tuple[float, float, int]:
    """(s on a CPU, s runnable but waiting, time slices) of the calling thread."""
    try:
        with open(SCHEDSTAT) as f:
            on_cpu, waiting, slices = f.read().split()[:3]
    except (OSError, ValueError):
        raise RuntimeError(f"{SCHEDSTAT} cannot be read: the kernel's scheduler statistics are Linux-only") from None
    return int(on_cpu) * 1e-9, int(waiting) * 1e-9, int(slices)


def thread_cpu() -> Dict[int, Tuple[str, float]]:
    """thread id -> (name, user + system CPU s so far) for each live thread of this process."""
    tick = os.sysconf("SC_CLK_TCK")
    out: Dict[int, Tuple[str, float]] = {}
    for task in Path("/proc/self/task").iterdir():
        try:
            stat = (task / "stat").read_text()
            name = (task / "comm").read_text().strip()
        except OSError:  # the thread ended meanwhile
            continue
        fields = stat[stat.rindex(")") + 2:].split()  # after "pid (comm) "; utime, stime are fields 14, 15
        out[int(task.name)] = (name, (int(fields[11]) + int(fields[12])) / tick)
    return out


def cpu_by_name_since(before: Dict[int, Tuple[str, float]], after: Dict[int, Tuple[str, float]],
                      caller: int) -> Dict[str, float]:
    """CPU each thread took between two `thread_cpu` readings, summed by name; the caller's
    thread is named as such."""
    out: Dict[str, float] = defaultdict(float)
    for tid, (name, cpu) in after.items():
        out[CALLER if tid == caller else name] += cpu - before.get(tid, (name, 0.0))[1]
    return dict(out)


def measure(recording_dir: str, mode: str, max_seconds, overrides: Tuple[str, ...]) -> ThreadRun:
    """One run in this process (the child's work)."""
    import threading
    import time

    from lviq.bench.child_run import mode_pipeline, process_cpu_seconds
    from lviq.bench.table import trajectory_digest

    recording, pipe = mode_pipeline(recording_dir, mode, max_seconds, overrides)
    t0 = thread_cpu()
    s0, c0, w0 = caller_schedstat(), process_cpu_seconds(), time.perf_counter()
    result = pipe.run(recording, ground_truth=False)
    s1, c1, w1 = caller_schedstat(), process_cpu_seconds(), time.perf_counter()
    threads = cpu_by_name_since(t0, thread_cpu(), threading.get_native_id())  # the estimator's threads still live
    # Threads that ended (the reader: joined when the recording ends) are no longer listed.
    threads[ENDED] = max(0.0, (c1 - c0) - sum(threads.values()))
    return ThreadRun(w1 - w0, result.recording_seconds, c1 - c0, s1[0] - s0[0], s1[1] - s0[1], s1[2] - s0[2],
                     threads, trajectory_digest(result.trajectory))


def run_in_child(recording_dir: Path, mode: str, max_seconds, overrides: Tuple[str, ...]) -> ThreadRun:
    from lviq.bench.child_run import in_child

    return in_child(measure, str(recording_dir), mode, max_seconds, tuple(overrides))


def _median(values) -> float:
    return float(np.median(np.asarray(values, dtype=float)))


def summary_lines(label: str, runs: List[ThreadRun]) -> List[str]:
    """Medians over the runs of one setting, per recording second where the unit says so."""
    per_s = lambda get: _median([get(r) / r.recording for r in runs])  # noqa: E731
    share = lambda get: _median([100.0 * get(r) / r.wall for r in runs])  # noqa: E731
    lines = [f"{label}: {len(runs)} runs, realtime {_median([r.realtime for r in runs]):.2f}x "
             f"({min(r.realtime for r in runs):.2f}-{max(r.realtime for r in runs):.2f}x), "
             f"stretch (wall / caller CPU) {_median([r.stretch for r in runs]):.3f} "
             f"({min(r.stretch for r in runs):.3f}-{max(r.stretch for r in runs):.3f})",
             f"  caller's thread: on a CPU {share(lambda r: r.caller_on_cpu):.1f} % of the wall time, runnable but "
             f"waiting {share(lambda r: r.caller_runnable):.1f} %, blocked {share(lambda r: r.caller_blocked):.1f} %",
             # How often it was put on a CPU (woken from a wait or preempted), and for how long on average.
             f"  caller's time slices: {per_s(lambda r: r.caller_slices):.0f} per recording s, "
             f"{_median([1e3 * r.caller_on_cpu / max(r.caller_slices, 1) for r in runs]):.2f} ms on a CPU each",
             f"  CPU per recording s: process {per_s(lambda r: r.process_cpu):.3f}"]
    names = sorted({n for r in runs for n in r.threads}, key=lambda n: -_median([r.threads.get(n, 0.0) for r in runs]))
    for name in names:
        cpu = per_s(lambda r: r.threads.get(name, 0.0))
        if cpu >= 0.001:
            lines.append(f"    {name:40s} {cpu:.3f}")
    digests = sorted({r.digest for r in runs})
    lines.append(f"  trajectory sha256 {', '.join(d[:16] for d in digests)}"
                 + ("" if len(digests) == 1 else " (the runs differ)"))
    return lines


def run_line(label: str, r: ThreadRun) -> str:
    return (f"{label}: wall {r.wall:.2f} s, {r.realtime:.2f}x, caller on a CPU {r.caller_on_cpu:.2f} s, runnable "
            f"{r.caller_runnable:.2f} s, blocked {r.caller_blocked:.2f} s, stretch {r.stretch:.3f}, process CPU "
            f"{r.process_cpu:.2f} s")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--recording", type=Path, required=True, help="a simulator scenario folder (with recording.mcap)")
    parser.add_argument("--mode", default="full")
    parser.add_argument("--max-seconds", type=float, default=None)
    parser.add_argument("--repeats", type=int, default=3, help="runs of each setting")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="config override for both")
    parser.add_argument("--b", action="append", default=[], metavar="KEY=VALUE", help="setting B (A: without these)")
    args = parser.parse_args(argv)
    if not (args.recording / "recording.mcap").is_file():
        print(f"bench threads: {args.recording} has no recording.mcap", file=sys.stderr)
        return 1
    if args.repeats < 1:
        print("bench threads: --repeats must be >= 1", file=sys.stderr)
        return 2
    try:
        caller_schedstat()
    except RuntimeError as exc:
        print(f"bench threads: {exc}", file=sys.stderr)
        return 2
    settings = {"A": tuple(args.set)}
    if args.b:
        settings["B"] = tuple(args.set) + tuple(args.b)
    from lviq.pipeline import ConfigError, build_config

    for overrides in settings.values():  # a bad setting is refused before any run
        try:
            build_config(args.recording / "recording.mcap", mode=args.mode, overrides=overrides)
        except ConfigError as exc:
            print(f"bench threads: {exc}", file=sys.stderr)
            return 2
    runs: Dict[str, List[ThreadRun]] = {k: [] for k in settings}
    for round_ in range(args.repeats):
        order = list(settings) if round_ % 2 == 0 else list(settings)[::-1]
        for key in order:
            try:
                r = run_in_child(args.recording, args.mode, args.max_seconds, settings[key])
            except RuntimeError as exc:  # e.g. a config the pipeline refuses
                print(f"bench threads: {str(exc).splitlines()[0]}", file=sys.stderr)
                return 1
            runs[key].append(r)
            print(run_line(f"{key} run {round_ + 1}", r), flush=True)
    label = {"A": "A (" + (", ".join(args.set) or "defaults") + ")", "B": "B (" + ", ".join(args.b) + ")"}
    print(f"{args.recording}, mode {args.mode}" + (f", first {args.max_seconds:g} s" if args.max_seconds else ""))
    for key, rs in runs.items():
        print("\n".join(summary_lines(label[key], rs)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
