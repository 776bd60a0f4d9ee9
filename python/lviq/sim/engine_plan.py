"""The plan of a scenario: robot, sensor rig, path, gait, terrain, body trajectory and footholds."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .gait import Footholds, GaitSchedule
from .motion import BodyTrajectory
from .path import Path as BodyPath
from .robot import NOMINAL_STANCE, RobotModel
from .scenario import Scenario, ScenarioError, load_scenario
from .sensors import SensorRig
from .terrain import Terrain


@dataclass
class Plan:
    """Everything deterministic about a scenario before any sensor is simulated."""

    scenario: Scenario
    robot: RobotModel
    rig: SensorRig
    path: BodyPath
    schedule: GaitSchedule
    body: BodyTrajectory
    footholds: Footholds
    terrain: Terrain

    @classmethod
    def from_scenario(cls, scenario) -> "Plan":
        sc = load_scenario(scenario)
        robot = RobotModel.load(sc.robot)
        feet = robot.feet_in_imu(mujoco.MjData(robot.model), np.tile(NOMINAL_STANCE, 4))
        body_height = float(-feet[:, 2].mean() + robot.foot_radius)
        path = BodyPath.from_config(sc.path)
        schedule = GaitSchedule.from_scenario(sc)
        terrain = Terrain.from_scenario(sc, path)
        body = BodyTrajectory.from_scenario(sc, path, schedule, body_height, terrain)
        try:
            footholds = Footholds.plan(sc, schedule, feet[:, :2], robot.foot_radius, body.position_yaw, terrain)
        except ValueError as e:
            raise ScenarioError(str(e)) from None
        return cls(sc, robot, SensorRig.from_scenario(sc), path, schedule, body, footholds, terrain)


def sample_times(rate_hz: float, t_from: float, t_to: float) -> np.ndarray:
    """Times k / rate in [t_from, t_to) (exact multiples, so sensors share a clock)."""
    k0, k1 = int(np.ceil(t_from * rate_hz - 1e-9)), int(np.ceil(t_to * rate_hz - 1e-9))
    return np.arange(k0, k1) / rate_hz


def ground_truth_times(sc, t_from: float, t_to: float) -> np.ndarray:
    """The ground truth's times in [t_from, t_to): its own rate's grid and every instant an
    estimator gives a pose at, each camera frame and each scan's start (= the previous scan's
    end). evo associates an estimate with the truth at the nearest stamp; a 15 or 30 Hz frame
    between 200 Hz samples would be scored against the truth up to 2.5 ms away, 2.5 mm at a
    trot's 1 m/s, which on night_pronk was a fifth of `full`'s ATE (docs/viko_time.md)."""
    times = [sample_times(sc.groundtruth_rate_hz, t_from, t_to)]
    if sc.cameras.enabled:
        times.append(sample_times(sc.cameras.rate_hz, t_from, t_to))
    if sc.lidar.enabled:
        times.append(sample_times(sc.lidar.rate_hz, t_from, t_to))
    t = np.concatenate(times)
    _, first = np.unique(np.round(t * 1e9).astype(np.int64), return_index=True)  # one row per ns stamp
    return t[first]
