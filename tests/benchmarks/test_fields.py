"""``benchmarks/_fields.py``: the ``--body`` values the benchmark scripts share."""

import subprocess
import sys
from pathlib import Path

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"

# Run in a child process: use_prototype replaces the process's default body.
CHILD = """
import sys
sys.path.insert(0, {bench!r})
import numpy as np
from _fields import parse_body, use_prototype
from rangetrack.body import model

assert parse_body(["xml"]) == {{"xml": True}}
assert parse_body(["upper_arm=None", "hip_rise=0.0"]) == {{"upper_arm": None, "hip_rise": 0.0}}
shipped = model.default_body_model()
use_prototype({{}})
assert model.default_body_model() is shipped
use_prototype({{"xml": True}})
xml = model.default_body_model()
expected = model.build_body_model(geometry=model.BodyGeometry.xml())
assert np.array_equal(xml.cap_r, expected.cap_r)
assert not np.array_equal(xml.cap_r, shipped.cap_r)
print("ok")
"""


def test_use_prototype_sets_the_default_body():
    proc = subprocess.run([sys.executable, "-c", CHILD.format(bench=str(BENCHMARKS))], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "ok"
