"""PipelineConfig: the layers (defaults < preset < calibration.yaml < YAML file < --set < flags),
their errors, and the dump/reload round trip."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from lviq import _core
from lviq.datasets import RecordingError
from lviq.pipeline import ConfigError, PipelineConfig, build_config, dump_config, load_config_file
from lviq.pipeline.config import to_estimator_config
from lviq.pipeline.layers import parse_override

HAS_ESTIMATOR = hasattr(_core, "EstimatorConfig")


@pytest.fixture
def recording(tmp_path):
    """A recording path with a simulator calibration.yaml beside it (the file itself is not read)."""
    rec = tmp_path / "recording.mcap"
    rec.write_bytes(b"")
    calib = {"robot": {"name": "go1", "urdf": "go1.urdf", "imu_link": "imu_link"},
             "imu": {"accel_noise_density": 0.005, "gravity": 9.8},
             "joints": {"position_noise": 0.004},
             "lidar": {"T_imu_lidar": [[1, 0, 0, 0.5], [0, 1, 0, 0], [0, 0, 1, 0.25], [0, 0, 0, 1]]}}
    (tmp_path / "calibration.yaml").write_text(yaml.safe_dump(calib))
    return rec


def test_defaults_leave_the_estimator_values_to_the_core():
    cfg, preset = build_config()
    assert preset is None and cfg.preset is None and cfg.mode == "full"
    assert cfg.imu.accel_noise_density is None and cfg.liko.max_iterations is None
    assert cfg.extrinsics.T_imu_lidar is None and cfg.pipeline.rerun is False


def test_preset_fills_noise_robot_and_extrinsics():
    cfg, preset = build_config(preset="go1")
    assert preset.name == "go1" and cfg.preset == "go1"
    assert cfg.imu.accel_noise_density == pytest.approx(2.0e-3)
    assert cfg.legs.urdf == "go1.urdf" and cfg.legs.base_link == "imu_link"
    assert cfg.legs.feet == ["FR_foot", "FL_foot", "RR_foot", "RL_foot"]
    assert cfg.legs.joint_velocity_noise == pytest.approx(2.0e-2)


@pytest.mark.skipif(not HAS_ESTIMATOR, reason="lviq._core built without the Estimator")
def test_simulator_presets_hold_planted_feet_tighter_than_the_core_default():
    """The simulator's point feet do not roll: its presets allow 1 cm/s of stance motion, the
    core's default (for real feet) stays 5 cm/s; a file or --set still wins over the preset."""
    core_default = _core.EstimatorConfig().legs_stance_velocity_sigma
    assert core_default == pytest.approx(0.05)
    for name in ("go1", "a1"):
        cfg, _ = build_config(preset=name)
        assert cfg.legs.stance_velocity_sigma == pytest.approx(0.01)
        assert to_estimator_config(cfg).legs_stance_velocity_sigma == pytest.approx(0.01)
    cfg, _ = build_config(preset="legkilo_go1")  # real Go1 recordings: the core's value
    assert cfg.legs.stance_velocity_sigma is None
    assert to_estimator_config(cfg).legs_stance_velocity_sigma == pytest.approx(core_default)
    cfg, _ = build_config(preset="go1", overrides=["legs.stance_velocity_sigma=0.03"])
    assert to_estimator_config(cfg).legs_stance_velocity_sigma == pytest.approx(0.03)


def test_calibration_beside_the_recording_overrides_the_preset(recording):
    cfg, _ = build_config(recording)
    assert cfg.preset == "go1"  # detected from calibration.yaml's robot name
    assert cfg.imu.accel_noise_density == pytest.approx(0.005)  # calibration
    assert cfg.imu.gyro_noise_density == pytest.approx(2.0e-4)  # go1 preset
    assert cfg.imu.gravity == pytest.approx(9.8)
    assert cfg.legs.joint_position_noise == pytest.approx(0.004)
    assert np.asarray(cfg.extrinsics.T_imu_lidar)[:3, 3].tolist() == [0.5, 0.0, 0.25]


def test_file_then_set_then_flags_each_override_the_layer_below(recording, tmp_path):
    cfg_file = tmp_path / "mine.yaml"
    cfg_file.write_text(yaml.safe_dump({"mode": "lio", "imu": {"accel_noise_density": 0.01},
                                        "liko": {"max_iterations": 5}, "lidar": {"blind": 0.3}}))
    cfg, _ = build_config(recording, config_file=cfg_file)
    assert (cfg.mode, cfg.imu.accel_noise_density, cfg.liko.max_iterations) == ("lio", 0.01, 5)
    assert cfg.imu.gyro_noise_density == pytest.approx(2.0e-4)  # still the preset's

    cfg, _ = build_config(recording, config_file=cfg_file, overrides=["liko.max_iterations=3", "mode=liko"])
    assert (cfg.mode, cfg.liko.max_iterations, cfg.lidar.blind) == ("liko", 3, 0.3)

    cfg, _ = build_config(recording, config_file=cfg_file, overrides=["mode=liko"], mode="legs",
                          options={"max_seconds": 4.0, "rerun": True})
    assert cfg.mode == "legs" and cfg.pipeline.max_seconds == 4.0 and cfg.pipeline.rerun


