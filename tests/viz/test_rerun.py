import sys

import numpy as np
import pytest

from rangetrack.cli import main
from rangetrack.io import Track, save_sequence_npz, save_track_npz


@pytest.fixture
def seq_and_track(tmp_path, stick):
    seq = tmp_path / "seq.npz"
    save_sequence_npz(stick, seq)
    n = len(stick)
    track = tmp_path / "track.npz"
    save_track_npz(Track.from_frames(stick.joints + 0.02, np.ones(n), np.zeros(n), np.ones(n)), track)
    return seq, track


def test_rerun_save_writes_rrd(tmp_path, seq_and_track):
    pytest.importorskip("rerun")
    seq, track = seq_and_track
    out = tmp_path / "rec" / "view.rrd"
    assert main(["view", str(seq), "--track", str(track), "--rerun", "--save", str(out), "--frames", "1:4"]) == 0
    data = out.read_bytes()
    assert data[:4] == b"RRF2"  # rerun's recording file magic
    for entity in (b"world/points", b"world/ground_truth/joints", b"world/estimate/bones", b"world/camera/depth"):
        assert entity in data, entity
    assert [p.name for p in out.parent.iterdir()] == ["view.rrd"]


def test_rerun_missing_extra_one_line(tmp_path, seq_and_track, monkeypatch, capsys):
    seq, _ = seq_and_track
    monkeypatch.setitem(sys.modules, "rerun", None)  # import rerun now raises ImportError
    assert main(["view", str(seq), "--rerun", "--save", str(tmp_path / "x.rrd")]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        "rangetrack: error: view --rerun needs the 'rerun' extra: pip install 'rangetrack[rerun]'"
    ]
    assert not (tmp_path / "x.rrd").exists()


def test_capsule_poses_turn_z_onto_the_segment():
    from scipy.spatial.transform import Rotation

    from rangetrack.viz.rerun_view import capsule_poses

    rng = np.random.default_rng(4)
    a = rng.normal(size=(6, 3))
    d = rng.normal(size=(6, 3))
    d[4] = (0.0, 0.0, -0.3)  # antiparallel to +z
    d[5] = (0.0, 0.0, 0.7)  # along +z
    lengths, q = capsule_poses(a, a + d)
    np.testing.assert_allclose(lengths, np.linalg.norm(d, axis=1))
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0)
    turned = Rotation.from_quat(q).apply(np.tile([0.0, 0.0, 1.0], (6, 1)))  # scipy: (x, y, z, w)
    np.testing.assert_allclose(turned * lengths[:, None], d, atol=1e-12)


class _TwoCapsules:
    """A body model of two capsules (the shape of rangetrack.body.BodyModel's interface)."""

    n_joints = 15
    cap_r = np.array([0.05, 0.1])
    cap_names = ("upper", "lower")

    def endpoints(self, joints):
        return joints[[0, 2]], joints[[1, 3]]


def test_rerun_logs_capsules_of_a_body_model(tmp_path, stick):
    pytest.importorskip("rerun")
    from rangetrack.viz.rerun_view import log_to_rerun

    n = len(stick)
    track = Track.from_frames(stick.joints, np.ones(n), np.zeros(n), np.ones(n))
    out = tmp_path / "caps.rrd"
    log_to_rerun(stick, track, slice(0, 2), save=out, body_model=_TwoCapsules())
    data = out.read_bytes()
    assert b"world/estimate/capsules" in data and b"lower" in data
