"""Known answers: a ground truth, a known rigid transform and known errors give a known ATE."""

import numpy as np
import pytest

pytest.importorskip("evo", reason="the eval extra (evo) is not installed")

from lviq import _core  # noqa: E402
from lviq.eval import EvalInputError, EvalResult, EvalSettings, evaluate, from_evo, to_evo  # noqa: E402
from lviq.trajectory import Trajectory  # noqa: E402


def _ground_truth(n=1200, rate_hz=10.0):
    """A walk on a wavy loop with yaw following the path and some pitch/roll."""
    t = 1.7e9 + np.arange(n) / rate_hz
    s = np.linspace(0, 4 * np.pi, n)
    pos = np.column_stack([8 * np.cos(s) + 0.3 * s, 5 * np.sin(s), 0.4 * np.sin(3 * s)])
    quats = []
    for k in range(n):
        R = _core.so3.exp(np.array([0.05 * np.sin(5 * s[k]), 0.03 * np.cos(4 * s[k]), s[k]]))
        w, x, y, z = _core.so3.to_quaternion(R)
        quats.append((x, y, z, w))
    return Trajectory(t, pos, np.array(quats))


def _rigid(R, p):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


T_EST_GT = _rigid(_core.so3.exp(np.array([0.2, -0.1, 1.3])), np.array([4.0, -2.0, 0.7]))


def _transformed(traj, T, position_errors=None):
    """T * poses (the estimate lives in another frame), plus optional errors added in the gt frame."""
    M = traj.matrices()
    if position_errors is not None:
        M[:, :3, 3] += position_errors
    return Trajectory.from_matrices(traj.stamps, T @ M)


def test_rigid_transform_only_is_recovered_exactly():
    gt = _ground_truth()
    est = _transformed(gt, T_EST_GT)
    result = evaluate(est, gt, EvalSettings(align="all"))
    assert result.ate_max_m < 1e-9
    assert result.rpe_trans_max_m < 1e-9 and result.rpe_rot_max_deg < 1e-5
    T_inv = np.linalg.inv(T_EST_GT)  # the alignment maps the estimate back onto the gt
    np.testing.assert_allclose(result.alignment.rotation, T_inv[:3, :3], atol=1e-9)
    np.testing.assert_allclose(result.alignment.translation, T_inv[:3, 3], atol=1e-9)
    # Without alignment the ATE is the transform's displacement of each gt position.
    moved = (T_EST_GT[:3, :3] @ gt.positions.T).T + T_EST_GT[:3, 3]
    raw = evaluate(est, gt, EvalSettings(align="none"))
    np.testing.assert_allclose(raw.arrays.ate_m, np.linalg.norm(moved - gt.positions, axis=1), atol=1e-9)


def test_known_noise_gives_known_ate():
    """Errors of exactly sigma on each axis with random signs: |e| = sigma*sqrt(3) per pose.
    Unaligned in the gt frame that is the ATE exactly; after a rigid transform the Umeyama
    alignment can only do better than undoing the transform, and barely (6 DoF of 3x1200)."""
    gt = _ground_truth()
    sigma = 0.05
    signs = np.random.default_rng(7).choice([-1.0, 1.0], size=(len(gt), 3))
    errors = sigma * signs
    exact = sigma * np.sqrt(3)

    raw = evaluate(_transformed(gt, np.eye(4), errors), gt, EvalSettings(align="none"))
    for key in ("rmse", "mean", "median", "min", "max"):
        assert getattr(raw, f"ate_{key}_m") == pytest.approx(exact, rel=1e-9), key
    assert raw.ate_std_m < 1e-9

    aligned = evaluate(_transformed(gt, T_EST_GT, errors), gt, EvalSettings(align="all"))
    assert aligned.ate_rmse_m <= exact * (1 + 1e-9)
    assert aligned.ate_rmse_m == pytest.approx(exact, rel=0.01)
    np.testing.assert_allclose(aligned.alignment.rotation, np.linalg.inv(T_EST_GT)[:3, :3], atol=5e-3)


def test_first_n_alignment_uses_only_the_first_poses():
    """Estimate exact for the first 500 poses, then shifted by a fixed 0.3 m: aligning on the
    first 500 recovers the transform exactly, so the ATE is 0 there and 0.3 m after."""
    gt = _ground_truth()
    n, shift = len(gt), np.array([0.0, 0.3, 0.0])
    errors = np.zeros((n, 3))
    errors[500:] = shift
    est = _transformed(gt, T_EST_GT, errors)

    result = evaluate(est, gt, EvalSettings(align="first_n", n_to_align=500))
    assert result.alignment.n_aligned == 500
    assert np.abs(result.arrays.ate_m[:500]).max() < 1e-9
    np.testing.assert_allclose(result.arrays.ate_m[500:], 0.3, atol=1e-9)
    assert result.ate_rmse_m == pytest.approx(0.3 * np.sqrt((n - 500) / n), rel=1e-9)
    # Aligning on all poses spreads the shift over the whole trajectory instead.
    assert evaluate(est, gt, EvalSettings(align="all")).ate_rmse_m < result.ate_rmse_m


