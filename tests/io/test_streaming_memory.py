"""Long recordings stream: memory stays bounded through a reader and a frame-by-frame writer."""

import json
import tracemalloc

import cv2
import numpy as np

from rangetrack.io import open_sequence
from rangetrack.io.export_csv import open_csv_writer

N_FRAMES = 5000


def _long_png_folder(path, n):
    path.mkdir()
    (path / "intrinsics.json").write_text(json.dumps({"fx": 10, "fy": 10, "cx": 7.5, "cy": 5.5}))
    rng = np.random.default_rng(0)
    for i in range(n):
        cv2.imwrite(str(path / f"{i:06d}.png"), rng.integers(500, 4000, size=(12, 16)).astype(np.uint16))
    np.save(path / "joints.npy", rng.normal(size=(n, 15, 3)))


def test_memory_bounded_over_5000_frames(tmp_path):
    """PNG folder reader -> CSV writer (the JSON-lines writer streams the same way)."""
    _long_png_folder(tmp_path / "rec", N_FRAMES)
    seq = open_sequence(tmp_path / "rec")
    peaks = {}
    tracemalloc.start()
    try:
        with open_csv_writer(tmp_path / "t.csv") as cw:
            for frame in seq:
                # a stand-in "tracker": the frame's ground truth moved by its mean depth
                cw.write(frame.index, frame.timestamp_s, frame.joints_gt + frame.depth_mm.mean() / 1e4)
                if frame.index + 1 in (500, N_FRAMES):
                    peaks[frame.index + 1] = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert sum(1 for _ in open(tmp_path / "t.csv")) == 1 + 15 * N_FRAMES
    # ten times the frames, (almost) no more memory: nothing accumulates per frame
    assert peaks[N_FRAMES] - peaks[500] < 64 * 1024, peaks
    assert peaks[N_FRAMES] < 2 * 1024 * 1024, peaks
