"""`PipelineConfig`: everything a run depends on, typed (pydantic), dumped with every result.

Sections mirror the core's `EstimatorConfig` (imu, init, lidar, map, liko, legs, viko,
extrinsics, sync; every core attribute has its field, see CORE_FIELDS), plus the camera
intrinsics (`cameras`: cam0, cam1, from the preset or the simulator's calibration.yaml); a value
left `None` means "the core's default", and `resolved()` fills those in from the core, so the
`config.yaml` written beside a trajectory holds every number the run used. `to_estimator_config`
is the one place a config becomes a `_core.EstimatorConfig`. How the layers (defaults, preset,
YAML file, command-line overrides) are stacked is in `lviq.pipeline.layers`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Dict, List, Literal, Optional, get_args

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, NonNegativeInt, PositiveFloat, PositiveInt

from lviq.datasets.presets import Camera, Extrinsics

Mode = Literal["lio", "liko", "vio", "viko", "legs", "full", "full_no_legs", "full_no_depth"]
MODES = get_args(Mode)
# Which sensors each mode of the paper's Table I fuses (the IMU is always used).
USES_LIDAR = frozenset({"lio", "liko", "full", "full_no_legs", "full_no_depth"})
USES_CAMERAS = frozenset({"vio", "viko", "full", "full_no_legs", "full_no_depth"})
USES_LEGS = frozenset({"liko", "viko", "legs", "full", "full_no_depth"})


class ConfigError(Exception):
    """A user error in a configuration (unknown key, bad value, missing file): one line."""


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class ImuSection(_Section):
    accel_noise_density: Optional[PositiveFloat] = Field(None, description="m/s^2/sqrt(Hz)")
    gyro_noise_density: Optional[PositiveFloat] = Field(None, description="rad/s/sqrt(Hz)")
    accel_random_walk: Optional[PositiveFloat] = Field(None, description="m/s^3/sqrt(Hz)")
    gyro_random_walk: Optional[PositiveFloat] = Field(None, description="rad/s^2/sqrt(Hz)")
    noise_inflation: Optional[float] = Field(None, ge=1.0, description="the estimator's white-noise densities "
                                             "are the sensor's times this: a walking trunk's vibration")
    gravity: Optional[PositiveFloat] = Field(None, description="nominal |g| (m/s^2)")
    max_dt: Optional[PositiveFloat] = Field(None, description="longer IMU gaps are time jumps (s)")


class InitSection(_Section):
    window: Optional[PositiveFloat] = Field(None, description="still interval the static initialisation needs (s)")
    max_accel_std: Optional[PositiveFloat] = Field(None, description="m/s^2, over that window")
    max_gyro_std: Optional[PositiveFloat] = Field(None, description="rad/s, over that window")


class LidarSection(_Section):
    blind: Optional[float] = Field(None, ge=0, description="points closer than this (m) are dropped")
    max_range: Optional[PositiveFloat] = Field(None, description="points farther than this (m) are dropped")
    voxel_size: Optional[float] = Field(None, ge=0, description="scan downsampling voxel (m)")
    point_stride: Optional[PositiveInt] = Field(None, description="keep every n-th raw point")
    range_sigma: Optional[PositiveFloat] = Field(None, description="range noise (m)")
    bearing_sigma: Optional[PositiveFloat] = Field(None, description="bearing noise (rad)")


class MapSection(_Section):
    voxel_size: Optional[PositiveFloat] = Field(None, description="root voxel edge of the map (m)")
    max_layer: Optional[int] = Field(None, ge=0, description="octree depth below a root voxel")
    radius: Optional[PositiveFloat] = Field(None, description="voxels farther than this (m) are evicted")
    num_threads: Optional[PositiveInt] = Field(None, description="map workers (results do not depend on it)")
    eviction_slack: Optional[float] = Field(None, ge=0, description="sweep once a voxel may be beyond radius*(1 + this)")


class LikoSection(_Section):
    max_iterations: Optional[PositiveInt] = Field(None, description="iterations of the update per scan")
    convergence_eps: Optional[PositiveFloat] = None
    min_matches: Optional[PositiveInt] = Field(None, description="fewer point-to-plane matches: no update")
    degeneracy_ratio: Optional[PositiveFloat] = Field(None, description="see docs/liko.md")
    max_points: Optional[int] = Field(None, ge=0, description="points the update matches at most (0: all)")
    estimate_extrinsic: Optional[bool] = Field(None, description="update T_imu_lidar online")


class LegsSection(_Section):
    urdf: Optional[str] = Field(None, description="URDF path, or a file name on the robots search path")
    base_link: Optional[str] = Field(None, description="the frame leg kinematics are expressed in (IMU link)")
    feet: Optional[List[str]] = Field(None, description="foot links, in leg order")
    joint_position_noise: Optional[PositiveFloat] = Field(None, description="rad (std)")
    joint_velocity_noise: Optional[PositiveFloat] = Field(None, description="rad/s (std)")
    window: Optional[PositiveFloat] = Field(None, description="joint data per leg residual (s)")
    stance_velocity_sigma: Optional[PositiveFloat] = Field(None, description="m/s")
    gate_chi2: Optional[PositiveFloat] = None
    cauchy_scale: Optional[PositiveFloat] = None
    update_period: Optional[PositiveFloat] = Field(None, description="joint data between updates in mode legs (s)")


class VikoSection(_Section):
    window_size: Optional[int] = Field(None, ge=3, description="frames in the sliding window")
    max_iterations: Optional[PositiveInt] = Field(None, description="solver iterations per frame")
    polish_iterations: Optional[NonNegativeInt] = Field(
        None, description="solver iterations after the outlier gate removed observations (0: none)")
    polish_min_outliers: Optional[PositiveInt] = Field(
        None, description="features the outlier gate must remove for the polish to run")
    function_tolerance: Optional[float] = Field(None, gt=0, lt=1,
                                                description="a solve stops when an iteration lowers the cost by less than this fraction")
    function_tolerance_lidar: Optional[float] = Field(
        None, gt=0, lt=1, description="function_tolerance after a LiDAR update that constrained the position in every "
                                      "direction (where it is degenerate, function_tolerance holds)")
    gradient_tolerance: Optional[PositiveFloat] = Field(
        None, description="a solve stops before a step when the step along the gradient (max-norm) is below this")
    model_error_tolerance: Optional[float] = Field(
        None, ge=0, description="a solve stops after a step its quadratic model predicted to within this x the "
                                "function tolerance x the cost, instead of computing the next step to discard it (0: off)")
    model_error_tolerance_lidar: Optional[float] = Field(
        None, ge=0, description="model_error_tolerance after a LiDAR update that constrained the position in every "
                                "direction (where it is degenerate, model_error_tolerance holds)")
    max_features: Optional[PositiveInt] = Field(None, description="features tracked per frame")
    klt_window: Optional[int] = Field(None, ge=3, description="KLT window (px)")
    klt_levels: Optional[NonNegativeInt] = Field(None, description="KLT pyramid levels above the image")
    klt_max_iterations: Optional[PositiveInt] = Field(None, description="KLT iterations per pyramid level at most")
    klt_epsilon: Optional[float] = Field(None, ge=0, description="KLT stops at a level once its step is below this (px)")
    min_features: Optional[PositiveInt] = Field(None, description="fewer tracked features: frame not used")
    min_mean_intensity: Optional[float] = Field(
        None, ge=0, description="left images of a lower mean grey level are not tracked (0: every frame)")
    min_feature_observations: Optional[PositiveInt] = Field(
        None, description="window frames that must have seen a feature before it enters the solve (1: at once)")
    w_co: Optional[float] = Field(None, ge=0, description="depth-consistency weight (eq. 6)")
    estimate_extrinsics: Optional[bool] = Field(None, description="estimate T_imu_cam0/1 in the window")
    estimate_stereo_extrinsic: Optional[bool] = Field(
        None, description="with estimate_extrinsics: the right camera's pose in the left's estimated too (off: the rig moves as one)")
    pixel_sigma: Optional[PositiveFloat] = Field(None, description="feature observation noise (px)")
    huber_px: Optional[PositiveFloat] = Field(None, description="Huber threshold (px)")
    lidar_scans: Optional[PositiveInt] = Field(None, description="recent scans for depth consistency")
    max_prior_chi2: Optional[PositiveFloat] = Field(None, description="gate on the solution vs the filter prior")
    foot_factors: Optional[bool] = Field(None, description="foot factors in the window (off: legs via the filter)")
    opencv_threads: Optional[bool] = Field(
        None, description="OpenCV's parallel loops in the front end on its worker threads (off: on the front end's thread)")


class SyncSection(_Section):
    max_latency: Optional[float] = Field(None, ge=0, description="buffering of out-of-order data (s)")


class PipelineOptions(_Section):
    max_seconds: Optional[PositiveFloat] = Field(None, description="stop after this much recording time")
    playback_rate: Optional[PositiveFloat] = Field(
        None, description="feed the recording at this multiple of its own speed (1: as recorded, like rosbag "
        "play); unset: as fast as possible")
    rerun: bool = Field(False, description="log the run to OUTPUT_DIR/run.rrd")
    output_dir: Optional[str] = Field(None, description="where `lviq run` writes its results")


class PipelineConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)

    preset: Optional[str] = Field(None, description="lviq.datasets preset name or preset YAML path")
    mode: Mode = "full"
    imu: ImuSection = ImuSection()
    init: InitSection = InitSection()
    lidar: LidarSection = LidarSection()
    map: MapSection = MapSection()
    liko: LikoSection = LikoSection()
    legs: LegsSection = LegsSection()
    viko: VikoSection = VikoSection()
    extrinsics: Extrinsics = Extrinsics()
    cameras: Dict[str, Camera] = Field(default_factory=dict, description="cam0, cam1 intrinsics (from the preset)")
    sync: SyncSection = SyncSection()
    pipeline: PipelineOptions = PipelineOptions()

    @property
    def uses_legs(self) -> bool:
        return self.mode in USES_LEGS

    @property
    def uses_lidar(self) -> bool:
        return self.mode in USES_LIDAR

    @property
    def uses_cameras(self) -> bool:
        return self.mode in USES_CAMERAS


# (section, field) -> attribute of _core.EstimatorConfig; the only place the two are tied.
CORE_FIELDS = {
    ("imu", "accel_noise_density"): "imu_accel_noise_density",
    ("imu", "gyro_noise_density"): "imu_gyro_noise_density",
    ("imu", "accel_random_walk"): "imu_accel_random_walk",
    ("imu", "gyro_random_walk"): "imu_gyro_random_walk",
    ("imu", "noise_inflation"): "imu_noise_inflation",
    ("imu", "gravity"): "gravity",
    ("imu", "max_dt"): "imu_max_dt",
    ("init", "window"): "static_init_window",
    ("init", "max_accel_std"): "static_init_max_accel_std",
    ("init", "max_gyro_std"): "static_init_max_gyro_std",
    ("lidar", "blind"): "lidar_blind",
    ("lidar", "max_range"): "lidar_max_range",
    ("lidar", "voxel_size"): "lidar_voxel_size",
    ("lidar", "point_stride"): "lidar_point_stride",
    ("lidar", "range_sigma"): "lidar_range_sigma",
    ("lidar", "bearing_sigma"): "lidar_bearing_sigma",
    ("map", "voxel_size"): "map_voxel_size",
    ("map", "max_layer"): "map_max_layer",
    ("map", "radius"): "map_radius",
    ("map", "num_threads"): "map_num_threads",
    ("map", "eviction_slack"): "map_eviction_slack",
    ("liko", "max_iterations"): "liko_max_iterations",
    ("liko", "convergence_eps"): "liko_convergence_eps",
    ("liko", "min_matches"): "liko_min_matches",
    ("liko", "degeneracy_ratio"): "liko_degeneracy_ratio",
    ("liko", "max_points"): "liko_max_points",
    ("liko", "estimate_extrinsic"): "liko_estimate_extrinsic",
    ("legs", "joint_position_noise"): "joint_position_noise",
    ("legs", "joint_velocity_noise"): "joint_velocity_noise",
    ("legs", "window"): "legs_window",
    ("legs", "stance_velocity_sigma"): "legs_stance_velocity_sigma",
    ("legs", "gate_chi2"): "legs_gate_chi2",
    ("legs", "cauchy_scale"): "legs_cauchy_scale",
    ("legs", "update_period"): "legs_update_period",
    ("viko", "window_size"): "viko_window_size",
    ("viko", "max_iterations"): "viko_max_iterations",
    ("viko", "polish_iterations"): "viko_polish_iterations",
    ("viko", "polish_min_outliers"): "viko_polish_min_outliers",
    ("viko", "function_tolerance"): "viko_function_tolerance",
    ("viko", "function_tolerance_lidar"): "viko_function_tolerance_lidar",
    ("viko", "gradient_tolerance"): "viko_gradient_tolerance",
    ("viko", "model_error_tolerance"): "viko_model_error_tolerance",
    ("viko", "model_error_tolerance_lidar"): "viko_model_error_tolerance_lidar",
    ("viko", "max_features"): "viko_max_features",
    ("viko", "klt_window"): "viko_klt_window",
    ("viko", "klt_levels"): "viko_klt_levels",
    ("viko", "klt_max_iterations"): "viko_klt_max_iterations",
    ("viko", "klt_epsilon"): "viko_klt_epsilon",
    ("viko", "min_features"): "viko_min_features",
    ("viko", "min_mean_intensity"): "viko_min_mean_intensity",
    ("viko", "min_feature_observations"): "viko_min_feature_observations",
    ("viko", "w_co"): "viko_w_co",
    ("viko", "estimate_extrinsics"): "viko_estimate_extrinsics",
    ("viko", "estimate_stereo_extrinsic"): "viko_estimate_stereo_extrinsic",
    ("viko", "pixel_sigma"): "viko_pixel_sigma",
    ("viko", "huber_px"): "viko_huber_px",
    ("viko", "lidar_scans"): "viko_lidar_scans",
    ("viko", "max_prior_chi2"): "viko_max_prior_chi2",
    ("viko", "foot_factors"): "viko_foot_factors",
    ("viko", "opencv_threads"): "front_end_opencv_threads",
    ("extrinsics", "T_imu_lidar"): "T_imu_lidar",
    ("extrinsics", "T_imu_cam0"): "T_imu_cam0",
    ("extrinsics", "T_imu_cam1"): "T_imu_cam1",
    ("sync", "max_latency"): "max_latency",
}


def _core_module():
    from lviq import _core

    if not hasattr(_core, "EstimatorConfig"):
        raise ConfigError("this build of lviq has no estimator (_core.EstimatorConfig); rebuild with `make build`")
    return _core


def to_estimator_config(config: PipelineConfig):
    """The `_core.EstimatorConfig` of a pipeline config (core defaults where a value is None)."""
    core = _core_module().EstimatorConfig()
    core.mode = config.mode
    for (section, name), attr in CORE_FIELDS.items():
        value = getattr(getattr(config, section), name)
        if value is not None:
            setattr(core, attr, np.asarray(value, dtype=np.float64) if attr.startswith("T_") else value)
    return core


def resolved(config: PipelineConfig) -> PipelineConfig:
    """A copy with every estimator value the config leaves to the core filled in from it."""
    core = to_estimator_config(config)
    data = config.model_dump()
    for (section, name), attr in CORE_FIELDS.items():
        value = getattr(core, attr)
        data[section][name] = np.asarray(value).tolist() if attr.startswith("T_") else value
    return PipelineConfig.model_validate(data)


def stereo_cameras(config: PipelineConfig):
    """(left, right) `lviq.vision.Camera` of the config's cam0/cam1 intrinsics, or None when
    either is missing. ConfigError for a camera model the core does not have."""
    from lviq.vision import camera_from_preset

    if "cam0" not in config.cameras or "cam1" not in config.cameras:
        return None
    try:
        return tuple(camera_from_preset(config.cameras[name]) for name in ("cam0", "cam1"))
    except ValueError as exc:
        raise ConfigError(f"cameras: {exc}") from None


def dump_config(config: PipelineConfig, path) -> Path:
    """Write the config as YAML (what `load_config_file` reads back)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = yaml.safe_dump(config.model_dump(mode="json"), sort_keys=False, default_flow_style=None)
    path.write_text("# lviq pipeline configuration (lviq run --config this file reproduces the run)\n" + text,
                    encoding="utf-8")
    return path
