"""What the pipeline does around the estimator, on the simulator's smoke recording and the real
`_core.Estimator`: which sensor goes where, joint order and velocities, stopping (max seconds,
Ctrl-C, a sensor that stops), what the core dropped, and the files of a run."""

from __future__ import annotations

import json
import re
from dataclasses import replace

import numpy as np
import pytest
import smoke_stream as ss

from lviq.datasets import GroundTruthPose, ImuSample, JointState, LidarScan, StereoFrame
from lviq.pipeline import ConfigError, Pipeline, build_config, write_outputs
from lviq.pipeline.pipeline import Playback
from lviq.pipeline.result import trajectory_of
from lviq.trajectory import read_tum

# Per mode, the measurement types the core must be given (paper's Table I structure).
FEEDS = {"lio": {"imu", "scans"}, "liko": {"imu", "scans", "joints"}, "legs": {"imu", "joints"},
         "vio": {"imu", "stereo"}, "viko": {"imu", "stereo", "joints"}, "full": {"imu", "scans", "joints", "stereo"},
         "full_no_legs": {"imu", "scans", "stereo"}, "full_no_depth": {"imu", "scans", "joints", "stereo"}}


@pytest.fixture()
def recording(smoke_dir):
    return smoke_dir / "recording.mcap"


def run_stream(recording, mode, measurements, **options):
    pipe = ss.pipeline(recording, mode, **options)
    for m in measurements:
        pipe.process(m)
    pipe.finish()
    return pipe


@pytest.mark.parametrize("mode", sorted(FEEDS))
def test_each_mode_feeds_only_its_sensors(mode, recording, camera_stream):
    head = [m for m in camera_stream if m.t - camera_stream[0].t <= 0.6]  # before initialisation: cheap
    try:
        pipe = ss.pipeline(recording, mode)
    except ConfigError as exc:
        pytest.skip(f"this build refuses mode {mode}: {exc}")
    for m in head:
        pipe.process(m)
    available = ss.counts(head)
    assert all(available.values()), available  # the recording has every sensor
    assert ss.fed(pipe) == {k: (n if k in FEEDS[mode] else 0) for k, n in available.items()}


def test_process_returns_the_estimates_each_measurement_completed(recording, lidar_stream):
    pipe = ss.pipeline(recording, "lio")
    returned = []
    for m in lidar_stream:
        new = pipe.process(m)
        assert all(e.t <= m.t + 1e-9 for e in new)
        returned += new
    returned += pipe.finish()
    assert returned == pipe.estimates
    # One estimate per scan the core could place (the others are counted as dropped), at its end.
    scan_ends = {round(m.t_end, 9) for m in lidar_stream if isinstance(m, LidarScan)}
    of_scans = [e for e in returned if round(e.t, 9) in scan_ends]
    assert len(of_scans) == len(scan_ends) - pipe.estimator.counters()["scans_before_init"] >= 15
    assert len(pipe.trajectory) == len({e.t for e in returned})


def test_16_bit_images_reach_the_core_as_their_high_byte(recording, camera_stream):
    def as_16_bit(m):  # the same picture with a low byte the core must not see
        if not isinstance(m, StereoFrame):
            return m
        return replace(m, left=(m.left.astype(np.uint16) << 8) | 0x5A, right=(m.right.astype(np.uint16) << 8) | 0xA5)

    try:
        eight = run_stream(recording, "vio", camera_stream)
    except ConfigError as exc:
        pytest.skip(f"this build refuses mode vio: {exc}")
    sixteen = run_stream(recording, "vio", [as_16_bit(m) for m in camera_stream])
    assert eight.estimator.counters()["viko_updates"] >= 3, "VIKO used no frame: the comparison would say nothing"
    assert ss.fed(sixteen) == ss.fed(eight)
    np.testing.assert_array_equal(ss.poses(sixteen.estimates), ss.poses(eight.estimates))


