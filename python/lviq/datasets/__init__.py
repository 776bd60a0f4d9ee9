"""Recordings without ROS: ROS 1 bags, rosbag2 folders (sqlite3, mcap), bare MCAP files,
EuRoC ASL folders and CEAR sequence folders, read as time-ordered typed measurements.

    import lviq.datasets as ds
    with ds.open("run/recording.mcap", preset="go1") as rec:
        for m in rec:            # ImuSample, LidarScan, StereoFrame, JointState, GroundTruthPose
            ...
        print(rec.report.summary_lines())
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Union

from .measurements import CameraInfo, GroundTruthPose, ImuSample, JointState, LidarScan, StereoFrame
from .presets import Preset, available_presets, load_preset, resolve_preset
from .report import ReadReport, RecordingError

__all__ = ["open", "recording_preset", "Preset", "load_preset", "available_presets", "ReadReport",
           "RecordingError", "ImuSample", "LidarScan", "StereoFrame", "CameraInfo", "JointState", "GroundTruthPose"]


def open(path: Union[str, Path], preset: Union[str, Path, Preset, None] = None,
         topics: Optional[dict] = None, window: float = 0.5):
    """Open a recording for reading.

    `preset`: a shipped preset name (see `available_presets()`), a preset YAML path or a
    `Preset`; a `calibration.yaml` beside the recording overrides its values. `topics`: role ->
    topic overrides (roles: imu, lidar, cam0, cam1, cam0_info, cam1_info, joints, ground_truth;
    None disables a role). `window`: seconds of reordering. Raises RecordingError for user errors.
    """
    from .euroc import EurocRecording
    from .recording import Recording
    from .source import storage_of

    path = Path(path).expanduser()
    if not path.exists():
        raise RecordingError(f"{path}: no such file or folder")
    storage = storage_of(path)
    if storage in ("euroc", "cear"):
        from .cear import CearRecording

        p = load_preset(preset) if preset is not None else None
        return (EurocRecording if storage == "euroc" else CearRecording)(path, p, window)
    p, calib = resolve_preset(preset, path)
    return Recording(path, p, topics, calib, window)


def recording_preset(path: Union[str, Path], preset: Union[str, Path, Preset, None] = None) -> Optional[Preset]:
    """The preset (calibration applied) `open(path, preset)` reads the recording with: for an
    EuRoC folder its `sensor.yaml` files over the asked preset (else `euroc`), for a CEAR
    folder the asked preset (else `cheetah_cear`), for a bag a `calibration.yaml` beside it over
    the asked preset; None when neither is known. Raises RecordingError as `open` does."""
    from .cear import cear_preset
    from .euroc import euroc_preset
    from .source import storage_of

    path = Path(path).expanduser()
    storage = storage_of(path) if path.is_dir() else None
    if storage in ("euroc", "cear"):
        p = load_preset(preset) if preset is not None else None
        return euroc_preset(path, p) if storage == "euroc" else cear_preset(p)
    return resolve_preset(preset, path)[0]
