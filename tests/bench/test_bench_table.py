"""`lviq bench` on the simulator's smoke recording: the real estimator (lio, legs), KISS-ICP,
bench.md / bench.json, and the CLI's user errors. (The camera modes are run end to end in
tests/pipeline/test_pipeline_viko.py; here they would only add a minute.)"""

from __future__ import annotations

import json
import math

import pytest
from typer.testing import CliRunner

from lviq.cli import app

pytest.importorskip("lviq.eval")
pytest.importorskip("kiss_icp")


def _smoke_cache(smoke_dir, cache):
    """`cache` holding the session's smoke recording, so the bench reuses it."""
    cache.mkdir(exist_ok=True)
    (cache / "smoke").symlink_to(smoke_dir, target_is_directory=True)
    return cache


@pytest.fixture(scope="module")
def bench_out(smoke_dir, tmp_path_factory):
    """One `lviq bench` run whose cache holds the session's smoke recording (reused, not re-simulated)."""
    cache = _smoke_cache(smoke_dir, tmp_path_factory.mktemp("cache"))
    out = tmp_path_factory.mktemp("bench")
    result = CliRunner().invoke(app, ["bench", "--scenarios", "smoke", "--modes", "lio,legs",
                                      "--cache", str(cache), "--out", str(out)])
    assert result.exit_code == 0, result.output
    return out, result.output


def test_reuses_the_cached_recording(bench_out, smoke_dir):
    _, output = bench_out
    assert "cached recording" in output and "simulating" not in output


def test_json_rows_hold_real_scores(bench_out):
    out, _ = bench_out
    rows = {r["method"]: r for r in json.loads((out / "bench.json").read_text())["rows"]}
    assert set(rows) == {"lio", "legs", "kiss_icp"}
    # The estimator's bounds of tests/estimator (lio ~2 mm, legs ~8 mm on the smoke recording).
    assert rows["lio"]["ate_rmse_m"] < 0.01 and rows["legs"]["ate_rmse_m"] < 0.03
    for method in ("lio", "legs", "kiss_icp"):
        assert rows[method]["unavailable"] is None
        assert math.isfinite(rows[method]["ate_rmse_m"]) and rows[method]["poses"] >= 80
        assert rows[method]["realtime_factor"] > 0
    # KISS-ICP (LiDAR only) ~5 cm here; a wrong LiDAR-to-IMU conversion is off by metres.
    assert rows["kiss_icp"]["ate_rmse_m"] < 1.0
    assert rows["lio"]["timing_ms"]["liko_update"]["calls"] >= 80
    assert rows["kiss_icp"]["timing_ms"]["kiss_icp_scan"]["calls"] >= 80


def test_rows_are_aligned_over_the_first_50_s_and_their_trajectories_kept(bench_out, smoke_dir):
    """Each row's trajectory is written beside the table, and `lviq eval --align-seconds 50` on it
    gives the row's ATE (the smoke recording is 10 s, so its 50 s are all of it: the ATE aligned
    over all poses is the same figure)."""
    from lviq.eval import EvalSettings, evaluate_files

    out, _ = bench_out
    rows = {r["method"]: r for r in json.loads((out / "bench.json").read_text())["rows"]}
    for method in ("lio", "legs", "kiss_icp"):
        path = out / "trajectories" / f"smoke_{method}.tum"
        again = evaluate_files(path, smoke_dir / "groundtruth.tum",
                               EvalSettings(align="first_seconds", seconds_to_align=50.0))
        assert again.ate_rmse_m == pytest.approx(rows[method]["ate_rmse_m"], rel=1e-6)
        assert rows[method]["ate_all_aligned_rmse_m"] == pytest.approx(rows[method]["ate_rmse_m"], rel=1e-9)
    assert "first 50 s" in (out / "bench.md").read_text()


def test_markdown_table(bench_out):
    out, _ = bench_out
    md = (out / "bench.md").read_text()
    assert "| method | smoke |" in md
    rows = json.loads((out / "bench.json").read_text())["rows"]
    lio = next(r for r in rows if r["method"] == "lio")
    assert f"| lio | {lio['ate_rmse_m']:.4f}/{lio['rpe_trans_rmse_m']:.4f} |" in md
    assert "| smoke | kiss_icp | kiss_icp_scan |" in md