def test_joints_reach_the_core_in_the_models_order(recording, lidar_stream):
    base = run_stream(recording, "legs", lidar_stream)
    reordered = run_stream(recording, "legs", ss.with_joints(lidar_stream, ss.reversed_joints))
    np.testing.assert_array_equal(ss.poses(reordered.estimates), ss.poses(base.estimates))
    # The check can tell: the names reversed but not the values (mislabelled joints) track otherwise.
    mislabelled = run_stream(recording, "legs", ss.with_joints(lidar_stream, lambda m: replace(m, names=m.names[::-1])))
    assert np.abs(ss.poses(mislabelled.estimates)[:, 1:4] - ss.poses(base.estimates)[:, 1:4]).max() > 1e-3


def test_joint_velocities_are_differenced_when_absent(recording, lidar_stream):
    joints = [m for m in lidar_stream if isinstance(m, JointState)]
    dq = {joints[0].t: np.zeros_like(joints[0].position)}
    for prev, m in zip(joints, joints[1:]):
        dq[m.t] = (m.position - prev.position) / (m.t - prev.t)

    without = run_stream(recording, "legs", ss.with_joints(lidar_stream, lambda m: replace(m, velocity=None)))
    assert any("finite differences" in p for p in without.sensors.problems())
    given = run_stream(recording, "legs", ss.with_joints(lidar_stream, lambda m: replace(m, velocity=dq[m.t])))
    np.testing.assert_allclose(ss.poses(without.estimates), ss.poses(given.estimates), rtol=0, atol=1e-12)
    zero = run_stream(recording, "legs", ss.with_joints(lidar_stream, lambda m: replace(m, velocity=0 * m.position)))
    assert np.abs(ss.poses(zero.estimates)[:, 1:4] - ss.poses(given.estimates)[:, 1:4]).max() > 1e-3


def test_joint_states_lacking_a_joint_are_skipped_and_reported(recording, lidar_stream):
    joints = [m for m in lidar_stream if isinstance(m, JointState)]
    partial = joints[100]
    missing = partial.names[-1]
    pipe = run_stream(recording, "legs", ss.with_joints(lidar_stream, lambda m: replace(
        m, names=m.names[:-1], position=m.position[:-1], velocity=m.velocity[:-1]) if m is partial else m))
    assert ss.fed(pipe)["joints"] == len(joints) - 1
    assert f"joints: 1 skipped: joint states lack {missing}" in pipe.sensors.problems()


def test_ground_truth_is_collected_not_fed(recording, lidar_stream):
    truth = [m for m in lidar_stream if isinstance(m, GroundTruthPose)]
    pipe = ss.pipeline(recording, "full")
    for m in truth:
        assert pipe.process(m) == []
    assert ss.fed(pipe) == {"imu": 0, "scans": 0, "joints": 0, "stereo": 0}
    assert pipe.ground_truth == truth and len(truth) >= 500


def test_trajectory_keeps_the_last_estimate_of_a_stamp_in_time_order():
    class E:
        def __init__(self, t, x):
            self.t, self.position, self.quaternion_xyzw = t, [x, 0, 0], [0, 0, 0, 1]

    traj = trajectory_of([E(0.2, 1.0), E(0.1, 2.0), E(0.2, 3.0)])
    assert traj.stamps.tolist() == [0.1, 0.2] and traj.positions[:, 0].tolist() == [2.0, 3.0]


def test_run_to_the_end_finishes_and_reports_speed(recording, lidar_stream):
    pipe = ss.pipeline(recording, "lio")
    result = pipe.run(ss.ListRecording(lidar_stream))
    last_scan = max(m.t_end for m in lidar_stream if isinstance(m, LidarScan))
    assert result.stopped_by is None and result.trajectory.stamps[-1] == pytest.approx(last_scan, abs=1e-6)  # flushed
    assert result.recording_seconds == pytest.approx(lidar_stream[-1].t - lidar_stream[0].t, abs=1e-6)
    assert result.realtime_factor > 0 and result.modules["lio"] >= 15 and set(result.modules) <= {"lio", "imu"}
    # Nothing stopped or was skipped; what remains is what the core itself reported.
    assert result.sensors.problems() == [] and result.problems() == result.core_problems()
    n = result.core_counters["scans_before_init"]
    assert n > 0 and f"estimator: {n} scans before initialisation dropped" in result.problems()


