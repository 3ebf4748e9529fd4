"""``rangetrack live``'s loop, driven by a stand-in camera (no hardware here)."""

import json
from types import SimpleNamespace

import numpy as np
import pytest

from rangetrack.cli.cmd_live import run_live
from rangetrack.io import load_track_npz
from rangetrack.io.cameras import LiveCamera
from tests.io._scene import scene_sequence


class FakeCamera(LiveCamera):
    """Plays a synthetic sequence like a camera; raises Ctrl-C after ``interrupt_after`` frames."""

    def __init__(self, seq, interrupt_after=None):
        self.seq, self.interrupt_after = seq, interrupt_after
        self.intrinsics, self.width, self.height, self.fps = seq.intrinsics, seq.width, seq.height, seq.fps

    def frames(self):
        for f in self.seq:
            if self.interrupt_after is not None and f.index == self.interrupt_after:
                raise KeyboardInterrupt
            yield f.depth_mm, f.timestamp_s

    def close(self):
        pass


class EchoTracker:
    """Returns the ground truth of the frame it is given, so the written track can be checked."""

    def __init__(self, seq):
        self.seq, self.t, self.masks = seq, 0, []

    def step(self, depth_mm, mask):
        self.masks.append(mask)
        j = self.seq.joints[self.t]
        self.t += 1
        state = np.full(15, 2 - self.t % 2, np.uint8)  # (tracked and inferred in turn, as Pose carries them)
        return SimpleNamespace(joints=j, scale=1.0, proposal=self.t % 2, objective=float(self.t), lost=False,
                               joint_state=state, joint_confidence=np.full(15, 0.5, np.float32))


def _run(seq, out, **kw):
    tracker = EchoTracker(seq)
    segment_calls = []

    def segmenter(intrinsics, shape):
        assert intrinsics == seq.intrinsics and shape == (seq.height, seq.width)

        def seg(depth, near_joints=None):
            segment_calls.append(near_joints)
            return depth < 4000
        return seg

    log = []
    n = run_live(FakeCamera(seq, kw.pop("interrupt_after", None)), out, make_tracker=lambda v, k: tracker,
                 make_segmenter=segmenter, log=SimpleNamespace(write=log.append, flush=lambda: None), **kw)
    return n, tracker, segment_calls, "".join(log)


def test_ctrl_c_writes_what_was_tracked(tmp_path):
    seq = scene_sequence(t=6)
    n, tracker, calls, log = _run(seq, str(tmp_path / "live.npz"), interrupt_after=4)
    assert n == 4 and "tracked 4 frames" in log
    tr = load_track_npz(tmp_path / "live.npz")
    np.testing.assert_allclose(tr.joints, seq.joints[:4])
    # segmentation is told where the person was in the previous frame
    assert calls[0] is None and np.array_equal(calls[1], seq.joints[0])
    assert np.array_equal(tracker.masks[0], seq.depth_mm[0] < 4000)


def test_streamed_jsonl_and_frame_limit(tmp_path):
    seq = scene_sequence(t=6)
    n, *_ = _run(seq, str(tmp_path / "live.jsonl"), max_frames=3)
    lines = (tmp_path / "live.jsonl").read_text().splitlines()
    assert n == 3 and len(lines) == 3
    assert json.loads(lines[2])["time"] == pytest.approx(2 / 25.0)


def test_streamed_csv_with_the_joint_states(tmp_path):
    # (the CSV writer once took 3 arguments where the live loop gave 6: a TypeError on the first frame)
    from rangetrack.io.track_files import load_track

    seq = scene_sequence(t=4)
    n, *_ = _run(seq, str(tmp_path / "live.csv"))
    assert n == 4
    tr = load_track(tmp_path / "live.csv")
    np.testing.assert_allclose(tr.joints, seq.joints[:4], atol=1e-6)
    lines = (tmp_path / "live.csv").read_text().splitlines()
    assert lines[0] == "frame,time,joint,x,y,z,state,confidence"
    head_rows = [line.split(",") for line in lines[1:] if line.split(",")[2] == "head"]
    assert [(r[6], r[7]) for r in head_rows] == [("1", "0.500"), ("2", "0.500"), ("1", "0.500"), ("2", "0.500")]


def test_npz_keeps_the_joint_states(tmp_path):
    seq = scene_sequence(t=3)
    _run(seq, str(tmp_path / "live.npz"))
    tr = load_track_npz(tmp_path / "live.npz")
    assert list(tr.joint_state[:, 0]) == [1, 2, 1]
    np.testing.assert_allclose(tr.joint_confidence, 0.5)


def test_unknown_output_format_refused_before_capture(tmp_path):
    from rangetrack.errors import InputError

    with pytest.raises(InputError, match=r"unknown track format '\.txt'"):
        _run(scene_sequence(t=1), str(tmp_path / "x.txt"))


def test_live_acquires_with_the_acquisition_rounds_by_default():
    import argparse

    from rangetrack.camera import Intrinsics
    from rangetrack.cli import cmd_live

    sub = argparse.ArgumentParser().add_subparsers()
    cmd_live.register(sub)
    p = sub.choices["live"]
    assert p.parse_args(["--camera", "realsense"]).acquisition_rounds == cmd_live.LIVE_ACQUISITION_ROUNDS == 2
    assert p.parse_args(["--camera", "realsense", "--acquisition-rounds", "0"]).acquisition_rounds == 0
    intr = Intrinsics(288.0, 288.0, 159.5, 119.5)
    assert cmd_live._default_tracker("full", intr, 2).config.acquisition_rounds == 2
    assert cmd_live._default_tracker("full", intr).config.acquisition_rounds == 0
    assert p.parse_args(["--camera", "realsense", "--upper-body"]).upper_body
    assert not p.parse_args(["--camera", "realsense"]).upper_body
    assert cmd_live._default_tracker("full", intr, 0, upper_body=True).config.upper_body


def test_live_smoothing_streamed_is_the_track_smoothed_at_the_end(tmp_path):
    from rangetrack.filters import smooth_track, smoothing_from
    from rangetrack.joints import JOINT_NAMES

    seq = scene_sequence(t=8)
    sm = smoothing_from("one-euro", "animation")
    _run(seq, str(tmp_path / "live.jsonl"), smoothing=sm)
    _run(seq, str(tmp_path / "live.npz"), smoothing=sm)
    _run(seq, str(tmp_path / "raw.npz"))
    whole, raw = load_track_npz(tmp_path / "live.npz"), load_track_npz(tmp_path / "raw.npz")
    streamed = np.array([[json.loads(line)["joints"][n] for n in JOINT_NAMES]
                         for line in (tmp_path / "live.jsonl").read_text().splitlines()], dtype=float)
    np.testing.assert_allclose(whole.joints_raw, raw.joints)
    np.testing.assert_allclose(whole.joints, smooth_track(raw, sm, seq.fps).joints)
    np.testing.assert_allclose(streamed, whole.joints, atol=1e-6)
    assert not np.allclose(whole.joints[1:], raw.joints[1:])