def test_set_values_are_read_as_yaml():
    assert parse_override("liko.max_iterations=3") == {"liko": {"max_iterations": 3}}
    assert parse_override("pipeline.rerun=true") == {"pipeline": {"rerun": True}}
    assert parse_override("legs.feet=[a, b]") == {"legs": {"feet": ["a", "b"]}}
    assert parse_override("imu.gravity=9.8") == {"imu": {"gravity": 9.8}}
    assert parse_override("legs.urdf=") == {"legs": {"urdf": None}}


@pytest.mark.parametrize("item, words", [
    ("liko.max_iter=3", ["unknown key 'max_iter'", "max_iterations"]),
    ("likoo.max_iterations=3", ["unknown key 'likoo'", "liko"]),
    ("liko=3", ["liko is a section", "max_iterations"]),
    ("mode.x=3", ["mode is a value"]),
    ("liko.max_iterations", ["expected KEY=VALUE"]),
])
def test_bad_set_keys_say_what_exists(item, words):
    with pytest.raises(ConfigError) as exc:
        build_config(overrides=[item])
    for w in words:
        assert w in str(exc.value)


@pytest.mark.parametrize("kwargs, words", [
    ({"overrides": ["liko.max_iterations=0"]}, ["liko.max_iterations", "greater than 0"]),
    ({"overrides": ["imu.gravity=heavy"]}, ["imu.gravity"]),
    ({"overrides": ["imu.noise_inflation=0.5"]}, ["imu.noise_inflation", "greater than or equal to 1"]),
    ({"overrides": ["viko.function_tolerance=1.5"]}, ["viko.function_tolerance", "less than 1"]),
    ({"overrides": ["viko.gradient_tolerance=0"]}, ["viko.gradient_tolerance", "greater than 0"]),
    ({"overrides": ["viko.model_error_tolerance=-1"]}, ["viko.model_error_tolerance", "greater than or equal to 0"]),
    ({"overrides": ["viko.model_error_tolerance_lidar=-1"]},
     ["viko.model_error_tolerance_lidar", "greater than or equal to 0"]),
    ({"overrides": ["viko.min_mean_intensity=-1"]}, ["viko.min_mean_intensity", "greater than or equal to 0"]),
    ({"overrides": ["viko.polish_iterations=-1"]}, ["viko.polish_iterations", "greater than or equal to 0"]),
    ({"overrides": ["viko.polish_min_outliers=0"]}, ["viko.polish_min_outliers", "greater than 0"]),
    ({"overrides": ["viko.klt_window=2"]}, ["viko.klt_window", "greater than or equal to 3"]),
    ({"overrides": ["viko.klt_levels=-1"]}, ["viko.klt_levels", "greater than or equal to 0"]),
    ({"overrides": ["viko.klt_max_iterations=0"]}, ["viko.klt_max_iterations", "greater than 0"]),
    ({"overrides": ["viko.klt_epsilon=-0.1"]}, ["viko.klt_epsilon", "greater than or equal to 0"]),
    ({"mode": "fast"}, ["unknown mode 'fast'", "full_no_legs"]),
    ({"overrides": ["mode=fast"]}, ["unknown mode 'fast'"]),
    ({"overrides": ["extrinsics.T_imu_lidar=[[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"]}, ["orthonormal"]),
])
def test_bad_values_are_one_line_errors(kwargs, words):
    with pytest.raises(ConfigError) as exc:
        build_config(**kwargs)
    assert "\n" not in str(exc.value)
    for w in words:
        assert w in str(exc.value)


@pytest.mark.skipif(not HAS_ESTIMATOR, reason="core built without the estimator")
def test_the_klt_settings_reach_the_core_and_the_core_checks_them():
    cfg, _ = build_config(overrides=["viko.klt_window=31", "viko.klt_levels=2", "viko.klt_max_iterations=7",
                                     "viko.klt_epsilon=0.05"])
    core = to_estimator_config(cfg)
    assert (core.viko_klt_window, core.viko_klt_levels, core.viko_klt_max_iterations) == (31, 2, 7)
    assert core.viko_klt_epsilon == 0.05
    core.viko_klt_window = 1  # past the pydantic layer: the core's own check
    with pytest.raises(ValueError, match="klt_window"):
        core.validate()
    core.viko_klt_window = 21
    core.viko_klt_max_iterations = 0
    with pytest.raises(ValueError, match="klt_max_iterations"):
        core.validate()


@pytest.mark.skipif(not HAS_ESTIMATOR, reason="core built without the estimator")
def test_the_model_error_tolerance_reaches_the_core_and_the_core_checks_it():
    assert to_estimator_config(build_config()[0]).viko_model_error_tolerance == 0.0  # the core's default: off
    core = to_estimator_config(build_config(overrides=["viko.model_error_tolerance=2"])[0])
    assert core.viko_model_error_tolerance == 2.0
    core.viko_model_error_tolerance = -1.0  # past the pydantic layer: the core's own check
    with pytest.raises(ValueError, match="model_error_tolerance"):
        core.validate()


