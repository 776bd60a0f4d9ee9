"""`lviq run RECORDING -o DIR`: the command behind the CLI (registered in lviq/cli.py).

Exit codes: 0 a trajectory was estimated (problems on the way are reported, not fatal);
1 nothing was estimated; 2 a user error (missing recording, unknown preset or mode, bad
--set key or value, unreadable --config/--gt), one line and no traceback; 130 Ctrl-C (what
was computed by then is written first).
"""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer
from rich.console import Console
from rich.table import Table

USER_ERROR, NOTHING_ESTIMATED, INTERRUPTED = 2, 1, 130


def _fail(message: str, code: int = USER_ERROR) -> None:
    typer.echo(f"lviq run: error: {message}", err=True)
    raise typer.Exit(code)


def summary_table(result, outputs, recording: Path) -> Table:
    """The end-of-run summary: accuracy, speed, and what the reader counted."""
    table = Table(title=f"lviq run {recording.name} (mode {result.config.mode})", title_justify="left",
                  show_header=False)
    table.add_column("what", style="bold")
    table.add_column("value", justify="right")
    modules = ", ".join(f"{k} {v}" for k, v in result.modules.items())
    table.add_row("estimates", f"{len(result.trajectory)}" + (f" ({modules})" if modules else ""))
    m = outputs.metrics
    if m is not None:
        table.add_section()
        table.add_row("ATE RMSE / mean (m)", f"{m.ate_rmse_m:.4f} / {m.ate_mean_m:.4f}")
        if m.rpe_trans_rmse_m is not None:
            table.add_row(f"RPE RMSE, Δ {m.settings.delta:g} {m.settings.delta_unit}",
                          f"{m.rpe_trans_rmse_m:.4f} m, {m.rpe_rot_rmse_deg:.3f} deg")
        table.add_row("poses evaluated, gt path", f"{m.n_poses}, {m.path_length_m:.2f} m")
    table.add_section()
    timing = result.timing()
    for module, t in timing["modules"].items():
        table.add_row(f"{module} (ms median / p95)", f"{t['median_ms']:.2f} / {t['p95_ms']:.2f}  x{t['calls']}")
    rtf = timing["realtime_factor"]
    table.add_row("recording s / wall s", f"{timing['recording_seconds']:.2f} / {timing['wall_seconds']:.2f}")
    table.add_row("realtime factor", "-" if rtf is None else f"{rtf:.2f}x")
    if timing["playback"] is not None:
        p = timing["playback"]
        table.add_row(f"behind the {p['rate']:g}x playback (ms median / p95 / max)",
                      f"{p['lag_median_ms']:.1f} / {p['lag_p95_ms']:.1f} / {p['lag_max_ms']:.1f}")
        if p["gaps_skipped"]:
            from .pipeline import Playback

            table.add_row(f"gaps of > {Playback.MAX_STEP_S:g} s in the stamps, not waited for", str(p["gaps_skipped"]),
                          style="yellow")
    table.add_section()
    for name, n in result.report.counters().items():
        table.add_row(name.replace("_", " "), str(n), style="yellow" if n else "dim")
    return table


def run_command(
    recording: Path = typer.Argument(..., help="A .bag, a rosbag2 folder, an .mcap or an EuRoC folder."),
    output: Path = typer.Option(..., "--output", "-o", help="Folder for trajectory.tum, config.yaml, timing.json, "
                                "metrics.json, trajectory.png (and run.rrd)."),
    preset: Optional[str] = typer.Option(None, "--preset", "-p", help="Preset name or YAML path (default: from "
                                         "the calibration.yaml beside the recording)."),
    config: Optional[Path] = typer.Option(None, "--config", "-c", help="YAML config file (e.g. an earlier "
                                          "run's config.yaml)."),
    mode: Optional[str] = typer.Option(None, "--mode", "-m", help="lio | liko | vio | viko | legs | full | "
                                       "full_no_legs | full_no_depth (default full)."),
    gt: Optional[Path] = typer.Option(None, "--gt", help="Ground truth (TUM, KITTI, EuRoC csv); default: "
                                      "groundtruth.tum beside the recording, else its ground-truth topic."),
    rerun: bool = typer.Option(False, "--rerun", help="Also write DIR/run.rrd (open with `rerun DIR/run.rrd`)."),
    max_seconds: Optional[float] = typer.Option(None, "--max-seconds", help="Stop after N s of recording."),
    playback_rate: Optional[float] = typer.Option(None, "--playback-rate", help="Feed the recording at R times "
                                                  "its speed (1: as recorded, as a live robot would; the "
                                                  "summary says how far behind it fell). Default: as fast as "
                                                  "possible."),
    set_: List[str] = typer.Option([], "--set", "-s", help="Override a config value: SECTION.KEY=VALUE, "
                                   "e.g. --set liko.max_iterations=3 (repeatable)."),
) -> None:
    """Estimate the trajectory of a recording and score it against ground truth when known."""
    from lviq.datasets import RecordingError

    from .config import ConfigError
    from .layers import build_config
    from .outputs import ground_truth_file, write_outputs
    from .pipeline import Pipeline

    err = Console(stderr=True)
    if not recording.exists():
        _fail(f"{recording}: no such file or folder")
    try:
        options = {"max_seconds": max_seconds, "playback_rate": playback_rate, "rerun": rerun or None,
                   "output_dir": str(output)}
        cfg, _preset = build_config(recording, preset, config, set_, mode, options)
        truth, truth_name = ground_truth_file(recording, gt)
        pipeline = Pipeline(cfg)
        log = None
        if cfg.pipeline.rerun:
            from lviq.viz import RerunLog

            log = RerunLog(output / "run.rrd", pipeline.robot, truth)
            pipeline.listeners.append(log)
        result = pipeline.run(recording, progress=err.is_terminal, ground_truth=truth is None)
    except (ConfigError, RecordingError) as exc:
        _fail(str(exc))
    except KeyboardInterrupt:
        _fail("interrupted before the run started", INTERRUPTED)

    outputs = write_outputs(result, output, truth, truth_name)
    if log is not None:
        outputs.files.append(log.close(result.trajectory, outputs.ground_truth))
    console = Console()
    console.print(summary_table(result, outputs, recording))
    for line in result.problems() + outputs.warnings:
        console.print(f"[yellow]warning:[/] {line}", highlight=False, soft_wrap=True)
    console.print("written: " + ", ".join(f.name for f in outputs.files) + f" in {output}", highlight=False)
    if len(result.trajectory) == 0:
        _fail("nothing was estimated" + (f" ({result.problems()[0]})" if result.problems() else ""),
              NOTHING_ESTIMATED)
    if result.stopped_by and "interrupted" in result.stopped_by:
        raise typer.Exit(INTERRUPTED)
