"""Fixtures shared by every test folder: the simulator's `smoke` recording, generated once per
test session (skipped without the `sim` extra or the robot models)."""

from __future__ import annotations

from pathlib import Path

import pytest

try:  # first, before any test module loads mujoco: lviq.sim picks the headless GL backend
    import lviq.sim  # noqa: F401
except ImportError:  # no `sim` extra: smoke_dir skips
    pass


@pytest.fixture(scope="session")
def simulator() -> None:
    """Skips unless the simulator can run here (the `sim` extra and the robot models)."""
    pytest.importorskip("mujoco")
    pytest.importorskip("cv2")
    from lviq.sim import ScenarioError
    from lviq.sim.robot import find_urdf

    try:
        find_urdf("go1")
    except ScenarioError as e:
        pytest.skip(f"robot models not available: {e}")


@pytest.fixture(scope="session")
def smoke_dir(simulator, tmp_path_factory) -> Path:
    from lviq.sim import simulate

    return simulate("smoke", tmp_path_factory.mktemp("smoke"))
