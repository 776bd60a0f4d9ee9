"""`lviq run` user errors: one line on stderr, exit code 2, no traceback (one through a real
process, the others in-process)."""

from __future__ import annotations

import subprocess
import sys

import pytest
import yaml
from typer.testing import CliRunner

from lviq.cli import app


@pytest.fixture
def recording(tmp_path):
    """An existing recording path with a calibration beside it: errors come before it is read."""
    rec = tmp_path / "recording.mcap"
    rec.write_bytes(b"")
    (tmp_path / "calibration.yaml").write_text(yaml.safe_dump({"robot": {"name": "go1"}}))
    return rec


def _run(*args):
    result = CliRunner().invoke(app, ["run", *map(str, args)])
    return result.exit_code, result.stderr


def test_missing_recording_through_a_real_process(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "lviq", "run", str(tmp_path / "absent.mcap"), "-o",
                           str(tmp_path / "out")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"lviq run: error: {tmp_path / 'absent.mcap'}: no such file or folder"
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("args, message", [
    (["--preset", "go7"], "unknown preset 'go7'"),
    (["--mode", "fast"], "unknown mode 'fast'; modes: lio, liko, vio, viko, legs, full, full_no_legs, full_no_depth"),
    (["--set", "liko.max_iter=3"], "--set liko.max_iter: unknown key 'max_iter'; liko has: max_iterations"),
    (["--set", "liko.max_iterations=-1"], "liko.max_iterations: Input should be greater than 0"),
    (["--set", "noequals"], "--set 'noequals': expected KEY=VALUE"),
    (["--config", "absent.yaml"], "config file absent.yaml: no such file"),
    (["--gt", "absent.tum"], "ground truth absent.tum: no such file"),
    (["--max-seconds", "-3"], "pipeline.max_seconds: Input should be greater than 0"),
    (["--playback-rate", "0"], "pipeline.playback_rate: Input should be greater than 0"),
])
def test_user_errors_are_one_line_with_exit_code_2(recording, tmp_path, args, message):
    code, err = _run(recording, "-o", tmp_path / "out", *args)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("lviq run: error: ") and message in lines[0], err
    assert "Traceback" not in err


def test_output_is_required(recording):
    code, err = _run(recording)
    assert code == 2 and "--output" in err
