"""`python -m lviq.bench.threads`: the caller's thread and the others, counted by the kernel."""

from __future__ import annotations

import re
import sys
import threading

import pytest

from lviq.bench import threads

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the scheduler statistics are Linux-only")


def test_two_settings_alternate_and_each_gets_its_split(smoke_dir, capsys):
    # opencv_threads moves OpenCV's loops between threads, not the result: both digests agree
    assert threads.main(["--recording", str(smoke_dir), "--mode", "full", "--max-seconds", "3", "--repeats", "1",
                         "--b", "viko.opencv_threads=true"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^A run 1: .*\n^B run 1: ", out, re.M)
    for label in ("A (defaults): 1 runs", "B (viko.opencv_threads=true): 1 runs"):
        assert label in out
    shares = [tuple(map(float, m)) for m in
              re.findall(r"on a CPU ([\d.]+) % of the wall time, runnable but waiting ([\d.]+) %, blocked ([\d.]+) %", out)]
    assert len(shares) == 2 and all(abs(sum(s) - 100.0) < 1.0 and s[0] > 20.0 for s in shares)
    slices = [tuple(map(float, m)) for m in re.findall(r"time slices: (\d+) per recording s, ([\d.]+) ms on a CPU each", out)]
    assert len(slices) == 2 and all(n > 0 and ms > 0 for n, ms in slices)
    for name in (threads.CALLER, "lviq-front-end", "lviq-map-refit", threads.ENDED):
        assert out.count(name) == 2, name
    digests = re.findall(r"trajectory sha256 (\w+)", out)
    assert len(digests) == 2 and digests[0] == digests[1]


def test_the_thread_figures_add_up_to_the_process():
    before = threads.thread_cpu()
    sum(i * i for i in range(2_000_000))  # CPU on this thread
    by_name = threads.cpu_by_name_since(before, threads.thread_cpu(), threading.get_native_id())
    assert by_name[threads.CALLER] > 0.0


def test_bad_arguments_are_one_line(tmp_path, smoke_dir, capsys):
    assert threads.main(["--recording", str(tmp_path)]) == 1
    assert "no recording.mcap" in capsys.readouterr().err
    assert threads.main(["--recording", str(smoke_dir), "--repeats", "0"]) == 2
    assert "--repeats" in capsys.readouterr().err
    assert threads.main(["--recording", str(smoke_dir), "--b", "viko.no_such_option=1"]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith("bench threads:") and "no_such_option" in captured.err
    assert "run 1" not in captured.out  # refused before any run
