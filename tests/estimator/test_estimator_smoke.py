"""The estimator on the simulator's `smoke` recording (10 s trot on a campus loop with a slip),
through lviq.pipeline and scored by lviq.eval: ATE bounds per mode."""

from __future__ import annotations

import pytest

from lviq.pipeline import Pipeline, build_config
from lviq.trajectory import read_tum

eval_ = pytest.importorskip("lviq.eval")


# Bounds ~3x what the modes reach on this recording (`lviq run <smoke>/recording.mcap --mode M`):
# lio/liko ~2 mm, legs ~8 mm ATE RMSE over the 4.3 m path. A broken update is off by decimetres.
@pytest.mark.parametrize("mode, bound", [("lio", 0.01), ("liko", 0.01), ("legs", 0.03)])
def test_ate_on_the_smoke_recording(smoke_dir, mode, bound):
    recording = smoke_dir / "recording.mcap"
    config, _ = build_config(recording, mode=mode)
    result = Pipeline(config).run(recording)
    modules = {e.module for e in result.estimates}
    assert ({"lio"} if mode == "lio" else {"liko"} if mode == "liko" else {"legs"}) <= modules
    gt = read_tum(smoke_dir / "groundtruth.tum")
    score = eval_.evaluate(result.trajectory, gt)
    assert len(result.trajectory) >= 80
    assert score.ate_rmse_m < bound, score.ate_rmse_m


def test_the_front_ends_opencv_threads_do_not_change_the_trajectory(smoke_dir):
    # OpenCV's loops on its worker threads or on the front end's own (the default): the same
    # tracks, so the same estimates to the bit.
    recording = smoke_dir / "recording.mcap"
    runs = []
    for threads in (False, True):
        config, _ = build_config(recording, mode="vio", overrides=[f"viko.opencv_threads={str(threads).lower()}"],
                                 options={"max_seconds": 4.0})
        result = Pipeline(config).run(recording)
        assert sum(e.module == "vio" for e in result.estimates) > 20
        runs.append(result.trajectory)
    assert (runs[0].positions == runs[1].positions).all() and (runs[0].quaternions == runs[1].quaternions).all()
