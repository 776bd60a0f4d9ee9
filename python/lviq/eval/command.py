"""`lviq eval EST GT`: the command behind the CLI (registered in lviq/cli.py). evo and
matplotlib are imported only when the command runs, so `lviq --help` stays fast."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.table import Table

USER_ERROR = 2


def _fail(message: str) -> None:
    # typer.echo, not rich: one line however long, and no markup surprises in file names.
    typer.echo(f"lviq eval: error: {message}", err=True)
    raise typer.Exit(USER_ERROR)


def result_table(result) -> Table:
    """The console summary of an `EvalResult`."""
    table = Table(title=f"{Path(result.est_name).name} vs {Path(result.gt_name).name}", title_justify="left")
    table.add_column("metric", style="bold")
    table.add_column("rmse", justify="right")
    for key in ("mean", "median", "std", "min", "max"):
        table.add_column(key, justify="right")

    def row(label: str, prefix: str, unit: str) -> None:
        values = [getattr(result, f"{prefix}_{k}_{unit}") for k in ("rmse", "mean", "median", "std", "min", "max")]
        if values[0] is not None:
            table.add_row(label, *(f"{v:.4f}" for v in values))

    s, align = result.settings, result.alignment
    row("ATE translation (m)", "ate", "m")
    delta = f"{s.delta:g} {dict(m='m', f='frames', d='deg', r='rad')[s.delta_unit]}"
    pairs = "all pairs" if s.all_pairs else "consecutive pairs"
    row(f"RPE translation (m), Δ {delta}", "rpe_trans", "m")
    row(f"RPE rotation (deg), Δ {delta}", "rpe_rot", "deg")
    aligned = align.describe() + ("" if align.method == "none" else ", no scale")
    table.caption = (f"{result.n_poses} associated poses (est {result.n_est}, gt {result.n_gt}), "
                     f"gt path {result.path_length_m:.2f} m; {aligned}; RPE {result.rpe_n_pairs} {pairs}; "
                     f"evo {result.evo_version}")
    table.caption_justify = "left"
    return table


def eval_command(
    est: Path = typer.Argument(..., help="Estimated trajectory (TUM, KITTI or EuRoC csv)."),
    gt: Path = typer.Argument(..., help="Ground-truth trajectory (TUM, KITTI or EuRoC csv)."),
    fmt: str = typer.Option("auto", "--format", help="auto | tum | kitti | euroc (auto: .csv is EuRoC, "
                            "else by the number of columns, per file)."),
    times: Optional[Path] = typer.Option(None, "--times", help="KITTI times file (one stamp per line) "
                                         "giving KITTI inputs their stamps."),
    max_diff: float = typer.Option(0.01, "--max-diff", help="Max. stamp difference (s) to associate poses."),
    align_first: Optional[int] = typer.Option(None, "--align-first", help="SE(3) Umeyama on the first N "
                                              "associated poses (default 500: the paper's protocol)."),
    align_seconds: Optional[float] = typer.Option(None, "--align-seconds", help="SE(3) Umeyama on the "
                                                  "associated poses of the first S seconds (the same motion "
                                                  "whatever the estimate's pose rate)."),
    align_all: bool = typer.Option(False, "--align-all", help="SE(3) Umeyama on all associated poses."),
    no_align: bool = typer.Option(False, "--no-align", help="No alignment."),
    delta: float = typer.Option(1.0, "--delta", help="RPE pair distance, in --delta-unit."),
    delta_unit: str = typer.Option("m", "--delta-unit", help="evo's units: m (path metres), f (frames), "
                                   "d (degrees), r (radians)."),
    all_pairs: bool = typer.Option(False, "--all-pairs", help="RPE over all pairs, not consecutive ones."),
    json_out: Optional[Path] = typer.Option(None, "--json", help="Write the full result (settings, "
                                            "statistics, per-pose errors) to this JSON file."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write the trajectory figure (e.g. trajectory.png)."),
) -> None:
    """ATE and RPE of an estimate against ground truth, computed by evo.

    Poses are associated by stamp, SE(3)-aligned with Umeyama's method on the first 500
    (the paper's protocol), then APE translation and RPE translation/rotation are reported."""
    if sum([align_first is not None, align_seconds is not None, align_all, no_align]) > 1:
        _fail("choose one of --align-first N, --align-seconds S, --align-all, --no-align")
    from pydantic import ValidationError

    try:
        from lviq.eval import EvalInputError, EvalSettings, evaluate_files, plot_trajectories
    except ImportError as exc:
        _fail(f"the eval extra is missing ({exc.name}): pip install 'lviq[eval]'")
    try:
        settings = EvalSettings(
            max_diff_s=max_diff,
            align="none" if no_align else "all" if align_all else
            "first_seconds" if align_seconds is not None else "first_n",
            n_to_align=500 if align_first is None else align_first,
            **({} if align_seconds is None else {"seconds_to_align": align_seconds}), delta=delta,
            delta_unit=delta_unit, all_pairs=all_pairs)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(map(str, first["loc"]))
        msg = first["msg"].removeprefix("Value error, ")
        _fail(f"invalid option {where}: {msg}" if where else f"invalid options: {msg}")
    try:
        result = evaluate_files(est, gt, settings, fmt=fmt, times=times)
    except EvalInputError as exc:
        _fail(str(exc))

    console = Console()
    console.print(result_table(result))
    for warning in result.warnings:
        console.print(f"[yellow]warning:[/] {warning}", markup=True, highlight=False)
    try:
        if json_out is not None:
            result.write_json(json_out)
            console.print(f"result written to {json_out}", highlight=False)
        if plot is not None:
            plot_trajectories(result, plot)
            console.print(f"figure written to {plot}", highlight=False)
    except OSError as exc:
        _fail(f"cannot write {exc.filename}: {exc.strerror}")
