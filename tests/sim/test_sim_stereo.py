"""Stereo disparities agree with rendered depth; dark spans really drop the FAST corner count."""

import cv2
import numpy as np
import yaml

from lviq.sim import Plan
from lviq.sim.camera import StereoCamera, light_level, render_fovy_deg
from lviq.sim.robot import NOMINAL_Q
from lviq.sim.scene import Scene

from sim_helpers import read_topics, stamp_ns


def _calib(d):
    c = yaml.safe_load((d / "calibration.yaml").read_text())
    cams = []
    for name in ("cam0", "cam1"):
        fx, fy, cx, cy = c["cameras"][name]["intrinsics"]
        cams.append((np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1.0]]), np.array(c["cameras"][name]["distortion"]),
                     np.array(c["cameras"][name]["T_imu_cam"])))
    return cams


def _images(d, topics=("/stereo/left/image_raw", "/stereo/right/image_raw")):
    msgs = read_topics(d / "recording.mcap", list(topics))
    return [[(stamp_ns(m), m.data.reshape(m.height, m.width)) for _, m in msgs[t]] for t in topics]


def test_disparity_matches_rendered_depth(smoke_dir):
    (K0, D0, T0), (K1, D1, T1), = _calib(smoke_dir)
    left, right = _images(smoke_dir)
    i = 45  # t = 3 s: lit, moving
    (t_ns, L), (t_ns_r, Rimg) = left[i], right[i]
    assert t_ns == t_ns_r
    size = (L.shape[1], L.shape[0])
    T_c1_c0 = np.linalg.inv(T1) @ T0
    R1, R2, P1, P2, _, _, _ = cv2.stereoRectify(K0, D0, K1, D1, size, T_c1_c0[:3, :3].copy(), T_c1_c0[:3, 3:].copy(), alpha=0)
    m0 = cv2.initUndistortRectifyMap(K0, D0, R1, P1, size, cv2.CV_32FC1)
    m1 = cv2.initUndistortRectifyMap(K1, D1, R2, P2, size, cv2.CV_32FC1)
    Lr, Rr = cv2.remap(L, *m0, cv2.INTER_LINEAR), cv2.remap(Rimg, *m1, cv2.INTER_LINEAR)
    sgbm = cv2.StereoSGBM_create(minDisparity=0, numDisparities=64, blockSize=7, P1=8 * 49, P2=32 * 49,
                                 uniquenessRatio=10, speckleWindowSize=50, speckleRange=2, mode=cv2.STEREO_SGBM_MODE_HH)
    disp = sgbm.compute(Lr, Rr).astype(np.float64) / 16.0
    # Depth rendered by the simulator at the frame's pose, warped the same way as the left image.
    plan = Plan.from_scenario(smoke_dir / "scenario.yaml")
    sc = plan.scenario
    scene = Scene.build(sc, plan.rig, plan.path.xy, render_fovy_deg(sc.cameras, plan.rig))
    cam = StereoCamera(scene, sc.cameras, sc.lighting, plan.rig, sc.seed, noise=False)
    t = (t_ns - int(round(sc.t0 * 1e9))) * 1e-9
    depth = cam.render_depth(plan.body.transforms(t), NOMINAL_Q)
    cam.close()
    depth_r = cv2.remap(depth.astype(np.float32), *m0, cv2.INTER_NEAREST)
    baseline = -P2[0, 3] / P2[0, 0]
    assert abs(baseline - sc.cameras.baseline) < 1e-6
    expected = P1[0, 0] * baseline / np.maximum(depth_r, 1e-6)
    valid = (disp > 1.0) & (expected > 1.0) & (expected < 60) & (depth_r < 50)
    valid[:, :70] = False  # no match possible left of the disparity range
    assert valid.sum() > 20000, "too few matched pixels to judge"
    signed = (disp - expected)[valid]
    err = np.abs(signed)
    # A calibration or rendering mismatch shows as a bias; SGBM's own misses (occlusion edges,
    # weak texture) as a tail, hence the tolerant share within 1 px.
    assert abs(np.median(signed)) < 0.15, f"disparity bias {np.median(signed):.2f} px"
    assert np.median(err) < 0.5 and np.mean(err < 1.0) > 0.7, \
        f"median |disparity error| {np.median(err):.2f} px, within 1 px: {np.mean(err < 1.0):.2f}"


def test_dark_spans_drop_fast_corners(smoke_dir):
    sc = Plan.from_scenario(smoke_dir / "scenario.yaml").scenario
    (left,) = _images(smoke_dir, ["/stereo/left/image_raw"])
    fast = cv2.FastFeatureDetector_create(threshold=20)
    t0 = int(round(sc.t0 * 1e9))
    counts = {"lit": [], "dark": [], "blink_low": [], "blink_high": []}
    for t_ns, img in left:
        t = (t_ns - t0) * 1e-9
        n = len(fast.detect(img))
        level = light_level(sc.lighting, t)
        dark = any(e.type == "dark" and e.start <= t < e.end for e in sc.lighting.events)
        blink = any(e.type == "blink" and e.start <= t < e.end for e in sc.lighting.events)
        key = "dark" if dark else ("blink_low" if level < 0.5 else "blink_high") if blink else "lit"
        counts[key].append(n)
    lit, dark = np.mean(counts["lit"]), np.mean(counts["dark"])
    assert lit > 300, f"a lit frame should have plenty of FAST corners, has {lit:.0f}"
    assert dark < 0.05 * lit, f"dark {dark:.0f} vs lit {lit:.0f} corners"
    assert counts["blink_low"] and counts["blink_high"]
    assert np.mean(counts["blink_low"]) < 0.3 * np.mean(counts["blink_high"])
