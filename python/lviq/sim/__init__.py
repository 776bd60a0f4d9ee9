"""lviq.sim: a legged-robot recording simulator with ground truth (LiDAR, stereo, IMU, joints).

MuJoCo renders offscreen on the CPU: MUJOCO_GL defaults to EGL (Mesa's llvmpipe) and must be
set before mujoco is first imported, hence here. The rest loads on first use, so the `lviq`
command starts without MuJoCo.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

_EXPORTS = {
    "simulate": "engine", "run": "engine", "SimResult": "engine", "Plan": "engine_plan",
    "SIMULATOR_REVISION": "engine", "recording_revision": "engine",
    "Scenario": "scenario", "ScenarioError": "scenario", "load_scenario": "scenario", "builtin_names": "scenario",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'lviq.sim' has no attribute {name!r}")
    from importlib import import_module

    return getattr(import_module(f"{__name__}.{_EXPORTS[name]}"), name)
