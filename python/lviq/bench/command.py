"""`lviq bench`: the accuracy and timing table over simulated scenarios (registered in lviq/cli.py).

Recordings are simulated into the cache (one folder per scenario) and reused while their
scenario.yaml matches the resolved built-in scenario and their simulator.yaml holds this
simulator's revision (lviq.sim.SIMULATOR_REVISION). Exit codes: 0 the table was written;
2 a user error (unknown scenario or mode), one line and no traceback.
"""

from __future__ import annotations

import os
import platform
from pathlib import Path
from typing import List, Optional, Tuple

import typer
import yaml

USER_ERROR = 2
DEFAULT_SCENARIOS = "smoke"
DEFAULT_MODES = "lio,liko,legs,vio,viko,full"
DEFAULT_CACHE = Path.home() / ".cache" / "lviq" / "sim"


def _fail(message: str) -> None:
    typer.echo(f"lviq bench: error: {message}", err=True)
    raise typer.Exit(USER_ERROR)


def _names(text: str) -> List[str]:
    return [n.strip() for n in text.split(",") if n.strip()]


def stale_reason(folder: Path, want: dict) -> Optional[str]:
    """Why the recording in `folder` is not one of scenario `want` (a resolved model_dump) by
    this simulator; None when it can be reused."""
    from lviq.sim import SIMULATOR_REVISION, recording_revision

    if not (folder / "recording.mcap").is_file() or not (folder / "groundtruth.tum").is_file():
        return "no cached recording"
    try:
        have = yaml.safe_load((folder / "scenario.yaml").read_text())
    except (OSError, yaml.YAMLError):
        have = None
    # Compare through YAML, the form the simulator wrote it in (tuples become lists there).
    if have != yaml.safe_load(yaml.safe_dump(want)):
        return "the cached scenario.yaml differs from the scenario"
    revision = recording_revision(folder)
    if revision != SIMULATOR_REVISION:
        made_by = f"revision {revision}" if revision else "a simulator from before revisions were recorded"
        return f"the cached recording was made by {made_by}, this is simulator revision {SIMULATOR_REVISION}"
    return None


def scenario_draw(name: str, seed: Optional[int] = None) -> Tuple[str, dict]:
    """(label, resolved scenario) of built-in scenario `name` drawn with `seed`: the simulator's
    noise and the world's layout and texture both seeded by it, the path, gait and sensors as they
    are. The scenario's own draw (seed None, or the seed it already has for both) keeps its name;
    another is NAME@seedN."""
    from lviq.sim import load_scenario

    scenario = load_scenario(name)
    if seed is None or (scenario.seed == seed and scenario.world.seed == seed):
        return name, scenario.model_dump()
    label = f"{name}@seed{seed}"
    world = scenario.world.model_copy(update={"seed": seed})
    return label, scenario.model_copy(update={"name": label, "seed": seed, "world": world}).model_dump()


def cached_recording(name: str, cache: Path, echo=print, seed: Optional[int] = None) -> Path:
    """The cached recording of built-in scenario `name` (drawn with `seed`, see scenario_draw),
    simulated first when missing or stale. Each draw has its own folder, named by its label."""
    from lviq.sim import simulate

    label, want = scenario_draw(name, seed)
    folder = cache / label
    reason = stale_reason(folder, want)
    if reason is None:
        echo(f"{label}: cached recording {folder}")
        return folder
    echo(f"{label}: simulating into {folder}: {reason} (takes a while for the long scenarios)")
    return Path(simulate(want, folder))


def _seeds(text: str) -> List[Optional[int]]:
    """--seeds: non-negative integers, comma-separated; none given is each scenario's own draw."""
    seeds = []
    for word in _names(text):
        if not word.isdigit():
            _fail(f"--seeds takes non-negative integers, comma-separated, not {word!r}")
        seeds.append(int(word))
    return list(dict.fromkeys(seeds)) or [None]


