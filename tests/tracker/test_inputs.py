"""``Tracker.step`` checks its input as the readers do, and segments a frame without a mask itself:
the README's live loop works on a recording without masks (a PNG folder of a camera)."""

import logging

import numpy as np
import pytest

from rangetrack import Tracker, TrackerConfig, open_sequence
from rangetrack.errors import InputError
from rangetrack.evaluation.metrics import evaluate
from rangetrack.io import ArraySequence, plausible
from rangetrack.io.pngdir import save_png_folder
from rangetrack.synth import make_sequence
from rangetrack.tracker import track_sequence


@pytest.fixture(scope="module")
def wave():
    return make_sequence("wave", frames=12, seed=1, resolution=(160, 120), body="primitives")


@pytest.fixture(autouse=True)
def _fresh_warnings():
    plausible._warned.clear()


def test_live_loop_of_the_readme_on_a_png_folder_without_masks(wave, tmp_path):
    unmasked = ArraySequence(depth_mm=wave.depth_mm, intrinsics=wave.intrinsics, joints=wave.joints, name="cam")
    save_png_folder(unmasked, tmp_path / "recording")
    seq = open_sequence(tmp_path / "recording")
    assert not seq.has_mask
    tracker = Tracker(TrackerConfig.preset("full"), seq.intrinsics)
    joints = []
    for frame in seq:  # exactly the README's loop
        pose = tracker.step(frame.depth_mm, frame.mask)
        joints.append(pose.joints)
    ours = evaluate(np.stack(joints), wave.joints)["accuracy"]
    # the same as track_sequence, which segments the frames itself
    reference = evaluate(track_sequence(seq, TrackerConfig.preset("full")).joints, wave.joints)["accuracy"]
    assert ours == pytest.approx(reference, abs=1e-9)
    assert ours > 0.8


def test_float_metres_refused_naming_the_fix(wave):
    tracker = Tracker(TrackerConfig.preset("full"), wave.intrinsics)
    with pytest.raises(InputError, match=r"^depth_mm: has median [\d.]+: looks like metres, expected millimetres "
                       r"\(pass \(depth_m \* 1000\)\.astype\(np\.uint16\)\)"):
        tracker.step(wave.depth_mm[0] / 1000.0, wave.mask[0])


def test_tenth_millimetres_warned_about_naming_the_fix(wave, caplog):
    tracker = Tracker(TrackerConfig.preset("full"), wave.intrinsics)
    with caplog.at_level(logging.WARNING, "rangetrack"):
        tracker.step((wave.depth_mm[0].astype(np.uint32) * 10).clip(0, 65535).astype(np.uint16), wave.mask[0])
        tracker.step(wave.depth_mm[1], wave.mask[1])  # checked once: no second warning
    assert caplog.text.count("looks like 0.1 mm units") == 1 and "(pass (depth + 5) // 10)" in caplog.text


def test_intrinsics_of_another_resolution_warned_about_once(wave, caplog):
    k = wave.intrinsics
    tracker = Tracker(TrackerConfig.preset("full"), k.scaled(2.0))
    with caplog.at_level(logging.WARNING, "rangetrack"):
        for t in range(3):
            tracker.step(wave.depth_mm[t], wave.mask[t])
    assert caplog.text.count("principal point") == 1 and "160x120 image" in caplog.text


def test_shape_and_mask_shape_still_refused(wave):
    tracker = Tracker(TrackerConfig.preset("full"), wave.intrinsics)
    with pytest.raises(InputError, match=r"^depth_mm: shape \(160,\), expected \(H, W\)"):
        tracker.step(wave.depth_mm[0][0])
    with pytest.raises(InputError, match=r"^mask: shape \(3, 3\), expected \(120, 160\)"):
        tracker.step(wave.depth_mm[0], np.zeros((3, 3), bool))
    with pytest.raises(InputError, match="NaN, infinite or out-of-range"):
        d = wave.depth_mm[0].astype(np.float64)
        d[0, 0] = np.nan
        tracker.step(d)  # (no mask: checked before the segmenter sees it)


def test_reprs_are_short(wave):
    tracker = Tracker(TrackerConfig.preset("aicp"), wave.intrinsics)
    assert repr(tracker).startswith("<Tracker fx=") and "no person yet" in repr(tracker)
    assert "off: zsurface, silhouette, jumps, detections" in repr(tracker)
    pose = tracker.step(wave.depth_mm[0], wave.mask[0])
    assert repr(pose).startswith("Pose(head (") and "\n" not in repr(pose) and len(repr(pose)) < 120
    assert "tracking" in repr(tracker) and "1 frames" in repr(tracker)
