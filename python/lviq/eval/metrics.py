"""ATE and RPE with the paper's protocol, computed by evo (not reimplemented here).

Steps, as `evo_ape` / `evo_rpe` do them:
1. associate estimate and ground truth by stamp (`evo.core.sync.associate_trajectories`,
   nearest stamp within `max_diff_s`); KITTI paths without stamps pair up by index;
2. SE(3) Umeyama alignment of the estimate onto the ground truth on the first `n_to_align`
   associated poses, or those of the first `seconds_to_align` seconds, or all, or none
   (`PosePath3D.align`, no scale correction);
3. APE of the translation part on the aligned estimate (`evo.core.metrics.APE`);
4. RPE of the translation part and of the rotation angle (degrees) for `delta`/`delta_unit`
   (`evo.core.metrics.RPE`), on the associated poses. A rigid alignment leaves the relative
   poses unchanged, so the RPE does not depend on step 2.
Position-only ground truth (`Trajectory.oriented` False, e.g. EuRoC leica0) gets steps 1-3
unchanged, since Umeyama and the APE of the translation part read positions only, and no
RPE: relative poses need the reference's orientation (a warning says so).
"""

from __future__ import annotations

import copy
import logging
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, List, Optional

import numpy as np

from lviq.eval.convert import EvalInputError, PathLike, load_trajectory, read_times_file, to_evo
from lviq.eval.result import Alignment, EvalArrays, EvalResult, EvalSettings
from lviq.trajectory import Trajectory

_STATS = ("rmse", "mean", "median", "std", "min", "max")


def _import_evo():
    try:
        import evo
        from evo.core import metrics, sync
        from evo.core.units import Unit
    except ImportError:
        raise EvalInputError("evo is not installed: pip install 'lviq[eval]'") from None
    return evo, metrics, sync, Unit


