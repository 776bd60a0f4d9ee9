"""The README's "Usage" section, run as written: its `lviq` commands in order (a fresh smoke
recording), then its Python block, so the first thing a user reads cannot drift from the code."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def usage_blocks() -> tuple:
    """(the lviq command lines of the Usage section's bash block, its Python block)."""
    text = README.read_text()
    section = text.split("\n## Usage\n", 1)[1].split("\n## ", 1)[0]
    bash = re.search(r"```bash\n(.*?)```", section, re.S).group(1)
    python = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    commands = [line.split("#", 1)[0].split() for line in bash.splitlines() if line.startswith("lviq ")]
    return commands, python


def test_the_usage_section_runs_as_written(simulator, tmp_path):
    pytest.importorskip("evo")
    commands, python = usage_blocks()
    assert [c[1] for c in commands] == ["--version", "simulate", "info", "run", "eval"]
    for args in commands:
        done = subprocess.run([sys.executable, "-m", "lviq", *args[1:]], cwd=tmp_path, capture_output=True, text=True)
        assert done.returncode == 0, f"{' '.join(args)}: {done.stderr[-2000:]}"
    for name in ("trajectory.tum", "metrics.json", "timing.json", "trajectory.png", "run.rrd"):
        assert (tmp_path / "run" / "out" / name).is_file(), name
    assert "ATE translation" in done.stdout  # the last command: lviq eval
    done = subprocess.run([sys.executable, "-c", python], cwd=tmp_path, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    poses, realtime = done.stdout.split()[:2]
    assert int(poses) > 100 and float(realtime) > 0
