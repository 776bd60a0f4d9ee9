"""Generates the messages of one block of simulated time, independently of every other block
(noise streams are seeded per block, scan or frame), so blocks can run in worker processes and
still give the same bytes."""

from __future__ import annotations

import numpy as np

from .engine_plan import Plan, ground_truth_times, sample_times
from .transforms import matrix_to_quat_xyzw

BLOCK_S = 1.0  # seconds of simulated time per block


class BlockGenerator:
    def __init__(self, scenario: dict, ros1: bool, sensors: bool = True):
        """sensors=False: only the plan and the clock (what the writing process needs)."""
        import mujoco

        from .camera import StereoCamera, render_fovy_deg
        from .encoders import JointEncoders
        from .imu import ImuModel
        from .lidar import SpinningLidar
        from .messages import MessageFactory
        from .scene import Scene

        self.plan = plan = Plan.from_scenario(scenario)
        sc = self.sc = plan.scenario
        self.ros1 = ros1
        self.make_factory = lambda: MessageFactory(ros1)
        self.imu = ImuModel(sc.imu, plan.body, plan.schedule.touchdowns(), sc.duration, sc.seed, sc.noise)
        self.enc = JointEncoders(sc.joints, plan.robot, plan.body, plan.footholds, sc.seed, sc.noise)
        self.lidar = self.cam = None
        self.t0_ns = int(round(sc.t0 * 1e9))
        if sensors and (sc.lidar.enabled or sc.cameras.enabled):
            scene = Scene.build(sc, plan.rig, plan.path.xy, render_fovy_deg(sc.cameras, plan.rig))
            mujoco.mj_kinematics(scene.model, scene.data)
            if sc.lidar.enabled:
                self.lidar = SpinningLidar(scene, sc.lidar, plan.rig.T_imu_lidar, sc.seed, sc.noise)
            if sc.cameras.enabled:
                self.cam = StereoCamera(scene, sc.cameras, sc.lighting, plan.rig, sc.seed, sc.noise)

    @property
    def topics(self) -> list:
        lidar = "livox" if self.sc.lidar.model == "mid360" else "cloud"
        return ["imu", "joints", "gt"] + ([lidar] if self.sc.lidar.enabled else []) + \
            (["left", "right", "left_info", "right_info"] if self.sc.cameras.enabled else [])

    def n_blocks(self) -> int:
        return int(np.ceil(self.sc.duration / BLOCK_S - 1e-9))

    def ns(self, t: float) -> int:
        return self.t0_ns + int(round(t * 1e9))

    def generate(self, block: int):
        """(messages, groundtruth TUM lines) of block `block`."""
        sc, plan, body, ns = self.sc, self.plan, self.plan.body, self.ns
        b0, b1 = block * BLOCK_S, min((block + 1) * BLOCK_S, sc.duration)
        msg = self.make_factory()
        t = sample_times(sc.imu.rate_hz, b0, b1)
        for ti, a, w in zip(t, *self.imu.measure(t, block)):
            msg.imu(ns(ti), a, w)
        tj = sample_times(sc.joints.rate_hz, b0, b1)
        qm, qdm, tau, q_true = self.enc.measure(tj, block)
        for i, ti in enumerate(tj):
            msg.joints(ns(ti), plan.robot.joint_names, qm[i], qdm[i], None if tau is None else tau[i])
        tg = ground_truth_times(sc, b0, b1)
        p, R = body.pose(tg)
        quat = matrix_to_quat_xyzw(R)
        tum = []
        for ti, pi, qi in zip(tg, p, quat):
            msg.pose(ns(ti), pi, qi)
            sec, nsec = divmod(ns(ti), 1_000_000_000)
            tum.append(f"{sec}.{nsec:09d} {pi[0]:.9f} {pi[1]:.9f} {pi[2]:.9f} "
                       f"{qi[0]:.9f} {qi[1]:.9f} {qi[2]:.9f} {qi[3]:.9f}\n")
        if self.lidar:
            last_start = sc.duration - 1.0 / sc.lidar.rate_hz + 1e-9  # whole scans only
            for ts in sample_times(sc.lidar.rate_hz, b0, min(b1, last_start)):
                scan = self.lidar.scan(ts, body.transforms)
                if sc.lidar.model == "mid360":
                    msg.livox(ns(ts), scan)
                else:
                    msg.cloud(ns(ts), scan, "t" if sc.lidar.model == "ouster16" else "time")
        if self.cam:
            self._frames(msg, b0, b1, tj, q_true)
        return msg.out, "".join(tum)

    def _frames(self, msg, b0: float, b1: float, tj: np.ndarray, q_true: np.ndarray) -> None:
        sc, rig, ns = self.sc, self.plan.rig, self.ns
        P0 = np.hstack([rig.K, np.zeros((3, 1))])
        P1 = P0.copy()
        P1[0, 3] = -rig.K[0, 0] * sc.cameras.baseline
        for tc in sample_times(sc.cameras.rate_hz, b0, b1):
            q_c = np.array([np.interp(tc, tj, q_true[:, j]) for j in range(12)])  # legs, as rendered
            left, right = self.cam.render_pair(self.plan.body.transforms(tc), q_c, tc)
            msg.image("left", ns(tc), left, "cam0")
            msg.image("right", ns(tc), right, "cam1")
            for key, frame, P in (("left_info", "cam0", P0), ("right_info", "cam1", P1)):
                msg.camera_info(key, ns(tc), frame, sc.cameras.width, sc.cameras.height, rig.K, rig.distortion, P)

    def close(self) -> None:
        if self.cam:
            self.cam.close()


_WORKER: dict = {}


def worker_init(scenario: dict, ros1: bool) -> None:
    _WORKER["gen"] = BlockGenerator(scenario, ros1)


def worker_generate(block: int):
    return _WORKER["gen"].generate(block)
