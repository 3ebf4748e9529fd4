"""``benchmarks/bench_acquisition.py``: the windows it tracks and the table it prints."""

import subprocess
import sys
from pathlib import Path

from rangetrack.io import save_sequence_npz

from ..tracker.render import arm_motion_sequence

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_acquisition.py"


def test_windows_and_table(tmp_path):
    (tmp_path / "tune").mkdir()
    save_sequence_npz(arm_motion_sequence(frames=12), tmp_path / "tune" / "arm.npz")
    sys.path.insert(0, str(SCRIPT.parent))
    try:
        from bench_acquisition import _run
    finally:
        sys.path.remove(str(SCRIPT.parent))
    name, err = _run((str(tmp_path / "tune" / "arm.npz"), "full", {}, 4, 5))
    assert name == "arm" and err.shape == (2, 5, 15)  # starts at frames 0 and 4 (8 + 5 > 12)
    proc = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path), "--every", "4", "--window", "5", "--jobs", "1"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    last = proc.stdout.strip().splitlines()[-1]
    assert last.startswith("# tune full {} every 4 window 5: starts 2 first ")
    proc = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path), "--window", "2"], capture_output=True, text=True)
    assert proc.returncode != 0 and "--window" in proc.stderr


def test_a_sequence_without_masks_is_refused_in_one_line(tmp_path):
    from rangetrack.io import ArraySequence

    (tmp_path / "tune").mkdir()
    seq = arm_motion_sequence(frames=6)
    save_sequence_npz(ArraySequence(seq.depth_mm, seq.intrinsics), tmp_path / "tune" / "nomask.npz")
    proc = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path), "--every", "2", "--window", "5", "--jobs", "1"],
                          capture_output=True, text=True)
    assert proc.returncode != 0 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines()[-1].endswith("nomask.npz: needs a mask on every frame and ground-truth "
                                                          "joints (a rendered set)")
