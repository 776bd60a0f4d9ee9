"""Readers and world geometry shared by the simulator's tests."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np


def read_topics(recording: Path, topics=None) -> dict:
    """{topic: [(log_time_ns, message)]} through rosbags' AnyReader."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    out: dict = {}
    store = get_typestore(Stores.ROS1_NOETIC if recording.suffix == ".bag" else Stores.ROS2_HUMBLE)
    with AnyReader([recording], default_typestore=store) as reader:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        for conn, stamp, raw in reader.messages(connections=conns):
            out.setdefault(conn.topic, []).append((stamp, reader.deserialize(raw, conn.msgtype)))
    return out


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def load_tum(path: Path) -> np.ndarray:
    return np.loadtxt(path)


def world_geoms(scenario_path):
    """(plan, [(type, pos, R, size)] of every LiDAR-visible world geom) of a scenario."""
    from lviq.sim import Plan
    from lviq.sim.camera import render_fovy_deg
    from lviq.sim.scene import Scene

    plan = Plan.from_scenario(scenario_path)
    sc = plan.scenario
    scene = Scene.build(sc, plan.rig, plan.path.xy, render_fovy_deg(sc.cameras, plan.rig))
    m, d = scene.model, scene.data
    mujoco.mj_kinematics(m, d)
    ids = [g for g in range(m.ngeom) if m.geom(g).name.startswith("world/")]
    return plan, [(m.geom_type[g], d.geom_xpos[g].copy(), d.geom_xmat[g].reshape(3, 3).copy(), m.geom_size[g].copy())
                  for g in ids]


def surface_distance(p: np.ndarray, geoms) -> np.ndarray:
    """Unsigned distance from points (n, 3) to the nearest geom surface (analytic, per primitive)."""
    G = mujoco.mjtGeom
    best = np.full(len(p), np.inf)
    for gtype, pos, R, size in geoms:
        x = (p - pos) @ R  # into the geom frame
        if gtype == G.mjGEOM_PLANE:
            d = np.abs(x[:, 2])
        elif gtype == G.mjGEOM_SPHERE:
            d = np.abs(np.linalg.norm(x, axis=1) - size[0])
        elif gtype == G.mjGEOM_BOX:
            q = np.abs(x) - size
            d = np.abs(np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(1), 0))
        elif gtype == G.mjGEOM_CYLINDER:
            q = np.stack([np.hypot(x[:, 0], x[:, 1]) - size[0], np.abs(x[:, 2]) - size[1]], 1)
            d = np.abs(np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(1), 0))
        else:
            raise AssertionError(f"unexpected world geom type {gtype}")
        best = np.minimum(best, d)
    return best


def feet_world(recording_dir):
    """(times since start (n,), feet (n, 4, 3)): MuJoCo's forward kinematics of the recorded
    joints at the ground-truth poses, on the 200 Hz ground-truth grid."""
    from lviq.sim.robot import RobotModel
    from lviq.sim.transforms import quat_xyzw_to_matrix

    msgs = read_topics(recording_dir / "recording.mcap", ["/joint_states"])["/joint_states"]
    robot = RobotModel.load("go1")
    names = list(msgs[0][1].name)
    assert names == robot.joint_names
    q_ns = np.array([stamp_ns(m) for _, m in msgs])
    q = np.array([m.position for _, m in msgs])
    gt = load_tum(recording_dir / "groundtruth.tum")
    gt_ns = np.rint(gt[:, 0] * 1e9).astype(np.int64)
    k = np.searchsorted(q_ns, gt_ns - 1000)
    common = (k < len(q_ns)) & (np.abs(q_ns[np.minimum(k, len(q_ns) - 1)] - gt_ns) < 10_000)
    data = mujoco.MjData(robot.model)
    feet = []
    for i in np.flatnonzero(common):
        R = quat_xyzw_to_matrix(gt[i, 4:8])
        feet.append(gt[i, 1:4] + robot.feet_in_imu(data, q[k[i]]) @ R.T)
    return (gt_ns[common] - gt_ns[0]) * 1e-9, np.array(feet)  # (n,), (n, 4, 3)


def imu_dead_reckoning_error(recording_dir) -> np.ndarray:
    """Position error (n,) of the recorded IMU integrated from the first ground-truth pose at rest
    (trapezoidal, rotation by the mean rate), against the ground truth at its 200 Hz stamps."""
    from lviq._core import so3
    from lviq.sim.transforms import quat_xyzw_to_matrix

    msgs = read_topics(recording_dir / "recording.mcap", ["/imu/data"])["/imu/data"]
    t_ns = np.array([stamp_ns(m) for _, m in msgs])
    acc = np.array([[m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z] for _, m in msgs])
    gyr = np.array([[m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z] for _, m in msgs])
    gt = load_tum(recording_dir / "groundtruth.tum")
    gt_ns = np.rint(gt[:, 0] * 1e9).astype(np.int64)
    # The TUM text keeps 9 decimals: match samples on the shared 200 Hz grid by nearest stamp
    # (the ground truth's rows at camera frames lie between IMU samples and are left out).
    off_grid = (gt_ns - gt_ns[0]) % 5_000_000
    on_grid = np.minimum(off_grid, 5_000_000 - off_grid) < 1000
    assert on_grid.sum() >= len(gt_ns) // 2
    gt, gt_ns = gt[on_grid], gt_ns[on_grid]
    k_gt = np.searchsorted(t_ns, gt_ns - 1000)
    assert np.all(np.abs(t_ns[k_gt] - gt_ns) < 10_000)
    assert t_ns[0] == gt_ns[0]
    g = np.array([0.0, 0.0, -9.81])
    R = quat_xyzw_to_matrix(gt[0, 4:8])
    p, v = gt[0, 1:4].copy(), np.zeros(3)  # scenarios start standing still
    est = np.empty((len(t_ns), 3))
    est[0] = p
    dt = np.diff(t_ns) * 1e-9
    for k in range(len(t_ns) - 1):
        R1 = R @ so3.exp(0.5 * (gyr[k] + gyr[k + 1]) * dt[k])
        a0, a1 = R @ acc[k] + g, R1 @ acc[k + 1] + g
        p = p + v * dt[k] + (2 * a0 + a1) / 6 * dt[k] ** 2
        v = v + 0.5 * (a0 + a1) * dt[k]
        R = R1
        est[k + 1] = p
    return np.linalg.norm(est[k_gt] - gt[:, 1:4], axis=1)
