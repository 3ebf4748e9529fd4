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
    for entity in (b"world/points", b"world/ground_truth/joints", b"world/estimate/segments", b"world/camera/depth"):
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