def test_max_seconds_stops_the_run(recording, lidar_stream):
    t0 = lidar_stream[0].t
    pipe = ss.pipeline(recording, "lio", max_seconds=1.5)
    result = pipe.run(ss.ListRecording(lidar_stream))
    assert result.stopped_by == "--max-seconds 1.5"
    assert result.core_counters["imu"] == sum(isinstance(m, ImuSample) and m.t - t0 <= 1.5 for m in lidar_stream)
    assert len(result.trajectory) > 0 and result.trajectory.stamps[-1] <= t0 + 1.5


class FakeClock:
    """A wall clock that moves only when slept on or told to (a slow estimator)."""

    def __init__(self):
        self.now, self.slept = 100.0, []

    def __call__(self) -> float:
        return self.now

    def sleep(self, s: float) -> None:
        self.slept.append(s)
        self.now += s


def test_playback_hands_over_by_the_recordings_clock_and_records_the_lag():
    clock = FakeClock()
    playback = Playback(2.0, clock, clock.sleep)
    playback.wait(10.0)  # the first measurement sets the start: no wait
    playback.wait(10.4)  # due 0.2 s later
    assert clock.slept == [pytest.approx(0.2)]
    playback.wait(10.3)  # a stamp stepping back (a scan's end): paced by the newest, due now
    clock.now += 0.5  # the estimator took 0.5 s: the next is late
    playback.wait(10.6)  # due at +0.3 s, handed over at +0.7 s
    assert clock.slept == [pytest.approx(0.2)]
    assert playback.lag_ms == pytest.approx([0.0, 0.0, 0.0, 400.0])
    s = playback.summary()
    assert s["rate"] == 2.0 and s["lag_max_ms"] == pytest.approx(400.0) and s["lag_median_ms"] == 0.0
    assert s["gaps_skipped"] == 0
    assert Playback(None, clock, clock.sleep).summary() is None


def test_playback_does_not_wait_through_a_gap():
    clock = FakeClock()
    playback = Playback(1.0, clock, clock.sleep)
    for t in (10.0, 10.5, 11.0):
        playback.wait(t)
    playback.wait(3611.0)  # the stamps step by an hour (a clock step, a paused logger): not waited for
    playback.wait(3611.5)  # paced again from there
    assert clock.slept == pytest.approx([0.5, 0.5, 0.5]) and clock.now == pytest.approx(101.5)
    assert playback.summary()["gaps_skipped"] == 1 and max(playback.lag_ms) == 0.0


def test_playback_paces_a_run_and_keeps_its_trajectory(recording, lidar_stream):
    fast = ss.pipeline(recording, "lio").run(ss.ListRecording(lidar_stream))
    paced = ss.pipeline(recording, "lio", playback_rate=4.0).run(ss.ListRecording(lidar_stream))
    assert paced.wall_seconds >= 0.95 * paced.recording_seconds / 4.0
    assert paced.realtime_factor < 4.2 and fast.timing()["playback"] is None
    assert set(paced.timing()["playback"]) == {"rate", "lag_median_ms", "lag_p95_ms", "lag_max_ms", "gaps_skipped"}
    a, b = fast.trajectory, paced.trajectory
    assert np.array_equal(a.stamps, b.stamps) and np.array_equal(a.positions, b.positions)


def test_the_summary_says_how_far_a_paced_run_fell_behind_and_the_gaps_it_skipped(recording, lidar_stream):
    from types import SimpleNamespace

    from rich.console import Console

    from lviq.pipeline.command import summary_table

    result = ss.pipeline(recording, "lio", playback_rate=8.0).run(ss.ListRecording(lidar_stream))
    result.playback["gaps_skipped"] = 2  # as a recording with two silent spans would give
    console = Console(width=200, record=True)
    console.print(summary_table(result, SimpleNamespace(metrics=None), recording))
    text = console.export_text()
    assert "behind the 8x playback (ms median / p95 / max)" in text
    assert re.search(r"gaps of > 1 s in the stamps, not waited for\W+2\b", text), text


def test_ctrl_c_keeps_what_was_computed(recording, lidar_stream):
    t_stop = lidar_stream[0].t + 2.0
    result = ss.pipeline(recording, "lio").run(ss.ListRecording(lidar_stream, interrupt_at=t_stop))
    assert result.stopped_by == "interrupted (Ctrl-C)"
    assert "stopped early: interrupted (Ctrl-C)" in result.problems()
    last_scan = max(m.t_end for m in lidar_stream if isinstance(m, LidarScan) and m.t < t_stop)
    assert result.trajectory.stamps[-1] == pytest.approx(last_scan, abs=1e-6)  # the estimator was flushed


