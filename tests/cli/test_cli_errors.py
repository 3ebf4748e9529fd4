import subprocess
import sys

import numpy as np

from rangetrack.cli import main


def test_info_prints_summary(tmp_path, tiny, capsys):
    from rangetrack.io import save_sequence_npz

    path = tmp_path / "seq.npz"
    save_sequence_npz(tiny, path)
    assert main(["info", str(path)]) == 0
    assert '"frames": 3' in capsys.readouterr().out


def test_bad_file_one_line_exit_2(tmp_path):
    path = tmp_path / "seq.npz"
    np.savez(path, depth=np.zeros((2, 4, 4), np.float32), intrinsics=np.ones(4))
    proc = subprocess.run(
        [sys.executable, "-m", "rangetrack", "info", str(path)], capture_output=True, text=True
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert lines == ["rangetrack: error: seq.npz: depth has dtype float32, expected uint16"]
    assert "Traceback" not in proc.stderr and proc.stdout == ""


def test_track_refuses_unknown_output_format_before_reading(tmp_path, capsys):
    # The sequence does not even exist: the output format is checked first.
    status = main(["track", str(tmp_path / "missing.npz"), "-o", str(tmp_path / "out.xyz")])
    assert status == 2
    assert "out.xyz: unknown track format '.xyz'" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
