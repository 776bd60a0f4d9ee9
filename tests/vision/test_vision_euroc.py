"""The front end on real images: EuRoC V1_01 (20 stereo pairs, real radtan distortion).

Skips when ../shared/data/euroc_v101_micro is absent.
"""

from pathlib import Path

import numpy as np
import pytest

from lviq import vision
from lviq.bench.stereo_matches import rectifier  # opencv is a core dependency

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "euroc_v101_micro"

pytestmark = pytest.mark.skipif(not (DATA / "mav0" / "cam0" / "data.csv").is_file(),
                                reason=f"EuRoC fragment not found at {DATA}")


@pytest.fixture(scope="module")
def euroc():
    import lviq.datasets as ds

    with ds.open(DATA) as rec:
        frames = [m for m in rec if isinstance(m, ds.StereoFrame)]
        rig = vision.stereo_rig_from_preset(rec.preset)
    assert len(frames) == 20
    tracker = vision.StereoFeatureTracker(rig.left, rig.right, rig.T_left_right)
    tracks = [tracker.track(f.t, f.left, f.right) for f in frames]
    return frames, rig, tracks


def test_corners_spread_over_the_image(euroc):
    frames, rig, tracks = euroc
    for t in tracks:
        n = len(t["ids"])
        assert n >= 120, f"only {n} features"
        grid, _, _ = np.histogram2d(t["left_pixels"][:, 1], t["left_pixels"][:, 0], bins=4,
                                    range=[[0, rig.left.height], [0, rig.left.width]])
        assert grid.min() >= 2, f"4x4 grid cell counts:\n{grid}"


def test_stereo_matches_lie_on_rectified_rows(euroc):
    frames, rig, tracks = euroc
    rectify = rectifier(rig)
    all_dy = []
    for t in tracks:
        ok = t["has_right"]
        assert ok.mean() > 0.5, f"{ok.sum()} of {len(ok)} features matched in the right image"
        left = rectify(t["left_pixels"][ok], False)
        right = rectify(t["right_pixels"][ok], True)
        dy = np.abs(left[:, 1] - right[:, 1])
        assert dy.max() < 1.0, f"a match {dy.max():.3f} px off its rectified row"
        all_dy.append(dy)
        # In front of the rig: the left x is right of the right x after rectification.
        assert (left[:, 0] - right[:, 0] > 0).all()
    dy = np.concatenate(all_dy)
    # The tracker rejects matches beyond 1 px from the calibrated epipolar line; most are far closer.
    assert np.percentile(dy, 95) < 0.8, f"vertical disparity p95 {np.percentile(dy, 95):.3f} px"
    assert np.median(dy) < 0.2


def test_tracks_persist_while_the_mav_stands_still(euroc):
    frames, rig, tracks = euroc
    first, last = tracks[0], tracks[-1]
    assert first["is_keyframe"]
    common = np.intersect1d(first["ids"], last["ids"])
    assert len(common) > 0.7 * len(first["ids"])
    assert np.median(last["track_lengths"]) == 20
    # Standing still: no parallax, so no keyframe after the first.
    assert not any(t["is_keyframe"] for t in tracks[1:])
    assert max(t["parallax"] for t in tracks) < 2.0


def test_superpixels_on_a_real_image(euroc):
    frames, rig, tracks = euroc
    grouper = vision.SuperpixelDepthGrouper(rig.left)
    labels = grouper.segment(frames[0].left)
    assert labels.shape == (frames[0].left.shape[0] // 2, frames[0].left.shape[1] // 2)
    n = len(np.unique(labels))
    assert 50 <= n <= 400