@pytest.mark.parametrize("args, word", [(["--scenarios", "nowhere"], "nowhere"),
                                        (["--modes", "lio,teleport"], "teleport"),
                                        (["--repeats", "0"], "--repeats")])
def test_unknown_scenario_or_mode_is_a_one_line_error(args, word, tmp_path):
    result = CliRunner().invoke(app, ["bench", *args, "--cache", str(tmp_path), "--out", str(tmp_path)])
    assert result.exit_code == 2
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and word in lines[0] and lines[0].startswith("lviq bench: error:"), result.output
    assert "Traceback" not in result.output and isinstance(result.exception, SystemExit)


def test_a_stale_cache_is_simulated_again(smoke_dir, tmp_path):
    """The real simulator: a folder whose scenario.yaml and simulator revision match is used as
    it is (placeholder files in it stay); one made by another simulator revision is simulated
    again (one more smoke run, ~30 s of CPU), says why, and, the simulator being deterministic,
    holds the session's smoke recording byte for byte."""
    import filecmp
    import shutil

    import yaml

    from lviq.bench.command import cached_recording
    from lviq.sim import SIMULATOR_REVISION

    folder = tmp_path / "smoke"
    folder.mkdir()
    for name in ("recording.mcap", "groundtruth.tum"):
        (folder / name).write_bytes(b"placeholder")
    for name in ("scenario.yaml", "simulator.yaml"):
        shutil.copy(smoke_dir / name, folder / name)
    said = []
    assert cached_recording("smoke", tmp_path, echo=said.append) == folder  # matches: reused
    assert (folder / "recording.mcap").read_bytes() == b"placeholder" and "cached recording" in said[-1]

    (folder / "simulator.yaml").write_text(yaml.safe_dump({"revision": SIMULATOR_REVISION + 1}))
    assert cached_recording("smoke", tmp_path, echo=said.append) == folder
    assert "simulating into" in said[-1]
    assert f"made by revision {SIMULATOR_REVISION + 1}, this is simulator revision {SIMULATOR_REVISION}" in said[-1]
    for name in ("recording.mcap", "groundtruth.tum", "scenario.yaml", "simulator.yaml"):
        assert filecmp.cmp(folder / name, smoke_dir / name, shallow=False), name
    assert cached_recording("smoke", tmp_path, echo=said.append) == folder and "cached recording" in said[-1]


def test_stale_reason(smoke_dir, tmp_path):
    """What makes a cached folder stale, without simulating: a missing recording, another
    scenario, another simulator revision, or no revision at all (a cache from before revisions
    were recorded)."""
    import shutil

    import yaml

    from lviq.bench.command import stale_reason
    from lviq.sim import SIMULATOR_REVISION, load_scenario, recording_revision

    want = load_scenario("smoke").model_dump()
    folder = tmp_path / "smoke"
    folder.mkdir()
    assert stale_reason(folder, want) == "no cached recording"
    for name in ("recording.mcap", "groundtruth.tum"):
        (folder / name).write_bytes(b"placeholder")
    for name in ("scenario.yaml", "simulator.yaml"):
        shutil.copy(smoke_dir / name, folder / name)
    assert recording_revision(folder) == SIMULATOR_REVISION >= 1
    assert stale_reason(folder, want) is None
    assert "scenario.yaml differs" in stale_reason(folder, {**want, "seed": want["seed"] + 1})

    (folder / "simulator.yaml").write_text(yaml.safe_dump({"revision": SIMULATOR_REVISION + 1}))
    assert f"made by revision {SIMULATOR_REVISION + 1}," in stale_reason(folder, want)
    for text in ("revision: [1]\n", ": not yaml: [\n"):  # unreadable: no revision
        (folder / "simulator.yaml").write_text(text)
        assert recording_revision(folder) == 0 and "before revisions were recorded" in stale_reason(folder, want)
    (folder / "simulator.yaml").unlink()
    assert recording_revision(folder) == 0
    assert stale_reason(folder, want) == ("the cached recording was made by a simulator from before revisions were "
                                          f"recorded, this is simulator revision {SIMULATOR_REVISION}")