@pytest.mark.skipif(not HAS_ESTIMATOR, reason="core built without the estimator")
def test_the_front_end_runs_opencv_on_its_own_thread_unless_told():
    assert to_estimator_config(build_config()[0]).front_end_opencv_threads is False
    cfg, _ = build_config(overrides=["viko.opencv_threads=true"])
    assert to_estimator_config(cfg).front_end_opencv_threads is True


def test_unknown_preset_is_a_recording_error():
    with pytest.raises(RecordingError, match="unknown preset 'go7'"):
        build_config(preset="go7")


def test_bad_config_files(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        build_config(config_file=tmp_path / "absent.yaml")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="expected a mapping"):
        build_config(config_file=tmp_path / "list.yaml")
    (tmp_path / "bad.yaml").write_text("imu: [unclosed\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        build_config(config_file=tmp_path / "bad.yaml")
    (tmp_path / "extra.yaml").write_text("liko: {max_iterations: 2, speed: 3}\n")
    with pytest.raises(ConfigError, match="unknown key liko.speed"):
        build_config(config_file=tmp_path / "extra.yaml")


def test_dump_and_reload_round_trip(recording, tmp_path):
    cfg, _ = build_config(recording, overrides=["liko.max_iterations=3", "map.voxel_size=0.4"], mode="liko",
                          options={"max_seconds": 2.5, "output_dir": str(tmp_path / "out")})
    path = dump_config(cfg, tmp_path / "out" / "config.yaml")
    assert load_config_file(path) == cfg
    # Used as --config on the same recording, the dump rebuilds the same config.
    again, _ = build_config(recording, config_file=path)
    assert again == cfg
    assert isinstance(again, PipelineConfig)


@pytest.mark.skipif(not HAS_ESTIMATOR, reason="this build has no _core.EstimatorConfig yet")
def test_every_core_value_has_a_config_field():
    from lviq.pipeline.config import CORE_FIELDS

    core_keys = set(_core.EstimatorConfig().to_dict()) - {"mode"}
    assert core_keys == set(CORE_FIELDS.values())


@pytest.mark.skipif(not HAS_ESTIMATOR, reason="this build has no _core.EstimatorConfig yet")
def test_resolved_config_carries_every_core_value(recording, tmp_path):
    from lviq.pipeline import resolved, to_estimator_config
    from lviq.pipeline.config import CORE_FIELDS

    cfg, _ = build_config(recording, overrides=["liko.max_iterations=3"])
    core = to_estimator_config(cfg)
    assert core.mode == "full" and core.liko_max_iterations == 3
    assert core.imu_accel_noise_density == pytest.approx(0.005)
    np.testing.assert_allclose(np.asarray(core.T_imu_lidar)[:3, 3], [0.5, 0.0, 0.25])
    full = resolved(cfg)
    for (section, name), attr in CORE_FIELDS.items():
        assert getattr(getattr(full, section), name) is not None, attr
    assert full.map.voxel_size == pytest.approx(_core.EstimatorConfig().map_voxel_size)
    assert load_config_file(dump_config(full, tmp_path / "c.yaml")) == full


def test_an_euroc_folders_own_calibration_enters_the_config(tmp_path):
    """The folder reader calibrates from mav0/cam*/sensor.yaml: the estimator's config must hold
    the same cameras and extrinsics (before, it held none unless --preset was given, so VIKO
    did not run on an EuRoC folder), not the euroc preset's values."""
    mav = tmp_path / "mav0"
    (mav / "imu0").mkdir(parents=True)
    (mav / "imu0" / "data.csv").write_text("#timestamp [ns],w_x,w_y,w_z,a_x,a_y,a_z\n1000000000,0,0,0,0,0,9.81\n")
    for cam, (tx, fx) in {"cam0": (0.01, 400.0), "cam1": (0.12, 402.0)}.items():
        (mav / cam).mkdir()
        (mav / cam / "data.csv").write_text("#timestamp [ns],filename\n")
        T = [1, 0, 0, tx, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]
        (mav / cam / "sensor.yaml").write_text(
            "%YAML:1.0\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n"
            f"  data: {T}\nrate_hz: 20\nresolution: [640, 400]\ncamera_model: pinhole\n"
            f"intrinsics: [{fx}, {fx + 1}, 320.5, 200.5]\ndistortion_model: radial-tangential\n"
            "distortion_coefficients: [0.01, -0.002, 0.0, 0.0]\n")
    cfg, preset = build_config(tmp_path, mode="vio")
    assert cfg.preset == "euroc" and preset.name == "euroc"
    assert cfg.cameras["cam0"].intrinsics == [400.0, 401.0, 320.5, 200.5]
    assert cfg.cameras["cam1"].width == 640 and cfg.cameras["cam1"].height == 400
    assert cfg.extrinsics.T_imu_cam0[0][3] == pytest.approx(0.01)
    assert cfg.extrinsics.T_imu_cam1[0][3] == pytest.approx(0.12)
