"""`lviq.bench.liko` times the core in two regimes: through the Pipeline (reader on a thread beside
it) and fed from memory. Feeding from memory must not change the estimate, only who competes
for the cores; the per-scan phases it times are the pipeline's."""

from __future__ import annotations

import numpy as np

from lviq.bench.child_run import run_mode, run_mode_from_memory
from lviq.bench.liko import SCAN_PHASES, _per_scan_ms


def test_the_core_fed_from_memory_gives_the_pipelines_estimate(smoke_dir):
    piped = run_mode(smoke_dir, "liko")
    # A short window: several read-then-feed rounds, and a window edge inside the run.
    memory = run_mode_from_memory(smoke_dir, "liko", window_s=2.5)
    assert len(piped.stamps) > 50
    np.testing.assert_array_equal(memory.stamps, piped.stamps)
    np.testing.assert_array_equal(memory.positions, piped.positions)
    np.testing.assert_array_equal(memory.quaternions, piped.quaternions)
    assert memory.modules == piped.modules
    scans = int(np.isfinite(piped.health["scan_points"]).sum())
    for run in (piped, memory):
        ms = _per_scan_ms(run)
        assert set(SCAN_PHASES) <= set(ms)
        assert ms["scan_total"].size == scans
        assert np.all(ms["scan_total"] > 0)
    assert 0 < memory.wall_seconds and 0 < memory.cpu_seconds
    assert abs(memory.recording_seconds - piped.recording_seconds) < 1e-9
