"""The VIKO module through the bindings: refusals on images with nothing to track, and VIO on the
real EuRoC V1_01 stereo frames with their real IMU (the MAV stands still: the drift must stay
under 2 cm). The EuRoC part skips when ../shared/data/euroc_v101_micro is absent."""

from pathlib import Path

import numpy as np
import pytest

from lviq import viko, vision
from lviq._core.imu import ImuNoise, ImuPropagator
from lviq._core.state import State, StateIndex as I

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "euroc_v101_micro"
HAVE_EUROC = (DATA / "mav0" / "cam0" / "data.csv").is_file()


def small_rig():
    cam = vision.Camera(752, 480, 460.0, 460.0, 376.0, 240.0, [0.0] * 5)
    return cam, cam


def test_dark_images_are_not_an_update_and_keep_the_prior():
    cam0, cam1 = small_rig()
    module = viko.VikoModule(viko.VikoConfig(), cam0, cam1, ImuNoise())
    t = np.arange(0.0, 0.21, 0.005)
    module.add_imu_batch(t, np.zeros((len(t), 3)), np.tile([0.0, 0.0, 9.81], (len(t), 1)))
    prior = State()
    prior.p = np.array([1.0, 2.0, 3.0])
    T = np.eye(4)
    T[:3, 3] = [0.0, -0.1, 0.0]
    prior.T_imu_cam1 = T
    P = np.eye(I.DIM) * 1e-4
    dark = np.full((480, 752), 3, dtype=np.uint8)
    for k, tf in enumerate([0.1, 0.2]):
        out = module.process_frame(tf, dark, dark, prior, P)
        assert not out["updated"]
        assert "dark image" in out["failure"] and "too few tracked features" in out["failure"]
        np.testing.assert_array_equal(out["state"].p, prior.p)
        np.testing.assert_array_equal(out["covariance"], P)
        assert out["health"]["mean_intensity"] == pytest.approx(3.0)
    assert module.num_frames == 0


def test_bad_images_are_a_value_error():
    cam0, cam1 = small_rig()
    module = viko.VikoModule(viko.VikoConfig(), cam0, cam1, ImuNoise())
    with pytest.raises(ValueError, match="uint8"):
        module.process_frame(0.0, np.zeros((480, 752)), None, State(), np.eye(I.DIM))


def test_legs_are_refused_with_a_clear_error():
    cam0, cam1 = small_rig()
    config = viko.VikoConfig()
    config.use_legs = True
    with pytest.raises(ValueError, match="use_legs"):
        viko.VikoModule(config, cam0, cam1, ImuNoise())


@pytest.fixture(scope="module")
def euroc():
    if not HAVE_EUROC:
        pytest.skip(f"EuRoC fragment not found at {DATA}")
    from lviq.imu import StaticInitializer

    frames, rig, noise, (t, gyro, accel) = viko.load_stereo_inertial(DATA)
    init = StaticInitializer()
    assert init.add_batch(t, gyro, accel) >= 0, "no still interval in the EuRoC IMU"
    return frames, rig, noise, (t, gyro, accel), init.result


def test_vio_on_real_euroc_frames_drifts_less_than_2cm(euroc):
    frames, rig, noise, (t, gyro, accel), init = euroc
    assert len(frames) == 20
    P0 = init.initial_covariance(accel_bias_std=0.1, gyro_bias_std=1e-3, yaw_std=0.0)
    P0[I.V:I.V + 3, I.V:I.V + 3] = np.eye(3) * 1e-4  # still: 1 cm/s
    run = viko.run_vio(frames, t, gyro, accel, rig, noise, init.initial_state(), P0)
    drift = np.linalg.norm(run.p - run.p[0], axis=1)
    print(f"\nEuRoC V1_01, {len(frames)} frames: {run.updated.sum()} updated, max drift {drift.max() * 100:.2f} cm, "
          f"final {drift[-1] * 100:.2f} cm; failures {sorted(set(run.failures))}")
    assert run.updated.sum() >= len(frames) - 2, run.failures
    assert drift.max() < 0.02
    # Features were tracked and the window was solved on every updated frame.
    h = [x for x, u in zip(run.health, run.updated) if u]
    assert min(x["constraining_features"] for x in h) >= 50
    assert all(x["solve_iterations"] >= 1 for x in h)
    # A step per iteration after Ceres' iteration 0, and one more, discarded, where a solve
    # (the frame's own, or its polish) ended by its function tolerance.
    solves = [1 + (x["outliers_removed"] > 0) for x in h]
    assert all(x["solve_iterations"] - n <= x["solve_linear_solves"] <= x["solve_iterations"] for x, n in zip(h, solves))
    assert any(x["solve_linear_solves"] == x["solve_iterations"] for x in h)


def test_vio_on_euroc_corrects_a_wrong_initial_velocity(euroc):
    """A 5 cm/s velocity error (inside the prior's 1 sigma) that IMU propagation alone turns into
    ~4.7 cm over the 0.95 s of frames: the images, which see the MAV still, must remove it."""
    frames, rig, noise, (t, gyro, accel), init = euroc
    P0 = init.initial_covariance(accel_bias_std=0.1, gyro_bias_std=1e-3, yaw_std=0.0)
    P0[I.V:I.V + 3, I.V:I.V + 3] = np.eye(3) * 0.05 ** 2
    x0 = init.initial_state()
    x0.v = np.array([0.05, 0.0, 0.0])
    prop = ImuPropagator(noise)
    i0, i1 = (int(np.searchsorted(t, f.t, side="right")) - 1 for f in (frames[0], frames[-1]))
    prop.initialize(x0, P0, t[i0], gyro[i0], accel[i0])
    prop.propagate_batch(t[i0 + 1:i1 + 1], gyro[i0 + 1:i1 + 1], accel[i0 + 1:i1 + 1])
    drift_imu = np.linalg.norm(prop.state.p - x0.p)
    run = viko.run_vio(frames, t, gyro, accel, rig, noise, x0, P0)
    drift = np.linalg.norm(run.p - run.p[0], axis=1)
    print(f"\nvelocity error 5 cm/s: IMU only {drift_imu * 100:.2f} cm, VIO max {drift.max() * 100:.2f} cm")
    assert drift_imu > 0.04
    assert drift.max() < 0.02
