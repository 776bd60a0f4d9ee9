"""`python -m lviq.bench.viko --recording DIR`: the per-frame VIKO split and the ATE of a mode on
a simulator recording (smoke, its first 3 s)."""

from __future__ import annotations

import re

from lviq.bench import viko as bench_viko


def test_the_split_and_the_ate_are_printed(smoke_dir, capsys):
    assert bench_viko.main(["--recording", str(smoke_dir), "--mode", "vio", "--max-seconds", "3",
                            "--align-seconds", "2"]) == 0
    out = capsys.readouterr().out
    solved = int(re.search(r"(\d+) frames solved", out).group(1))
    assert solved > 10  # 15 Hz over the 3 s, after the static initialisation
    for label in ["of which Jacobians", "covariance", "slide", "CPU", "ATE first 2 s aligned", "ATE all poses aligned"]:
        assert label in out, label
    ate_mm = float(re.search(r"ATE all poses aligned\s+([\d.]+) mm", out).group(1))
    assert 0.0 < ate_mm < 100.0


def test_a_missing_recording_is_an_error_not_a_traceback(tmp_path, capsys):
    assert bench_viko.main(["--recording", str(tmp_path)]) == 1
    assert "no recording.mcap" in capsys.readouterr().err
