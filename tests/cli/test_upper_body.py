"""``track --upper-body``: the seated mode from the command line (knees and feet inferred)."""

import csv

from rangetrack.cli import main
from rangetrack.io import save_sequence_npz
from rangetrack.synth.closerange import make_close_sequence


def test_track_upper_body_marks_the_legs_inferred(tmp_path):
    seq = make_close_sequence("reach", "desk", "waist", frames=6, seed=2, resolution=(160, 120))
    save_sequence_npz(seq, tmp_path / "s.npz")
    assert main(["track", str(tmp_path / "s.npz"), "--upper-body", "-o", str(tmp_path / "t.csv"), "--no-progress"]) == 0
    with open(tmp_path / "t.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    legs = [r for r in rows if r["joint"].endswith(("_knee", "_foot"))]
    assert len(legs) == 6 * 4 and all(r["state"] == "1" and float(r["confidence"]) == 0.0 for r in legs)
    shoulders = [r for r in rows if r["joint"].endswith("_shoulder")]
    assert any(r["state"] == "2" for r in shoulders)  # the visible body is still tracked
