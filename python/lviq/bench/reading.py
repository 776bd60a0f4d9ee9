"""Reading cost: CPU seconds of lviq.datasets per second of recording, per mode, and the
realtime factor of `lviq run`, for the working tree (or --revision) and (with --baseline) an
earlier commit.

Each measurement runs in a fresh child process over a copy of a `python/lviq` tree (the working
tree's, and `git archive REV`'s for the baseline) holding one copy of the built `lviq._core`, so
both sides use the same core even if the build is replaced meanwhile. The sides alternate,
`--repeats` times; the medians are printed. A read goes through the topics `lviq run` reads in
that mode (the ground-truth topic only without a ground-truth file beside the recording) and
stops after `--seconds` of recording.

    python -m lviq.bench.reading [--recording ~/.cache/lviq/sim/campus_trot] [--modes liko,full]
        [--seconds 40] [--repeats 3] [--baseline REV] [--revision REV] [--run-mode liko] [--check RECORDING]

`--check` first hashes every measurement (and the read report) of a whole read of RECORDING on
each side and stops, exit 1, if the hashes differ: a faster reader must decode the same stream.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[3]

# Runs in the child: import lviq from TREE, not from the editable install's redirect.
_BOOT = """
import sys
sys.meta_path[:] = [f for f in sys.meta_path if type(f).__name__ != 'ScikitBuildRedirectingFinder']
sys.path.insert(0, {tree!r})
"""

_READ = _BOOT + """
import json, time
from pathlib import Path
import lviq.datasets as ds
from lviq.pipeline import Pipeline, build_config
from lviq.pipeline.outputs import ground_truth_beside
rec = Path({recording!r})
cfg, _ = build_config(rec, mode={mode!r}, overrides=(), options={{}})
topics = Pipeline(cfg).unused_topics()
if ground_truth_beside(rec) is not None:  # lviq run reads that file, not the topic
    topics["ground_truth"] = None
r = ds.open(rec, preset=cfg.preset, topics=topics)
n, t0, t1 = 0, None, None
c0 = time.process_time()
for m in r.messages():
    t0 = m.t if t0 is None else t0
    if m.t - t0 > {seconds!r}:
        break
    n, t1 = n + 1, m.t
cpu = time.process_time() - c0
print(json.dumps({{"cpu_s": cpu, "recording_s": t1 - t0, "measurements": n}}))
"""

_DIGEST = _BOOT + """
import dataclasses, hashlib, json
import numpy as np
import lviq.datasets as ds
h = hashlib.sha256()
def feed(v):
    if isinstance(v, np.ndarray):
        h.update(repr((v.dtype.str, v.shape)).encode()); h.update(np.ascontiguousarray(v).tobytes())
    elif dataclasses.is_dataclass(v):
        h.update(type(v).__name__.encode())
        for f in dataclasses.fields(v):
            feed(getattr(v, f.name))
    elif isinstance(v, (list, tuple)):
        h.update(b"[%d" % len(v))
        for x in v:
            feed(x)
    elif isinstance(v, dict):
        feed(sorted(v.items()))
    else:
        h.update(repr(v).encode())
r = ds.open({recording!r})
n = 0
for m in r.messages():
    feed(m)
    n += 1
feed(r.report)
feed(sorted(r.static_transforms.items()))
print(json.dumps({{"digest": h.hexdigest(), "measurements": n}}))
"""

_RUN = _BOOT + """
import json, sys
from lviq.cli import app
sys.argv = ["lviq", "run", {recording!r}, "-o", {out!r}, "--mode", {mode!r}]
try:
    app()
except SystemExit as e:
    if e.code:
        raise