def test_repeats_give_the_median_time_and_check_the_trajectories(smoke_dir, tmp_path):
    """`--repeats 3`: each method runs three times in rounds; the row holds every run's realtime
    factor and their median, the estimator's runs are the same trajectory to the bit (no note),
    and the table gives the range."""
    import numpy as np

    cache = _smoke_cache(smoke_dir, tmp_path / "cache")
    out = tmp_path / "bench"
    result = CliRunner().invoke(app, ["bench", "--scenarios", "smoke", "--modes", "lio", "--no-kiss-icp",
                                      "--repeats", "3", "--max-seconds", "4", "--cache", str(cache),
                                      "--out", str(out)])
    assert result.exit_code == 0, result.output
    bench = json.loads((out / "bench.json").read_text())
    assert bench["repeats"] == 3
    (row,) = bench["rows"]
    assert row["repeats"] == 3 and len(row["realtime_factors"]) == 3
    assert row["realtime_factor"] == pytest.approx(float(np.median(row["realtime_factors"])))
    cpu = row["cpu_per_recording_s_runs"]
    assert len(cpu) == 3 and all(0.01 < c < 2.0 for c in cpu)  # lio on 2 cores: some, at most both
    assert row["cpu_per_recording_s"] == pytest.approx(float(np.median(cpu)))
    assert len(row["trajectory_digest"]) == 64
    assert not any("differ" in n for n in row["notes"]), row["notes"]
    md = (out / "bench.md").read_text()
    assert "3 runs)" in md and "first of 3 runs" in md
    assert f"| {row['cpu_per_recording_s']:.3f} ({min(cpu):.3f}-{max(cpu):.3f}) |" in md
    from lviq.trajectory import read_tum

    kept = read_tum(out / "trajectories" / "smoke_lio.tum")  # the first run's, whose scores the row has
    assert len(kept) == row["poses"]


def test_merged_repeats_say_when_the_trajectories_differ():
    from lviq.bench.table import BenchRow, merge_repeats

    def run(digest, ate, rtf, median_ms):
        return BenchRow("s", "m", ate_rmse_m=ate, realtime_factor=rtf, trajectory_digest=digest,
                        timing_ms={"viko": {"calls": 10, "median_ms": median_ms, "p95_ms": 2 * median_ms,
                                            "total_ms": 10 * median_ms}}, cpu_per_recording_s=1.0 / rtf)

    row = merge_repeats([run("a", 0.003, 2.0, 20.0), run("b", 0.004, 3.0, 10.0), run("a", 0.003, 2.5, 30.0)])
    assert row.repeats == 3 and row.realtime_factors == [2.0, 3.0, 2.5] and row.realtime_factor == 2.5
    assert row.cpu_per_recording_s_runs == [0.5, 1 / 3, 0.4] and row.cpu_per_recording_s == 0.4
    assert row.timing_ms["viko"] == {"calls": 10, "median_ms": 20.0, "p95_ms": 40.0, "total_ms": 200.0}
    assert row.ate_rmse_m == 0.003
    assert row.notes == ["the 3 runs' trajectories differ (ATE 3.00-4.00 mm); the scores are the first run's"]
    same = merge_repeats([run("a", 0.003, 2.0, 20.0), run("a", 0.003, 3.0, 10.0)])
    assert same.notes == [] and same.realtime_factor == 2.5