def bench_command(
    scenarios: str = typer.Option(DEFAULT_SCENARIOS, "--scenarios", help="Built-in scenarios, comma-separated "
                                  "(full run: campus_trot,corridor_trot,night_pronk)."),
    modes: str = typer.Option(DEFAULT_MODES, "--modes", help="Estimator modes, comma-separated; modes this build "
                              "cannot run appear as n/a."),
    out: Path = typer.Option(Path("results/bench"), "--out", "-o", help="Folder for bench.md, bench.json and "
                             "trajectories/SCENARIO_METHOD.tum."),
    cache: Path = typer.Option(DEFAULT_CACHE, "--cache", help="Folder of simulated recordings (reused)."),
    max_seconds: Optional[float] = typer.Option(None, "--max-seconds", help="Use only the first N s of each recording."),
    kiss_icp: bool = typer.Option(True, "--kiss-icp/--no-kiss-icp", help="Add KISS-ICP as a baseline row."),
    repeats: int = typer.Option(1, "--repeats", help="Runs of every method, in rounds; the table gives the median "
                                "times and each row's range of realtime factors."),
    seeds: str = typer.Option("", "--seeds", help="Draws of every scenario, comma-separated seeds of the simulator's "
                              "noise and the world's layout and texture (default: each scenario's own); the table "
                              "adds each method's median ATE over the draws."),
    config: Optional[Path] = typer.Option(None, "--config", "-c", help="YAML config file for every mode's run "
                                          "(as `lviq run --config`; the mode is each row's own)."),
    set_: List[str] = typer.Option([], "--set", "-s", help="Override a config value of every mode's run: "
                                   "SECTION.KEY=VALUE, e.g. --set viko.pixel_sigma=2.5 (repeatable)."),
) -> None:
    """Accuracy (ATE/RPE) and timing of each mode and KISS-ICP on simulated scenarios."""
    from rich.console import Console
    from rich.markdown import Markdown

    from lviq.pipeline import MODES

    scenario_names, mode_names = _names(scenarios), _names(modes)
    if not scenario_names or not mode_names:
        _fail("give at least one scenario and one mode")
    bad_modes = [m for m in mode_names if m not in MODES]
    if bad_modes:
        _fail(f"unknown mode {bad_modes[0]!r} (one of {', '.join(MODES)})")
    try:
        from lviq.sim import builtin_names
    except ImportError as exc:
        _fail(f"the simulator is not installed (the `sim` extra): {exc}")
    bad = [s for s in scenario_names if s not in builtin_names()]
    if bad:
        _fail(f"unknown scenario {bad[0]!r} (one of {', '.join(builtin_names())})")
    if max_seconds is not None and max_seconds <= 0:
        _fail("--max-seconds must be > 0")
    if repeats < 1:
        _fail("--repeats must be >= 1")
    draws = _seeds(seeds)
    from lviq.pipeline import ConfigError, build_config

    from .table import Settings, bench_scenario, markdown, write_bench

    settings = Settings(config, tuple(set_))
    try:  # a bad file, key or value is one line here, not an n/a in every row
        build_config(config_file=config, overrides=set_)
    except ConfigError as exc:
        _fail(str(exc))
    title = "lviq bench" + (f" --config {config}" if config else "") + "".join(f" --set {o}" for o in set_)

    console = Console()
    rows = []
    from lviq.datasets import RecordingError
    from lviq.sim import ScenarioError

    for name in scenario_names:
        for seed in draws:
            try:  # e.g. the robot models are missing, or a cached recording is unreadable
                folder = cached_recording(name, cache, lambda s: console.print(s, highlight=False), seed)
                # the folder is named by the draw's label (scenario_draw)
                rows += bench_scenario(folder.name, folder, mode_names, kiss_icp, max_seconds, out / "trajectories",
                                       repeats, settings)
            except (ScenarioError, RecordingError, OSError) as exc:
                _fail(f"{name}" + ("" if seed is None else f" (seed {seed})") + f": {exc}")
    md = write_bench(rows, out, {"scenarios": scenario_names, "modes": mode_names, "max_seconds": max_seconds,
                                 "repeats": repeats, "seeds": [d for d in draws if d is not None],
                                 "config_file": None if config is None else str(config), "overrides": list(set_),
                                 "machine": {"cpus": os.cpu_count(), "platform": platform.platform()}}, title)
    console.print(Markdown(markdown(rows, title)))
    console.print(f"written: {md} and {out / 'bench.json'}", highlight=False)
