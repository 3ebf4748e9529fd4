"""``benchmarks/bench_people.py``: the multi-person split scored with the ground truth as the track."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

from rangetrack.synth.benchmark import PeopleItem, write_benchmark

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_people.py"


@pytest.fixture(scope="module")
def tiny_set(tmp_path_factory):
    root = tmp_path_factory.mktemp("bench")
    people = (PeopleItem("crossing", 2, 5, resolution=(80, 60), frames=6),
              PeopleItem("side_by_side", 3, 6, resolution=(80, 60), frames=4))  # fmt: skip
    write_benchmark(root, workers=1, items=(), people=people, progress=False)
    return root


def test_oracle_scores_perfectly(tiny_set, tmp_path):
    out = tmp_path / "r.json"
    proc = subprocess.run([sys.executable, str(SCRIPT), str(tiny_set), "--oracle", "--json", str(out)],
                          capture_output=True, text=True)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "pooled MOTA 1.000 over 24 person-frames; identity switches 0" in proc.stdout
    assert "5/5 people at least 0.95" in proc.stdout and "min 1.000" in proc.stdout
    r = json.loads(out.read_text())
    assert r["oracle"] and [s["name"] for s in r["sequences"]] == ["people_crossing_n2_s5_kinect",
                                                                   "people_side_by_side_n3_s6_kinect"]  # fmt: skip
    for s in r["sequences"]:
        assert s["mota"] == 1.0 and s["idf1"] == 1.0 and s["idsw"] == 0
        assert all(p["ratio"] == 1.0 for p in s["people"])


def test_only_and_empty(tiny_set, tmp_path):
    proc = subprocess.run([sys.executable, str(SCRIPT), str(tiny_set), "--oracle", "--only", "crossing"],
                          capture_output=True, text=True)  # fmt: skip
    assert proc.returncode == 0 and "side_by_side" not in proc.stdout and "crossing" in proc.stdout
    proc = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path)], capture_output=True, text=True)
    assert proc.returncode == 2 and "no multi-person sequences" in proc.stdout


@pytest.mark.skipif(importlib.util.find_spec("rangetrack.tracker.multi") is not None,
                    reason="the multi-person tracker is here: the script tracks instead of skipping")
def test_without_the_multi_person_tracker_it_says_so(tiny_set):
    proc = subprocess.run([sys.executable, str(SCRIPT), str(tiny_set)], capture_output=True, text=True)
    assert proc.returncode == 0 and "rangetrack.tracker.multi.track_people not found" in proc.stdout


def test_stages_by_cpu_time(tiny_set):
    """``--stages --cpu``: the multi-person tracker's stages timed by the process's CPU time."""
    proc = subprocess.run([sys.executable, str(SCRIPT), str(tiny_set), "--segment", "--no-alone", "--stages", "--cpu",
                           "--only", "crossing"], capture_output=True, text=True)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "ms a frame over 6 frames (CPU time" in out
    stages = {line.split()[0]: float(line.split()[-1]) for line in out.splitlines()
              if line.startswith("  ") and line.split()[-1].replace(".", "", 1).isdigit()}
    assert stages["frame"] > 0 and stages["segmentation"] > 0 and stages["frame"] >= stages["segmentation"]
