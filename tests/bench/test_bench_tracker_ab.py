"""`python -m lviq.bench.tracker_ab`: two tracker settings interleaved on the same frames."""

from __future__ import annotations

import re

import pytest

from lviq.bench import tracker_ab


def test_both_settings_track_and_the_ratio_is_printed(smoke_dir, capsys):
    assert tracker_ab.main(["--recording", str(smoke_dir), "--frames", "20",
                            "--b", "klt_max_iterations=10", "--b", "klt_epsilon=0.03"]) == 0
    out = capsys.readouterr().out
    assert "A (defaults)" in out and "B (klt_max_iterations=10, klt_epsilon=0.03)" in out
    features = [float(x) for x in re.findall(r"([\d.]+) features per frame", out)]
    assert len(features) == 2 and min(features) > 50
    assert re.search(r"B/A: [\d.]+ of the CPU \(means\), 20 frames", out)


def test_the_settings_reach_the_tracker():
    o = tracker_ab.tracker_options(["klt_max_iterations=7", "klt_epsilon=0.05", "equalize=false"])
    assert (o.klt_max_iterations, o.klt_epsilon, o.equalize) == (7, 0.05, False)


@pytest.mark.parametrize("item, words", [("klt_iterations=3", "klt_max_iterations"), ("window_size", "NAME=VALUE"),
                                         ("window_size=big", "not an integer"), ("window_size=10.5", "not an integer"),
                                         ("klt_epsilon=small", "not a number"), ("equalize=maybe", "not true or false")])
def test_a_bad_setting_is_one_line_not_a_traceback(item, words, capsys, tmp_path):
    assert tracker_ab.main(["--recording", str(tmp_path), "--b", item]) == 2
    assert words in capsys.readouterr().err