def test_seeds_draw_each_scenario_again_and_give_the_median_over_the_draws(smoke_dir, tmp_path):
    """`--seeds 1,2`: smoke's own draw (seed 1, reused from the cache) and a second one simulated
    with the simulator's noise and the world seeded by 2, each its own row and cache folder; the
    markdown adds each method's median ATE over the two."""
    import numpy as np
    import yaml

    cache = _smoke_cache(smoke_dir, tmp_path / "cache")
    out = tmp_path / "bench"
    result = CliRunner().invoke(app, ["bench", "--scenarios", "smoke", "--seeds", "1,2", "--modes", "lio",
                                      "--no-kiss-icp", "--cache", str(cache), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "smoke: cached recording" in result.output and "smoke@seed2: simulating into" in result.output
    drawn = yaml.safe_load((cache / "smoke@seed2" / "scenario.yaml").read_text())
    assert drawn["seed"] == 2 and drawn["world"]["seed"] == 2
    own = yaml.safe_load((smoke_dir / "scenario.yaml").read_text())
    assert {k: v for k, v in drawn.items() if k not in ("name", "seed", "world")} == \
        {k: v for k, v in own.items() if k not in ("name", "seed", "world")}  # path, gait, sensors as they are
    bench = json.loads((out / "bench.json").read_text())
    assert bench["seeds"] == [1, 2]
    rows = {r["scenario"]: r for r in bench["rows"]}
    assert set(rows) == {"smoke", "smoke@seed2"}
    assert rows["smoke"]["trajectory_digest"] != rows["smoke@seed2"]["trajectory_digest"]
    ate = [rows[s]["ate_rmse_m"] for s in ("smoke", "smoke@seed2")]
    assert all(a < 0.01 for a in ate)  # lio's bound on smoke, on the other draw too
    md = (out / "bench.md").read_text()
    assert "| method | smoke (2 draws) |" in md
    mm = [1e3 * a for a in ate]
    assert f"| lio | {float(np.median(mm)):.2f} ({min(mm):.2f}-{max(mm):.2f}, 2) |" in md


def test_the_scenarios_own_seed_is_its_own_draw_and_bad_seeds_are_one_line():
    from lviq.bench.command import scenario_draw
    from lviq.sim import load_scenario

    assert scenario_draw("corridor_trot", 21) == ("corridor_trot", load_scenario("corridor_trot").model_dump())
    assert scenario_draw("corridor_trot")[0] == "corridor_trot"
    label, drawn = scenario_draw("corridor_trot", 22)
    assert label == "corridor_trot@seed22" and drawn["seed"] == 22 and drawn["world"]["seed"] == 22
    for bad in ("x", "-3", "1.5"):
        result = CliRunner().invoke(app, ["bench", "--seeds", bad])
        lines = [line for line in result.output.splitlines() if line.strip()]
        assert result.exit_code == 2 and len(lines) == 1 and "--seeds" in lines[0], result.output


def test_config_and_set_reach_every_run_layered_as_lviq_run_does(bench_out, smoke_dir, tmp_path):
    """`--config FILE` and `--set` apply to every mode's run: one iteration of LIKO's update per
    scan changes lio's trajectory; `--set` over the file's value (back to the default 5) gives the
    default run's trajectory again. bench.json and bench.md's title say what was set."""
    out_default, _ = bench_out
    default = {r["method"]: r for r in json.loads((out_default / "bench.json").read_text())["rows"]}["lio"]
    cache = _smoke_cache(smoke_dir, tmp_path / "cache")
    config = tmp_path / "one_iteration.yaml"
    config.write_text("liko:\n  max_iterations: 1\n")
    digests = {}
    for name, extra in (("file", []), ("file_then_set", ["--set", "liko.max_iterations=5"])):
        out = tmp_path / name
        result = CliRunner().invoke(app, ["bench", "--scenarios", "smoke", "--modes", "lio", "--no-kiss-icp",
                                          "--cache", str(cache), "--out", str(out), "--config", str(config),
                                          *extra])
        assert result.exit_code == 0, result.output
        bench = json.loads((out / "bench.json").read_text())
        assert bench["config_file"] == str(config) and bench["overrides"] == extra[1:]
        assert (out / "bench.md").read_text().startswith(f"# lviq bench --config {config}" +
                                                         "".join(f" --set {o}" for o in extra[1:]) + "\n")
        digests[name] = bench["rows"][0]["trajectory_digest"]
    assert digests["file"] != default["trajectory_digest"]
    assert digests["file_then_set"] == default["trajectory_digest"]


def test_bad_config_or_set_is_one_line_before_anything_runs(tmp_path):
    for args in (["--set", "liko.no_such_key=1"], ["--set", "liko.max_iterations=-1"],
                 ["--config", str(tmp_path / "missing.yaml")]):
        result = CliRunner().invoke(app, ["bench", "--scenarios", "smoke", "--cache", str(tmp_path / "cache"), *args])
        lines = [line for line in result.output.splitlines() if line.strip()]
        assert result.exit_code == 2 and len(lines) == 1 and lines[0].startswith("lviq bench: error:"), result.output
    assert not (tmp_path / "cache").exists()  # nothing simulated