def test_association_by_stamp_and_max_diff():
    """An estimate at every 3rd gt stamp, 4 ms late: all of them associate with max_diff 10 ms,
    none with 2 ms (a user error)."""
    gt = _ground_truth()
    sub = slice(0, None, 3)
    est = Trajectory(gt.stamps[sub] + 0.004, gt.positions[sub], gt.quaternions[sub])
    result = evaluate(est, gt)
    assert result.n_poses == len(est) == result.n_est and result.n_gt == len(gt)
    np.testing.assert_allclose(result.arrays.gt_xyz, gt.positions[sub])
    assert result.ate_max_m < 1e-9
    with pytest.raises(EvalInputError, match="no overlapping stamps"):
        evaluate(est, gt, EvalSettings(max_diff_s=0.002))
    # Unsorted ground truth: evo falls back to a linear search and says so; the warning lands
    # in the result and the association is the same.
    order = np.random.default_rng(1).permutation(len(gt))
    shuffled = Trajectory(gt.stamps[order], gt.positions[order], gt.quaternions[order])
    again = evaluate(est, shuffled)
    assert any(w.startswith("evo: ") and "sorted" in w for w in again.warnings), again.warnings
    np.testing.assert_allclose(again.arrays.gt_xyz, gt.positions[sub])


def test_non_finite_poses_are_dropped_and_reported():
    gt = _ground_truth()
    pos = gt.positions.copy()
    pos[[10, 20, 30]] = np.nan
    result = evaluate(Trajectory(gt.stamps, pos, gt.quaternions), gt)
    assert result.n_est == len(gt) - 3 and result.n_poses == len(gt) - 3
    assert any("dropped 3 poses" in w for w in result.warnings)
    assert result.ate_max_m < 1e-9


def test_delta_longer_than_the_path_keeps_the_ate():
    gt = _ground_truth()
    result = evaluate(gt, gt, EvalSettings(delta=1e4))
    assert result.ate_rmse_m < 1e-9 and result.rpe_trans_rmse_m is None and result.rpe_n_pairs == 0
    assert any(w.startswith("RPE not computed") for w in result.warnings)


def test_json_round_trip_and_evo_conversion(tmp_path):
    gt = _ground_truth(n=300)
    est = _transformed(gt, T_EST_GT, np.full((len(gt), 3), 0.01))
    result = evaluate(est, gt, EvalSettings(delta=5, delta_unit="f"))
    path = tmp_path / "r.json"
    result.write_json(path)
    back = EvalResult.read_json(path)
    assert back.summary() == result.summary()
    np.testing.assert_array_equal(back.arrays.ate_m, result.arrays.ate_m)
    np.testing.assert_array_equal(back.arrays.rpe_end_ids, result.arrays.rpe_end_ids)
    assert np.diff(result.arrays.rpe_end_ids).tolist() == [5] * (len(result.arrays.rpe_end_ids) - 1)

    again = from_evo(to_evo(est))
    np.testing.assert_array_equal(again.stamps, est.stamps)
    np.testing.assert_allclose(again.positions, est.positions)
    np.testing.assert_allclose(np.abs(np.sum(again.quaternions * est.quaternions, axis=1)), 1.0, atol=1e-12)
    path_only = from_evo(to_evo(Trajectory(None, est.positions, est.quaternions)))
    assert path_only.stamps is None


def test_alignment_by_seconds_is_the_same_motion_at_any_pose_rate():
    """An estimate at 25 Hz and the same estimate thinned to 10 Hz: aligned on the first 500
    poses they use different spans of the motion (20 s against 50 s) and so different
    transforms; aligned on the first 50 s both use the same motion and agree."""
    gt = _ground_truth(n=3000, rate_hz=25.0)  # 120 s
    rng = np.random.default_rng(3)
    drift = np.cumsum(rng.normal(0, 2e-3, (len(gt), 3)), axis=0)  # a random walk, like odometry
    fast = _transformed(gt, T_EST_GT, drift)
    keep = np.unique(np.round(np.arange(0, len(gt), 2.5)).astype(int))  # every 2.5th pose: 10 Hz
    slow = Trajectory(fast.stamps[keep], fast.positions[keep], fast.quaternions[keep])
    by_count = [evaluate(t, gt, EvalSettings(n_to_align=500)) for t in (fast, slow)]
    by_time = [evaluate(t, gt, EvalSettings(align="first_seconds", seconds_to_align=50.0)) for t in (fast, slow)]
    assert by_count[0].alignment.n_aligned == by_count[1].alignment.n_aligned == 500
    n_fast, n_slow = by_time[0].alignment.n_aligned, by_time[1].alignment.n_aligned
    assert n_fast == 1251 and n_slow == 501  # the poses of [t0, t0 + 50 s], both ends included
    assert by_time[0].alignment.seconds_to_align == 50.0 and by_time[0].alignment.n_to_align is None
    assert "first 50 s" in by_time[0].alignment.describe()
    rot = [np.asarray(r.alignment.rotation) for r in by_time]
    rot_n = [np.asarray(r.alignment.rotation) for r in by_count]
    angle = lambda a, b: np.degrees(np.linalg.norm(_core.so3.log(a.T @ b)))  # noqa: E731
    assert angle(*rot) < 0.2 * angle(*rot_n)
    assert by_time[0].ate_rmse_m == pytest.approx(by_time[1].ate_rmse_m, rel=0.05)


def test_alignment_by_seconds_needs_stamps_and_three_poses():
    gt = _ground_truth()
    est = _transformed(gt, T_EST_GT)
    with pytest.raises(EvalInputError, match="first 0.15 s"):
        evaluate(est, gt, EvalSettings(align="first_seconds", seconds_to_align=0.15))
    with pytest.raises(ValueError):
        EvalSettings(align="first_seconds", seconds_to_align=0.0)
