"""``benchmarks/bench_joint_bias.py``: a split tracked, its tracks kept, the table printed."""

import json
import subprocess
import sys
from pathlib import Path

from rangetrack.io import save_sequence_npz

from ..tracker.render import arm_motion_sequence

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_joint_bias.py"


def test_table_and_cache(tmp_path):
    (tmp_path / "test").mkdir()
    save_sequence_npz(arm_motion_sequence(frames=8), tmp_path / "test" / "arm.npz")
    cache, out = tmp_path / "cache", tmp_path / "bias.json"
    cmd = [sys.executable, str(SCRIPT), str(tmp_path), "--jobs", "1", "--cache", str(cache), "--json", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert any(line.startswith("arm ") for line in lines)
    assert any(line.startswith("left_hip ") for line in lines)
    assert "errors above 10 cm, share on each frame class: ok" in proc.stdout
    table = json.loads(out.read_text())
    assert set(table["joints"]) >= {"torso", "left_hip", "right_foot"}
    assert sum(table["classes"].values()) == 1.0
    kept = list(cache.glob("arm_*.npz"))
    assert len(kept) == 1
    # a second look reads the kept track: the same table
    again = subprocess.run(cmd, capture_output=True, text=True)
    assert again.returncode == 0 and again.stdout == proc.stdout