def test_a_sensor_that_stops_is_reported(recording, lidar_stream):
    t0 = lidar_stream[0].t
    cut = [m for m in lidar_stream if not (isinstance(m, LidarScan) and m.t - t0 > 1.5)]
    result = ss.pipeline(recording, "lio").run(ss.ListRecording(cut))
    last = max(m.t for m in cut if isinstance(m, LidarScan)) - t0
    stops = [p for p in result.problems() if "stopped" in p]
    assert stops == [f"lidar stopped at +{last:.2f} s, {cut[-1].t - t0 - last:.2f} s before the end of the stream"]


def test_outputs_of_a_run(recording, lidar_stream, tmp_path):
    pipe = ss.pipeline(recording, "lio")
    result = pipe.run(ss.ListRecording(lidar_stream))
    out = write_outputs(result, tmp_path / "run")  # ground truth: the recording's topic
    names = sorted(f.name for f in out.files)
    assert names == ["config.yaml", "metrics.json", "timing.json", "trajectory.png", "trajectory.tum"]
    np.testing.assert_allclose(read_tum(tmp_path / "run" / "trajectory.tum").positions, result.trajectory.positions)
    timing = json.loads((tmp_path / "run" / "timing.json").read_text())
    calls = np.asarray(pipe.estimator.timings()["liko_update"])
    assert timing["modules"]["liko_update"]["calls"] == len(calls) >= 15
    assert timing["modules"]["liko_update"]["median_ms"] == pytest.approx(np.median(calls))
    assert timing["modules"]["liko_update"]["p95_ms"] == pytest.approx(np.percentile(calls, 95))
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["n_poses"] == len(result.trajectory) and metrics["ate_rmse_m"] < 0.01
    gt = result.ground_truth
    assert 0 < metrics["path_length_m"] <= np.linalg.norm(np.diff(gt.positions, axis=0), axis=1).sum() + 1e-9
    for key in ("ate_mean_m", "rpe_trans_rmse_m", "rpe_rot_rmse_deg", "alignment"):
        assert key in metrics


def test_outputs_without_ground_truth_or_estimates(recording, lidar_stream, tmp_path):
    still = [m for m in lidar_stream if m.t - lidar_stream[0].t < 0.5 and not isinstance(m, GroundTruthPose)]
    result = ss.pipeline(recording, "lio").run(ss.ListRecording(still))  # too short to initialise
    assert len(result.trajectory) == 0 and not result.initialized
    out = write_outputs(result, tmp_path / "run")
    assert sorted(f.name for f in out.files) == ["config.yaml", "timing.json"]
    assert out.metrics is None


def test_what_the_estimator_dropped_is_reported(recording, lidar_stream):
    imu = [m for m in lidar_stream if isinstance(m, ImuSample)]
    late = replace(imu[200], t=imu[200].t)  # an old sample again, after later data was processed
    broken = replace(imu[-1], t=imu[-1].t + 1e-4, gyro=np.array([np.nan, 0.0, 0.0]))
    stream = sorted(lidar_stream + [broken], key=lambda m: m.t)
    stream.insert(next(i for i, m in enumerate(stream) if m is imu[-300]), late)
    config, _ = build_config(recording, mode="full")
    pipe = Pipeline(config.model_copy(update={"cameras": {}}))  # no camera calibration: no VIKO
    result = pipe.run(ss.ListRecording(stream))
    n = result.core_counters
    assert n["late"] == 1 and n["imu_rejected"] == 1
    problems = result.core_problems()
    for line in ("estimator: 1 measurements arrived too late and were dropped",
                 "estimator: 1 IMU samples rejected (non-finite, out of order or a time jump)",
                 f"estimator: {n['scans_before_init']} scans before initialisation dropped"):
        assert line in problems
    viko = [p for p in problems if p.startswith("estimator: viko: ")]
    assert len(viko) == 1 and viko[0].endswith(f"({len(result.estimates)} of {len(result.estimates)} estimates)")
    assert result.timing()["estimator_counters"]["late"] == 1
