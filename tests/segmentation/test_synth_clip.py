"""On a short rendered clip (Kinect noise, dropouts, shadows, furniture): IoU against the true mask."""

import numpy as np
import pytest

from rangetrack.segmentation import Segmenter, mask_iou, segment_sequence

synth = pytest.importorskip("rangetrack.synth")


@pytest.fixture(scope="module")
def clip():
    return synth.make_sequence("wave", frames=30, seed=7, body="primitives")


def test_learnt_background_iou(clip):
    masks = segment_sequence(clip)
    iou = mask_iou(masks, clip.extras["mask_true"])
    assert np.nanmean(iou) >= 0.85, iou


def test_near_joints_iou(clip):
    # fed the true pose of the previous frame, as the tracker feeds its last estimate
    seg = Segmenter(clip.intrinsics, (clip.height, clip.width))
    iou = [
        mask_iou(seg(clip.depth_mm[t], near_joints=clip.joints[max(t - 1, 0)]), clip.extras["mask_true"][t])
        for t in range(len(clip))
    ]
    assert np.mean(iou) >= 0.85, iou
