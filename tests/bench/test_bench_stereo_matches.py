"""`python -m lviq.bench.stereo_matches`: the tracker's stereo matches on real images and
against the simulator's rendered depth."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from lviq.bench import stereo_matches

EUROC = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "euroc_v101_micro"


@pytest.mark.skipif(not (EUROC / "mav0").is_dir(), reason=f"EuRoC fragment not found at {EUROC}")
def test_on_real_images_the_default_window_puts_no_match_behind_the_rig(capsys):
    assert stereo_matches.main(["--data", str(EUROC), "--windows", "21"]) == 0
    out = capsys.readouterr().out
    m = re.search(r"window 21: (\d+) matches in 20 frames, (\d+) behind the rig, "
                  r"vertical disparity median ([\d.]+) px, p95 ([\d.]+) px", out)
    assert m, out
    matched, behind, median, p95 = int(m[1]), int(m[2]), float(m[3]), float(m[4])
    assert matched > 1500 and behind == 0 and median < 0.2 and p95 < 0.8


def test_against_the_rendered_depth_the_disparities_are_unbiased(smoke_dir, capsys):
    assert stereo_matches.main(["--recording", str(smoke_dir), "--from", "2", "--to", "4", "--windows", "21",
                                "--every", "10"]) == 0
    out = capsys.readouterr().out
    m = re.search(r"window 21: (\d+) matches, right-x error median ([-+][\d.]+) px, disparity ([-+][\d.]+) permil", out)
    assert m, out
    assert int(m[1]) > 100 and abs(float(m[2])) < 0.1  # a calibration or rendering mismatch would be a bias


def test_bad_arguments_are_one_line(tmp_path, capsys):
    assert stereo_matches.main(["--windows", "a,b"]) == 2
    assert capsys.readouterr().err.startswith("bench stereo_matches: --windows")
    assert stereo_matches.main(["--recording", str(tmp_path)]) == 1
    assert "not a simulator scenario folder" in capsys.readouterr().err
    assert stereo_matches.main(["--data", str(tmp_path)]) == 1
    assert "no EuRoC fragment" in capsys.readouterr().err