@contextmanager
def _evo_warnings(into: List[str]) -> Iterator[None]:
    """Collect what evo logs at WARNING or above into the result instead of stderr."""

    class _Collect(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            into.append("evo: " + record.getMessage())

    logger = logging.getLogger("evo")
    handler, propagate = _Collect(logging.WARNING), logger.propagate
    logger.addHandler(handler)
    logger.propagate = False
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.propagate = propagate


def _finite_only(traj: Trajectory, name: str, warnings: List[str]) -> Trajectory:
    keep = np.all(np.isfinite(traj.positions), axis=1)
    if traj.stamps is not None:
        keep &= np.isfinite(traj.stamps)
    if keep.all():
        return traj
    warnings.append(f"{name}: dropped {int((~keep).sum())} poses with non-finite values")
    return Trajectory(None if traj.stamps is None else traj.stamps[keep], traj.positions[keep],
                      traj.quaternions[keep], traj.oriented)


def _associate(est: Trajectory, gt: Trajectory, settings: EvalSettings, est_name: str,
               gt_name: str, sync):
    if (est.stamps is None) != (gt.stamps is None):
        kitti = est_name if est.stamps is None else gt_name
        raise EvalInputError(f"{kitti} has no stamps (KITTI): give its times file (--times) "
                             "to associate it with a stamped trajectory")
    evo_est, evo_gt = to_evo(est, est_name), to_evo(gt, gt_name)
    if est.stamps is None:
        if len(est) != len(gt):
            raise EvalInputError(f"KITTI files without stamps pair up by index, but {est_name} has "
                                 f"{len(est)} poses and {gt_name} {len(gt)}; give a times file (--times)")
        return evo_gt, evo_est
    try:
        return sync.associate_trajectories(evo_gt, evo_est, max_diff=settings.max_diff_s)
    except sync.SyncException:
        raise EvalInputError(
            f"no overlapping stamps within {settings.max_diff_s} s: {est_name} spans "
            f"{est.stamps.min():.3f}..{est.stamps.max():.3f} s, {gt_name} "
            f"{gt.stamps.min():.3f}..{gt.stamps.max():.3f} s") from None


def _stats(metric, prefix: str, unit: str) -> dict:
    values = metric.get_all_statistics()
    return {f"{prefix}_{key}_{unit}": float(values[key]) for key in _STATS}


def evaluate(est: Trajectory, gt: Trajectory, settings: Optional[EvalSettings] = None, *,
             est_name: str = "estimate", gt_name: str = "ground truth") -> EvalResult:
    """Score `est` against `gt`. Raises `EvalInputError` for inputs that cannot be scored."""
    settings = settings or EvalSettings()
    evo, metrics, sync, Unit = _import_evo()
    warnings: List[str] = []
    est = _finite_only(est, est_name, warnings)
    gt = _finite_only(gt, gt_name, warnings)
    with _evo_warnings(warnings):
        ref, est_sync = _associate(est, gt, settings, est_name, gt_name, sync)
        n = ref.num_poses
        need = 2 if settings.align == "none" else 3
        if n < need:
            raise EvalInputError(f"only {n} associated poses between {est_name} and {gt_name}; "
                                 f"need at least {need}")
        est_aligned = copy.deepcopy(est_sync)
        alignment = Alignment(method="none", n_to_align=None, n_aligned=0)
        if settings.align != "none":
            n_align = _poses_to_align(ref, settings, est_name)
            try:
                rot, trans, _ = est_aligned.align(ref, correct_scale=False, n=n_align)
            except evo.EvoException as exc:
                raise EvalInputError(f"Umeyama alignment failed (degenerate trajectory?): {exc}") from None
            alignment = Alignment(method="umeyama_se3",
                                  n_to_align=settings.n_to_align if settings.align == "first_n" else None,
                                  seconds_to_align=settings.seconds_to_align
                                  if settings.align == "first_seconds" else None,
                                  n_aligned=n if n_align == -1 else min(n_align, n),
                                  rotation=np.asarray(rot).tolist(), translation=np.asarray(trans).tolist())

        ape = metrics.APE(metrics.PoseRelation.translation_part)
        ape.process_data((ref, est_aligned))
        unoriented = [name for name, t in ((gt_name, gt), (est_name, est)) if not t.oriented]
        if unoriented:
            warnings.append(f"RPE not computed: {' and '.join(unoriented)} is position only; "
                            "the ATE compares positions")
            rpe_values, rpe_arrays = {}, {}
        else:
            rpe_values, rpe_arrays = _rpe(ref, est_sync, settings, evo, metrics, Unit, warnings)

    stamps = getattr(ref, "timestamps", None)
    return EvalResult(
        est_name=est_name, gt_name=gt_name, settings=settings, evo_version=evo.__version__.lstrip("v"),
        n_est=len(est), n_gt=len(gt), n_poses=n,
        duration_s=None if stamps is None else float(stamps[-1] - stamps[0]),
        path_length_m=float(ref.path_length), alignment=alignment,
        **_stats(ape, "ate", "m"), **rpe_values, warnings=warnings,
        arrays=EvalArrays(stamps_s=None if stamps is None else np.array(stamps),
                          gt_xyz=np.array(ref.positions_xyz), est_xyz=np.array(est_aligned.positions_xyz),
                          ate_m=np.array(ape.error), **rpe_arrays))


def _poses_to_align(ref, settings: EvalSettings, est_name: str) -> int:
    """evo's `n` for `align`: a count of leading associated poses, -1 for all."""
    if settings.align == "first_n":
        return settings.n_to_align
    if settings.align == "all":
        return -1
    stamps = getattr(ref, "timestamps", None)
    if stamps is None:
        raise EvalInputError(f"{est_name} has no stamps: align by a number of poses, not by seconds")
    stamps = np.asarray(stamps)
    count = int(np.searchsorted(stamps, stamps[0] + settings.seconds_to_align, side="right"))
    if count < 3:
        raise EvalInputError(f"only {count} associated poses in the first {settings.seconds_to_align:g} s; "
                             "Umeyama needs at least 3")
    return count


def _rpe(ref, est, settings: EvalSettings, evo, metrics, Unit, warnings: List[str]):
    """RPE translation (m) and rotation angle (deg); a delta longer than the trajectory is a
    warning, not an error, so the ATE is still reported."""
    unit = {"m": Unit.meters, "f": Unit.frames, "d": Unit.degrees, "r": Unit.radians}[settings.delta_unit]
    delta = int(settings.delta) if unit == Unit.frames else settings.delta
    values, arrays = {}, {}
    for relation, prefix, suffix in ((metrics.PoseRelation.translation_part, "rpe_trans", "m"),
                                     (metrics.PoseRelation.rotation_angle_deg, "rpe_rot", "deg")):
        rpe = metrics.RPE(relation, delta=delta, delta_unit=unit, rel_delta_tol=settings.rel_delta_tol,
                          all_pairs=settings.all_pairs)
        try:
            rpe.process_data((ref, est))
        except evo.EvoException as exc:  # FilterException: no pair at this delta
            warnings.append(f"RPE not computed: {exc}")
            return {}, {}
        values.update(_stats(rpe, prefix, suffix))
        arrays[f"{prefix}_{suffix}"] = np.array(rpe.error)
        arrays["rpe_end_ids"] = np.array(rpe.delta_ids, dtype=np.int64)
    values["rpe_n_pairs"] = len(arrays["rpe_end_ids"])
    return values, arrays


def evaluate_files(est_path: PathLike, gt_path: PathLike, settings: Optional[EvalSettings] = None, *,
                   fmt: Optional[str] = None, times: Optional[PathLike] = None) -> EvalResult:
    """`evaluate` on two files; `fmt` None/'auto' detects each file's format, `times` is the
    KITTI times file (one stamp per line) used for any KITTI input."""
    stamps = None if times is None else read_times_file(times)
    est = load_trajectory(est_path, fmt, stamps)
    gt = load_trajectory(gt_path, fmt, stamps)
    return evaluate(est, gt, settings, est_name=str(Path(est_path)), gt_name=str(Path(gt_path)))
