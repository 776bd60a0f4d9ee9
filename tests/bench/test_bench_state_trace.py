"""`python -m lviq.bench.state_trace`: the filter's state against the calibration and the ground truth."""

from __future__ import annotations

import re

from lviq.bench import state_trace


def test_the_state_is_read_along_the_recording(smoke_dir, capsys):
    assert state_trace.main(["--recording", str(smoke_dir), "--mode", "full", "--every", "2"]) == 0
    out = capsys.readouterr().out
    rows = [line.split("|") for line in out.splitlines() if line.count("|") == 4 and "permil" not in line]
    readings = [row[2] for row in rows]
    assert len(readings) >= 3, out
    # the stereo baseline the window estimates stays near the calibration's (per mille)
    assert all(abs(float(b)) < 20.0 for b in readings)
    rms = re.search(r"velocity error RMS x y z \[\s*([\d.]+)", out)
    assert rms and float(rms[1]) < 50.0  # mm/s along x, the smoke walk's direction
    assert re.search(r"0- +10 s: mean velocity error x", out)
    # along the walk the position's error since the first reading stays within a few σ of the filter's
    position = re.search(r"0- +10 s: position error since the first reading x\s*([-+\d.]+) .* sigma x\s*([\d.]+)", out)
    assert position, out
    assert abs(float(position[1])) < 20.0 and 0.0 < float(position[2]) < 20.0  # mm
    largest = re.search(r"position error over sigma, largest x y z \[\s*([\d.]+)", out)
    assert largest and float(largest[1]) < 10.0


def test_bad_arguments_are_one_line(tmp_path, smoke_dir, capsys):
    assert state_trace.main(["--recording", str(tmp_path)]) == 1
    assert "needs recording.mcap" in capsys.readouterr().err
    assert state_trace.main(["--recording", str(smoke_dir), "--every", "0"]) == 2
    assert "--every" in capsys.readouterr().err
    assert state_trace.main(["--recording", str(smoke_dir), "--set", "viko.no_such_option=1"]) == 2
    assert "no_such_option" in capsys.readouterr().err
