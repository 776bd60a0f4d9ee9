"""The typed settings and result of an evaluation; both dump to JSON (the settings travel
inside the result, so a JSON file says how its numbers were computed)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, List, Literal, Optional

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, PlainSerializer, PlainValidator, model_validator

# A numpy array inside a pydantic model: stored as an ndarray, written to JSON as nested lists.
FloatArray = Annotated[np.ndarray, PlainValidator(lambda v: np.asarray(v, dtype=np.float64)),
                       PlainSerializer(lambda a: a.tolist(), return_type=list)]
IntArray = Annotated[np.ndarray, PlainValidator(lambda v: np.asarray(v, dtype=np.int64)),
                     PlainSerializer(lambda a: a.tolist(), return_type=list)]


class EvalSettings(BaseModel):
    """How an estimate is scored. Defaults are the paper's protocol (Sec. IV: SE(3) Umeyama
    alignment on the first 500 poses, evo for ATE and RPE); the RPE delta follows evo's
    `--delta/--delta_unit` (the paper does not state one; 1 m is our default)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    max_diff_s: float = Field(0.01, gt=0, description="max. stamp difference for association (evo's max_diff)")
    align: Literal["first_n", "first_seconds", "all", "none"] = Field(
        "first_n", description="which poses SE(3)-Umeyama uses")
    n_to_align: int = Field(500, ge=3, description="poses used when align == 'first_n'")
    seconds_to_align: float = Field(
        50.0, gt=0, description="align == 'first_seconds': the poses within this many seconds of the "
        "first associated one. The paper's 500 poses span 50 s at a 10 Hz LiDAR rate but 20 s at the "
        "~25 Hz of a LiDAR+camera estimate; a span in seconds aligns every estimate over the same motion")
    delta: float = Field(1.0, gt=0, description="RPE pair distance, in delta_unit")
    delta_unit: Literal["m", "f", "d", "r"] = Field(
        "m", description="evo's units: m metres of path, f frames, d degrees, r radians")
    all_pairs: bool = Field(False, description="RPE over all pairs instead of consecutive ones")
    rel_delta_tol: float = Field(0.1, gt=0, description="evo's relative delta tolerance (all-pairs mode)")

    @model_validator(mode="after")
    def _whole_frames(self) -> "EvalSettings":
        if self.delta_unit == "f" and not float(self.delta).is_integer():
            raise ValueError(f"an RPE delta in frames must be a whole number, not {self.delta}")
        return self


class Alignment(BaseModel):
    """What was done to the estimate before the ATE: x_gt ≈ R x_est + t."""

    method: Literal["umeyama_se3", "none"]
    n_to_align: Optional[int] = Field(description="poses asked for; None means all (or a time span)")
    seconds_to_align: Optional[float] = Field(None, description="the time span asked for, if one was")
    n_aligned: int = Field(description="poses actually used (fewer if the trajectory is shorter)")
    scale_correction: bool = False
    rotation: List[List[float]] = Field(default_factory=lambda: np.eye(3).tolist())
    translation: List[float] = Field(default_factory=lambda: [0.0, 0.0, 0.0])

    def describe(self) -> str:
        """How the estimate was aligned, in words (tables and figures)."""
        if self.method == "none":
            return "not aligned"
        if self.seconds_to_align is not None:
            which = f"the {self.n_aligned} poses of the first {self.seconds_to_align:g} s"
        else:
            which = f"{'all' if self.n_to_align is None else 'the first'} {self.n_aligned} poses"
        return f"SE(3) Umeyama on {which}"


class EvalArrays(BaseModel):
    """Per-pose and per-pair values behind the statistics (evo's `error` arrays)."""

    model_config = ConfigDict(arbitrary_types_allowed=True)

    stamps_s: Optional[FloatArray] = Field(None, description="(N,) associated gt stamps; None for KITTI paths")
    gt_xyz: FloatArray = Field(description="(N, 3) associated ground-truth positions")
    est_xyz: FloatArray = Field(description="(N, 3) associated estimate positions, after alignment")
    ate_m: FloatArray = Field(description="(N,) APE translation per pose")
    rpe_end_ids: Optional[IntArray] = Field(None, description="(M,) index of each RPE pair's second pose")
    rpe_trans_m: Optional[FloatArray] = None
    rpe_rot_deg: Optional[FloatArray] = None


class EvalResult(BaseModel):
    """ATE and RPE of one estimate against one ground truth (statistics as evo defines them)."""

    model_config = ConfigDict(arbitrary_types_allowed=True)

    est_name: str
    gt_name: str
    settings: EvalSettings
    evo_version: str
    n_est: int = Field(description="poses in the estimate")
    n_gt: int = Field(description="poses in the ground truth")
    n_poses: int = Field(description="associated pose pairs everything below is computed on")
    duration_s: Optional[float] = Field(None, description="time spanned by the associated poses")
    path_length_m: float = Field(description="ground-truth path length over the associated poses")
    alignment: Alignment

    ate_rmse_m: float
    ate_mean_m: float
    ate_median_m: float
    ate_std_m: float
    ate_min_m: float
    ate_max_m: float

    rpe_n_pairs: int = 0
    rpe_trans_rmse_m: Optional[float] = None
    rpe_trans_mean_m: Optional[float] = None
    rpe_trans_median_m: Optional[float] = None
    rpe_trans_std_m: Optional[float] = None
    rpe_trans_min_m: Optional[float] = None
    rpe_trans_max_m: Optional[float] = None
    rpe_rot_rmse_deg: Optional[float] = None
    rpe_rot_mean_deg: Optional[float] = None
    rpe_rot_median_deg: Optional[float] = None
    rpe_rot_std_deg: Optional[float] = None
    rpe_rot_min_deg: Optional[float] = None
    rpe_rot_max_deg: Optional[float] = None

    warnings: List[str] = Field(default_factory=list, description="what was dropped or could not be computed")
    arrays: EvalArrays

    def summary(self) -> dict:
        """Everything but the arrays, JSON-ready."""
        return self.model_dump(mode="json", exclude={"arrays"})

    def write_json(self, path, include_arrays: bool = True) -> None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        text = self.model_dump_json(indent=2, exclude=None if include_arrays else {"arrays"})
        path.write_text(text + "\n", encoding="utf-8")

    @classmethod
    def read_json(cls, path) -> "EvalResult":
        return cls.model_validate_json(Path(path).read_text(encoding="utf-8"))
