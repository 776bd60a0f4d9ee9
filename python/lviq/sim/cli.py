"""`lviq simulate`: list the built-in scenarios or generate a recording (wired in lviq/cli.py)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

console = Console()


def format_stats(result) -> str:
    """One line of generation speed and size (what README quotes)."""
    speed = result.simulated_s / result.wall_s
    return (f"{result.out_dir.name}: {result.simulated_s:.1f} s simulated in {result.wall_s:.1f} s wall "
            f"({speed:.2f} simulated s per wall s), {result.bytes / 1e6:.1f} MB on disk "
            f"({result.bytes / 1e6 / result.simulated_s:.2f} MB per simulated s)")


def _list() -> None:
    from .scenario import builtin_names, load_scenario

    table = Table(title="built-in scenarios")
    for col in ("name", "world", "gait", "duration", "description"):
        table.add_column(col)
    for name in builtin_names():
        sc = load_scenario(name)
        table.add_row(name, sc.world.type, sc.gait.type, f"{sc.duration:.0f} s", sc.description)
    console.print(table)


def simulate_command(
    scenario: Optional[str] = typer.Argument(None, help="A built-in scenario name or a scenario YAML file."),
    output: Optional[Path] = typer.Option(None, "-o", "--output", help="Directory to write the recording into."),
    fmt: str = typer.Option("mcap", "--format", help="mcap (ROS 2) or bag1 (ROS 1)."),
    list_: bool = typer.Option(False, "--list", help="List the built-in scenarios and exit."),
    stats: bool = typer.Option(False, "--stats", help="Print generation speed and size on disk."),
    workers: Optional[int] = typer.Option(None, "--workers", help="Worker processes (default: up to 2 cores)."),
) -> None:
    """Simulate a legged robot's recording (LiDAR, stereo, IMU, joints) with ground truth."""
    from . import ScenarioError, run

    if list_:
        _list()
        return
    if scenario is None or output is None:
        console.print("[red]give a SCENARIO and -o DIR (or --list)[/red]")
        raise typer.Exit(2)
    with Progress(TextColumn("[bold]{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                  TimeElapsedColumn(), TimeRemainingColumn(), console=console, transient=True,
                  auto_refresh=False) as bar:  # no refresh thread: worker processes are forked
        task = bar.add_task(f"simulating {scenario}", total=1.0)
        bar.refresh()

        def advance(fraction: float) -> None:
            bar.update(task, completed=fraction)
            bar.refresh()

        try:
            result = run(scenario, output, fmt, progress=advance, workers=workers)
        except ScenarioError as e:
            console.print(f"[red]error:[/red] {e}")
            raise typer.Exit(2)
        except OSError as e:
            console.print(f"[red]error:[/red] cannot write {output}: {e}")
            raise typer.Exit(1)
    console.print(f"wrote {result.recording}, groundtruth.tum, calibration.yaml, scenario.yaml, simulator.yaml "
                  f"in {result.out_dir}")
    if stats:
        console.print(format_stats(result))
