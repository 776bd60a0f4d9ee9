"""How a `PipelineConfig` is put together, lowest layer first:

1. the defaults (`PipelineConfig()`; estimator values left to the core);
2. the preset: `lviq.datasets` preset values (IMU and joint noise, extrinsics, camera
   intrinsics, robot URDF and feet), with the simulator's `calibration.yaml` beside the recording applied on top of them;
3. a YAML file (`--config FILE`, e.g. a `config.yaml` an earlier run wrote);
4. `--set section.key=value` overrides, then the explicit flags (`--preset`, `--mode`).

Each layer is a nested dict merged over the ones below; the result is validated once.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterable, Optional, Tuple

import yaml
from pydantic import BaseModel, ValidationError

from lviq.datasets import recording_preset
from lviq.datasets.presets import Preset, available_presets, load_preset

from .config import MODES, ConfigError, PipelineConfig


def merge(base: dict, top: dict) -> dict:
    """`top` over `base`, recursively for nested dicts (a list or a matrix replaces, whole)."""
    out = dict(base)
    for key, value in top.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merge(out[key], value)
        else:
            out[key] = value
    return out


def read_config_file(path) -> dict:
    """The mapping in a YAML config file (not validated yet: it is one layer)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"config file {path}: no such file")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise ConfigError(f"config file {path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"config file {path}: expected a mapping of sections, got {type(data).__name__}")
    return data


def _known_keys(model: type) -> str:
    return ", ".join(model.model_fields)


def parse_override(item: str) -> dict:
    """`liko.max_iterations=3` -> {"liko": {"max_iterations": 3}}. The value is read as YAML
    (numbers, true/false, null, [lists]); the key must name a field of `PipelineConfig`."""
    key, sep, text = item.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError(f"--set {item!r}: expected KEY=VALUE, e.g. liko.max_iterations=3")
    model: type = PipelineConfig
    parts = key.split(".")
    for depth, part in enumerate(parts):
        field = model.model_fields.get(part)
        if field is None:
            where = ".".join(parts[:depth]) or "the config"
            raise ConfigError(f"--set {key}: unknown key {part!r}; {where} has: {_known_keys(model)}")
        sub = field.annotation
        is_section = isinstance(sub, type) and issubclass(sub, BaseModel)
        last = depth == len(parts) - 1
        if last and is_section:
            raise ConfigError(f"--set {key}: {key} is a section; set one of its keys: {_known_keys(sub)}")
        if not last and not is_section:
            raise ConfigError(f"--set {key}: {'.'.join(parts[:depth + 1])} is a value, not a section")
        model = sub if is_section else model
    try:
        value = yaml.safe_load(text) if text.strip() else None
    except yaml.YAMLError:
        value = text
    layer: dict = {}
    node = layer
    for part in parts[:-1]:
        node = node.setdefault(part, {})
    node[parts[-1]] = value
    return layer


def preset_layer(preset: Optional[Preset]) -> dict:
    """The config values a preset (with its calibration.yaml applied) provides."""
    if preset is None:
        return {}
    noise, robot = preset.noise, preset.robot
    imu = {k: getattr(noise, k) for k in ("accel_noise_density", "gyro_noise_density", "accel_random_walk",
                                          "gyro_random_walk", "gravity")}
    legs = {"urdf": robot.urdf, "base_link": robot.imu_link if robot.urdf else None, "feet": robot.feet or None,
            "joint_position_noise": noise.joint_position_noise, "joint_velocity_noise": noise.joint_velocity_noise,
            "stance_velocity_sigma": noise.stance_velocity_sigma}
    layer = {"imu": imu, "legs": legs, "extrinsics": preset.extrinsics.model_dump()}
    out = {section: {k: v for k, v in values.items() if v is not None} for section, values in layer.items()}
    out["cameras"] = {name: cam.model_dump() for name, cam in preset.cameras.items()}
    return out


def validation_message(exc: ValidationError) -> str:
    """One line for the first problem pydantic found."""
    err = exc.errors()[0]
    where = ".".join(str(p) for p in err["loc"])
    if where == "mode":
        return f"unknown mode {err.get('input')!r}; modes: {', '.join(MODES)}"
    if err["type"] == "extra_forbidden":
        return f"unknown key {where}"
    return f"{where}: {err['msg'].removeprefix('Value error, ')} (got {err.get('input')!r})"


def build_config(recording=None, preset: Optional[str] = None, config_file=None,
                 overrides: Iterable[str] = (), mode: Optional[str] = None,
                 options: Optional[dict] = None) -> Tuple[PipelineConfig, Optional[Preset]]:
    """The layered config of a run, and the preset (calibration applied) it was built with.
    `options`: values of the `pipeline` section given as flags (max_seconds, playback_rate, rerun, output_dir).

    Raises ConfigError for a bad file, key or value, and lviq.datasets.RecordingError for an
    unknown preset or an unreadable calibration.yaml."""
    top: dict = read_config_file(config_file) if config_file is not None else {}
    for item in overrides:
        top = merge(top, parse_override(item))
    flags = {k: v for k, v in (("preset", preset), ("mode", mode)) if v is not None}
    options = {k: v for k, v in (options or {}).items() if v is not None}
    if options:
        flags["pipeline"] = options
    top = merge(top, flags)
    if "mode" in top and top["mode"] not in MODES:
        raise ConfigError(f"unknown mode {top['mode']!r}; modes: {', '.join(MODES)}")

    asked = top.get("preset")
    if recording is not None:  # what the reader will use: a folder's own calibration files too
        found = recording_preset(recording, asked)
    else:
        found = load_preset(asked) if asked is not None else None
    base = preset_layer(found)
    if asked is None and found is not None and found.name in available_presets():
        base["preset"] = found.name  # detected from calibration.yaml: say which one in config.yaml
    try:
        return PipelineConfig.model_validate(merge(base, top)), found
    except ValidationError as exc:
        raise ConfigError(validation_message(exc)) from None


def load_config_file(path) -> PipelineConfig:
    """A config file alone (no preset or recording), validated: what `dump_config` wrote."""
    try:
        return PipelineConfig.model_validate(read_config_file(path))
    except ValidationError as exc:
        raise ConfigError(f"config file {path}: {validation_message(exc)}") from None
