"""`simulate`: plans the motion, then generates every sensor block by block (in worker processes
when there are cores to spare) and writes the recording in stamp order."""

from __future__ import annotations

import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator, Optional, Union

import yaml

from .blocks import BlockGenerator, worker_generate, worker_init
from .calibration import write_calibration
from .engine_plan import Plan, sample_times  # noqa: F401  (re-exported)
from .scenario import Scenario, ScenarioError, load_scenario

# The simulator's revision, written to every recording's simulator.yaml. Bump it by hand in the
# commit of any change that alters the generated data (a sensor model, the motion, the world,
# the message layout): the recording cache of `lviq bench` re-simulates a recording whose
# revision differs, since its scenario.yaml alone cannot tell an upgraded simulator. Recordings
# from before the revision was kept have no simulator.yaml and count as revision 0.
# Revisions: 1 = the simulator since commit 1dc242c (each IMU sample the mean over its interval);
# 2 = the ground truth also at every camera frame and scan start (engine_plan.ground_truth_times).
SIMULATOR_REVISION = 2
REVISION_FILE = "simulator.yaml"


def recording_revision(folder: Union[str, Path]) -> int:
    """The simulator revision that made the recording in `folder` (0: none recorded or unreadable)."""
    try:
        meta = yaml.safe_load((Path(folder) / REVISION_FILE).read_text())
    except (OSError, yaml.YAMLError):
        return 0
    revision = meta.get("revision") if isinstance(meta, dict) else None
    return revision if type(revision) is int else 0  # not a bool


@dataclass
class SimResult:
    out_dir: Path
    recording: Path
    simulated_s: float
    wall_s: float
    bytes: int


def default_workers() -> int:
    return max(1, min(2, os.cpu_count() or 1))


def run(scenario: Union[str, Path, dict, Scenario], out_dir: Union[str, Path], fmt: str = "mcap",
        progress: Optional[Callable[[float], None]] = None, workers: Optional[int] = None) -> SimResult:
    from .writer import RecordingWriter

    if fmt not in ("mcap", "bag1"):
        raise ScenarioError(f"unknown format {fmt!r} (mcap or bag1)")
    wall0 = time.perf_counter()
    sc = load_scenario(scenario)
    resolved = sc.model_dump()
    n_blocks = BlockGenerator(resolved, fmt == "bag1", sensors=False).n_blocks()
    workers = min(default_workers() if workers is None else max(1, workers), n_blocks)
    # With workers, this process only writes: the renderer and ray caster live in the workers.
    gen = BlockGenerator(resolved, fmt == "bag1", sensors=workers == 1)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for old in ("recording.mcap", "recording.bag", REVISION_FILE):  # a run cut short leaves no revision
        (out / old).unlink(missing_ok=True)
    (out / "scenario.yaml").write_text(yaml.safe_dump(resolved, sort_keys=False, default_flow_style=None))
    write_calibration(out / "calibration.yaml", sc, gen.plan.rig, gen.plan.robot)
    writer = RecordingWriter(out, fmt, gen.topics)
    n = n_blocks
    try:
        with (out / "groundtruth.tum").open("w") as tum:
            results = _block_results(gen, resolved, fmt == "bag1", n, workers)
            for b, (messages, lines) in enumerate(results):
                writer.write(messages)
                tum.write(lines)
                if progress:
                    progress((b + 1) / n)
        path = writer.close()
        (out / REVISION_FILE).write_text(yaml.safe_dump({"revision": SIMULATOR_REVISION}))
    finally:
        gen.close()
    size = sum(f.stat().st_size for f in out.iterdir() if f.is_file())
    return SimResult(out, path, sc.duration, time.perf_counter() - wall0, size)


def _block_results(gen: BlockGenerator, resolved: dict, ros1: bool, n: int, workers: int) -> Iterator:
    """The blocks 0..n-1 in order, from worker processes when workers > 1. A block is a pure
    function of the scenario and its index, so where it is generated does not change a byte.
    A worker that dies (a GL driver crash, the OOM killer) breaks the executor instead of
    hanging it; the remaining blocks are then generated in this process."""
    if workers == 1:
        for b in range(n):
            yield gen.generate(b)
        return
    # fork: no re-import of the caller's __main__ (scripts without a main guard work), but only
    # while this process never rendered: a forked GL driver deadlocks.
    from .camera import gl_used

    fork_ok = "fork" in multiprocessing.get_all_start_methods() and not gl_used()
    context = multiprocessing.get_context("fork" if fork_ok else "spawn")
    done = 0
    try:
        with ProcessPoolExecutor(workers, mp_context=context, initializer=worker_init,
                                 initargs=(resolved, ros1)) as pool:
            for result in pool.map(worker_generate, range(n)):
                yield result
                done += 1
    except BrokenProcessPool:
        print(f"lviq.sim: a worker process died at block {done} of {n}; generating the rest in this "
              "process", file=sys.stderr)
        local = BlockGenerator(resolved, ros1)
        try:
            for b in range(done, n):
                yield local.generate(b)
        finally:
            local.close()


def simulate(scenario: Union[str, Path, dict, Scenario], out_dir: Union[str, Path], fmt: str = "mcap",
             progress: Optional[Callable[[float], None]] = None, workers: Optional[int] = None) -> Path:
    """Generate a recording of `scenario` (built-in name, YAML path or dict) into out_dir.

    Writes recording.mcap (or recording.bag with fmt='bag1'), groundtruth.tum, calibration.yaml,
    scenario.yaml and simulator.yaml (SIMULATOR_REVISION, written last); returns out_dir. The same scenario and seed give the same bytes, whatever
    the number of worker processes."""
    return run(scenario, out_dir, fmt, progress, workers).out_dir