"""


def _core_file() -> Path:
    spec = importlib.util.find_spec("lviq._core")
    if spec is None or spec.origin is None:
        raise SystemExit("lviq._core is not built (make build)")
    return Path(spec.origin)


def _tree(dest: Path, rev: str | None, core: Path) -> str:
    """A python/ folder with lviq at `rev` (None: the working tree) and the given core."""
    dest.mkdir(parents=True)
    if rev is None:
        shutil.copytree(REPO / "python" / "lviq", dest / "lviq", ignore=shutil.ignore_patterns("__pycache__"))
    else:
        archive = subprocess.run(["git", "-C", str(REPO), "archive", rev, "python/lviq"], check=True,
                                 capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(dest), "--strip-components=1"], input=archive, check=True)
    shutil.copy2(core, dest / "lviq" / core.name)
    return str(dest)


def _child(code: str) -> str:
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    if done.returncode != 0:
        raise SystemExit(f"child failed:\n{done.stderr[-2000:]}")
    return done.stdout


def read_cost(tree: str, recording: Path, mode: str, seconds: float) -> dict:
    out = _child(_READ.format(tree=tree, recording=str(recording), mode=mode, seconds=seconds))
    return json.loads(out.strip().splitlines()[-1])


def stream_digest(tree: str, recording: Path) -> dict:
    """A hash of every measurement of a whole read (all roles) and of its ReadReport."""
    return json.loads(_child(_DIGEST.format(tree=tree, recording=str(recording))).strip().splitlines()[-1])


def run_timing(tree: str, recording: Path, mode: str, out: Path) -> dict:
    _child(_RUN.format(tree=tree, recording=str(recording), mode=mode, out=str(out)))
    timing = json.loads((out / "timing.json").read_text())
    timing["trajectory"] = (out / "trajectory.tum").read_text()
    return timing


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--recording", type=Path, default=Path("~/.cache/lviq/sim/campus_trot"))
    parser.add_argument("--modes", default="liko,full")
    parser.add_argument("--seconds", type=float, default=40.0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--baseline", default=None, help="a git revision to compare with")
    parser.add_argument("--revision", default=None, help="the git revision measured (default: the working tree)")
    parser.add_argument("--run-mode", default=None, help="also time `lviq run` in this mode (whole recording)")
    parser.add_argument("--check", type=Path, action="append", default=[],
                        help="a recording whose whole decoded stream must hash the same on every side (repeatable)")
    args = parser.parse_args(argv)
    rec = args.recording.expanduser()
    rec = rec / "recording.mcap" if rec.is_dir() and (rec / "recording.mcap").is_file() else rec
    modes = [m for m in args.modes.split(",") if m]
    with tempfile.TemporaryDirectory(prefix="lviq-bench-reading-") as tmp:
        core = _core_file()
        sides = {args.revision or "working tree": _tree(Path(tmp) / "now", args.revision, core)}
        if args.baseline:
            sides = {args.baseline: _tree(Path(tmp) / "base", args.baseline, core), **sides}
        same = True
        for check in args.check:
            found = {side: stream_digest(tree, check.expanduser()) for side, tree in sides.items()}
            same &= len({f["digest"] for f in found.values()}) == 1
            print(f"{check}: " + ", ".join(f"{s} {f['measurements']} measurements sha256 {f['digest'][:16]}"
                                            for s, f in found.items()))
        if not same:
            print("decoded streams DIFFER")
            return 1
        cost = {(s, m): [] for s in sides for m in modes}
        rtf = {s: [] for s in sides}
        trajectories = {s: set() for s in sides}
        loads = [os.getloadavg()[0]]
        for k in range(args.repeats):
            for side, tree in sides.items():
                for mode in modes:
                    loads.append(os.getloadavg()[0])
                    r = read_cost(tree, rec, mode, args.seconds)
                    cost[side, mode].append(r["cpu_s"] / r["recording_s"])
                if args.run_mode:
                    loads.append(os.getloadavg()[0])
                    t = run_timing(tree, rec, args.run_mode, Path(tmp) / f"run-{k}-{len(rtf[side])}-{id(tree)}")
                    rtf[side].append(t["realtime_factor"])
                    trajectories[side].add(t["trajectory"])
        loads.append(os.getloadavg()[0])
        print(f"{rec}: reading, CPU s per recording s (first {args.seconds:g} s, median of {args.repeats}; "
              f"1-min load {min(loads):.1f}-{max(loads):.1f})")
        print(f"{'mode':8}" + "".join(f"{s:>16}" for s in sides))
        for mode in modes:
            print(f"{mode:8}" + "".join(f"{np.median(cost[s, mode]):16.3f}" for s in sides))
        if args.run_mode:
            print(f"lviq run --mode {args.run_mode}, realtime factor (whole recording, median of {args.repeats})")
            print(f"{'':8}" + "".join(f"{np.median(rtf[s]):15.2f}x" for s in sides))
            one = len(set().union(*trajectories.values())) == 1
            print("trajectory.tum identical on every run and side" if one else "trajectories DIFFER")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
