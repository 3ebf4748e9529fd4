"""The model shipped inside the package: it loads, and finds a standing person's head and torso."""

import numpy as np

from rangetrack.detector import Detector, default_model_path, load_model
from rangetrack.detector.labels import PART_NAMES
from rangetrack.joints import JOINT_INDEX, JOINT_NAMES
from rangetrack.synth import make_sequence


def test_shipped_model_loads_and_detects():
    path = default_model_path()
    assert path.is_file() and path.stat().st_size <= 20 * 2**20
    model = load_model(None)
    assert model.part_names == PART_NAMES and model.joint_names == JOINT_NAMES
    assert model.meta["frames"] > 0
    seq = make_sequence("wave", frames=1, seed=11, body="primitives")  # the body the shipped model was trained on
    det = Detector(model, seq.intrinsics).detect(seq.depth_mm[0], seq.mask[0])
    assert det.shape[1] == 5 and ((det[:, 4] > 0) & (det[:, 4] < 1)).all()
    for name in ("head", "torso"):
        rows = det[det[:, 0] == JOINT_INDEX[name]]
        assert len(rows) and np.linalg.norm(rows[0, 1:4] - seq.joints[0, JOINT_INDEX[name]]) < 0.15, name
