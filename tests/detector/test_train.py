"""Training end to end on a handful of rendered frames, and the train-detector command."""

import numpy as np
import pytest

from rangetrack.cli import main
from rangetrack.detector import Detector, load_model
from rangetrack.detector.dataset import training_frames
from rangetrack.detector.labels import PART_NAMES
from rangetrack.detector.train import TrainConfig, sample_pixels, train_model

pytest.importorskip("sklearn")


def test_sample_pixels_caps_each_part():
    rng = np.random.default_rng(0)
    parts = np.full((20, 30), 255, np.uint8)
    parts[:10, :10] = 0  # 100 pixels
    parts[15:17, 20:22] = 3  # 4 pixels
    mask = parts < 255
    depth = np.full(parts.shape, 2000, np.uint16)
    depth[0, 0] = 0  # no reading: never sampled
    px = sample_pixels(parts, mask, depth, 8, 21, rng)
    lab = parts[px[:, 0], px[:, 1]]
    assert (lab == 0).sum() == 8 and (lab == 3).sum() == 4 and len(px) == 12
    assert depth[px[:, 0], px[:, 1]].min() > 0 and len({tuple(p) for p in px}) == 12


def test_train_a_tiny_model_and_detect():
    frames = list(training_frames(12, seed=3))
    cfg = TrainConfig(trees=2, depth=14, features=60, max_features=20, min_samples_leaf=1)
    model = train_model(lambda c: frames[c::2], 2, PART_NAMES, cfg, seed=1, workers=0)
    assert model.forest.n_trees == 2 and model.meta["trees"] == 2 and len(model.meta["pixels"]) == 2
    f = frames[0]
    det = Detector(model, f.intrinsics)
    out = det.detect(f.depth_mm, f.mask)
    assert out.shape[1] == 5 and len(out) > 0
    assert set(out[:, 0].astype(int)) <= set(range(15))
    # on one of its own training frames the forest labels pixels far above chance
    pixels, probs = det.classify(f.depth_mm, f.mask)
    lab = f.parts[pixels[:, 0], pixels[:, 1]]
    ok = lab < 255
    assert (probs[ok].argmax(1) == lab[ok]).mean() > 0.3  # chance: 1 / 21


def test_train_detector_command(tmp_path, capsys):
    out = tmp_path / "m.npz"
    assert main(["train-detector", "--out", str(out), "--frames", "4", "--trees", "2", "--depth", "4"]) == 0
    model = load_model(out)
    assert model.meta["frames"] == 4 and model.forest.n_trees == 2
    assert main(["train-detector", "--out", str(out), "--frames", "zero"]) == 2
    assert "--frames: 'zero', expected an integer" in capsys.readouterr().err
    assert main(["train-detector", "--out", str(out), "--frames", "1", "--trees", "3"]) == 2


def test_train_detector_facing_command(tmp_path):
    from rangetrack.detector.facing import CLASS_NAMES, is_facing_model

    out = tmp_path / "f.npz"
    assert main(["train-detector", "--facing", "--out", str(out), "--frames", "16", "--trees", "2", "--depth", "4",
                 "--jobs", "1", "-q"]) == 0  # fmt: skip
    model = load_model(out)
    assert is_facing_model(model) and model.part_names == CLASS_NAMES and model.meta["kind"] == "facing"
    assert model.meta["body"] == "mesh" and model.forest.n_trees == 2


def test_facing_camera_in_any_roll():
    from rangetrack.detector.train import facing_camera
    from rangetrack.joints import JOINT_INDEX

    j = np.zeros((15, 3))
    j[:, 2] = 3.0
    for name, x, y in (("left_shoulder", 0.2, -0.5), ("right_shoulder", -0.2, -0.5), ("left_hip", 0.1, 0.0),
                       ("right_hip", -0.1, 0.0), ("neck", 0.0, -0.55), ("torso", 0.0, -0.3)):  # fmt: skip
        j[JOINT_INDEX[name], :2] = x, y
    assert facing_camera(j) == pytest.approx(1.0, abs=0.05)  # facing the camera: own left on the image's right
    turned = j.copy()
    turned[:, 0] *= -1  # seen from behind: own left on the image's left
    assert facing_camera(turned) == pytest.approx(-1.0, abs=0.05)
    upside_down = j.copy()
    upside_down[:, :2] *= -1  # rolled 180 degrees in the image: still facing the camera
    assert facing_camera(upside_down) == pytest.approx(1.0, abs=0.05)
