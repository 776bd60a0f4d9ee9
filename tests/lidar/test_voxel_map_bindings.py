"""The voxel map through the Python bindings: matches, determinism, publication, eviction."""

import numpy as np
import pytest

from lviq import lidar
from lviq.bench import voxel_map as scene


def floor_points(rng, n=4000, z=0.3, extent=6.0):
    # z away from a voxel face: a face through the floor would split its noise between two voxels.
    xy = rng.uniform(-extent, extent, size=(n, 2))
    return np.column_stack([xy, z + 0.005 * rng.standard_normal(n)])


def iso(n, s=0.005):
    return np.repeat((s * s * np.eye(3))[None], n, axis=0)


def config(**kw):
    cfg = lidar.VoxelMapConfig()
    cfg.background_refit = False
    for k, v in kw.items():
        setattr(cfg, k, v)
    return cfg


def test_matches_a_floor_with_its_offset_as_residual():
    rng = np.random.default_rng(1)
    vmap = lidar.VoxelMap(config())
    pts = floor_points(rng)
    vmap.insert(pts, iso(len(pts)))
    assert vmap.num_planes > 100
    probe = np.column_stack([rng.uniform(-5, 5, size=(500, 2)), np.full(500, 0.31)])
    m = vmap.match(probe, iso(500))
    assert m["found"].mean() > 0.95
    f = m["found"]
    np.testing.assert_allclose(np.abs(m["normal"][f][:, 2]), 1.0, atol=0.02)
    signed = m["residual"][f] * np.sign(m["normal"][f][:, 2])
    assert np.median(signed) == pytest.approx(0.01, abs=0.003)
    assert (m["variance"][f] > 2.4e-5).all()  # at least the point's own noise, σ = 5 mm
    far = vmap.match(np.array([[0.0, 0.0, 0.5]]), iso(1))
    assert not far["found"][0]


def test_same_planes_and_matches_whatever_the_thread_count():
    rng = np.random.default_rng(2)
    scans = [scene.sweep(0.1 * k, rings=16, columns=300, rng=rng)[0] for k in range(3)]
    poses = []
    for k in range(3):
        R, p = scene.body_pose(0.1 * k)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, p
        poses.append(T)
    results = []
    for threads, background in ((1, False), (2, True), (3, False)):
        vmap = lidar.VoxelMap(config(num_threads=threads, background_refit=background))
        for pts, T in zip(scans, poses):
            vmap.insert_scan(pts, T)
        vmap.wait_for_background_work()
        probe = lidar.transform_points(poses[1], scans[1])
        m = vmap.match(probe, lidar.world_covariances(scans[1], poses[1], vmap.config.noise))
        results.append((vmap.planes(), m))
    ref_planes, ref_m = results[0]
    for planes, m in results[1:]:
        for key in ("normal", "center", "eigenvalues"):
            np.testing.assert_array_equal(planes[key], ref_planes[key])
        for key in ("found", "residual", "variance"):
            np.testing.assert_array_equal(m[key], ref_m[key])


def test_background_planes_appear_only_once_published():
    rng = np.random.default_rng(3)
    vmap = lidar.VoxelMap(config(background_refit=True))
    pts = floor_points(rng)
    vmap.insert(pts, iso(len(pts)))
    assert vmap.num_planes == 0
    vmap.wait_for_background_work()
    assert vmap.num_planes > 100


def test_remove_far_from_bounds_the_map():
    rng = np.random.default_rng(4)
    vmap = lidar.VoxelMap(config())
    pts = floor_points(rng, n=20000, extent=30.0)
    vmap.insert(pts, iso(len(pts)))
    before = vmap.num_voxels
    removed = vmap.remove_far_from(np.zeros(3), 10.0)
    assert removed > 0 and vmap.num_voxels == before - removed
    centers = vmap.planes()["center"]
    assert np.linalg.norm(centers, axis=1).max() < 10.0 + 1.0


def test_eviction_slack_skips_sweeps_until_a_voxel_may_be_beyond_it():
    rng = np.random.default_rng(5)
    assert lidar.VoxelMapConfig().eviction_slack == pytest.approx(0.1)
    pts = floor_points(rng, n=20000, extent=12.0)
    removed = {}
    for slack in (0.0, 0.5):
        vmap = lidar.VoxelMap(config(eviction_slack=slack))
        vmap.insert(pts, iso(len(pts)))
        vmap.remove_far_from(np.zeros(3), 15.0)  # the first call sweeps: all within 15 m
        # 3 m on: some voxels are beyond 15 m, none beyond 15 * 1.5 m.
        removed[slack] = vmap.remove_far_from(np.array([3.0, 0.0, 0.0]), 15.0)
    assert removed[0.0] > 0
    assert removed[0.5] == 0
    with pytest.raises(ValueError, match="eviction_slack"):
        lidar.VoxelMap(config(eviction_slack=-1.0))


def test_bad_input_raises_value_error():
    vmap = lidar.VoxelMap(config())
    with pytest.raises(ValueError, match="covariances"):
        vmap.insert(np.zeros((3, 3)), iso(2))
    with pytest.raises(ValueError, match="not finite"):
        vmap.insert(np.array([[np.nan, 0, 0]]), iso(1))
    with pytest.raises(ValueError, match="shape"):
        vmap.match(np.zeros((2, 2)), iso(2))
    with pytest.raises(ValueError, match="voxel_size"):
        lidar.VoxelMap(config(voxel_size=-1.0))
    cov = lidar.world_covariances(np.array([[10.0, 0, 0]]), np.eye(4), lidar.LidarNoise(0.02, 0.001))
    np.testing.assert_allclose(cov[0], np.diag([4e-4, 1e-4, 1e-4]), rtol=1e-12)
