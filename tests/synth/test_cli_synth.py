"""``rangetrack synth`` on the command line."""

import json

import numpy as np
import pytest

from rangetrack.cli import main
from rangetrack.io import load_sequence_npz
from rangetrack.synth.benchmark import BENCHMARK, QUICK, BenchmarkItem, write_benchmark


def test_list(capsys):
    assert main(["synth", "--list"]) == 0
    out = capsys.readouterr().out
    names = [line.split("\t")[0] for line in out.splitlines()]
    assert "wave" in names and "cartwheel" in names


def test_small_sequence_written_and_valid(tmp_path, capsys):
    out = tmp_path / "s.npz"
    assert main(["synth", "--motion", "arms_cross", "--frames", "3", "--seed", "4",
                 "--resolution", "160x120", "-o", str(out)]) == 0  # fmt: skip
    seq = load_sequence_npz(out)
    assert len(seq) == 3 and seq.width == 160 and seq.has_mask and seq.has_joints
    assert seq.extras["mask_true"].shape == (3, 120, 160)
    assert not list(tmp_path.glob(".*part*"))  # the temporary file was renamed


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--motion", "moonwalk", "-o", "x.npz"], "unknown motion 'moonwalk'"),
        (["--motion", "wave", "--frames", "ten", "-o", "x.npz"], "--frames: 'ten', expected an integer"),
        (["--motion", "wave", "--frames", "0", "-o", "x.npz"], "expected at least 1"),
        (["--motion", "wave", "--sensor", "lidar", "-o", "x.npz"], "expected kinect, tof, kinect-v2, realsense or realsense-d455"),
        (["--motion", "wave", "--resolution", "big", "-o", "x.npz"], "expected WxH"),
        (["--motion", "wave"], "expected -o OUT.npz"),
        (["--motion", "wave", "-o", "x.png"], "must be a .npz"),
        (["--bvh", "missing.bvh", "-o", "x.npz"], "missing.bvh: cannot read BVH file"),
        ([], "nothing to do"),
        (["--list", "--frames", "10"], "--frames: does not apply to --list"),
        (["--benchmark", "x", "-o", "x.npz"], "-o: does not apply to --benchmark"),
        (["--motion", "wave", "--quick", "-o", "x.npz"], "--quick: applies to --benchmark DIR only"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(argv, match, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["synth", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("rangetrack: error: ") and "\n" not in err
    assert match in err
    assert not (tmp_path / "x.npz").exists()


def test_benchmark_writer_layout(tmp_path):
    items = (
        BenchmarkItem("tune", "wave", 1, resolution=(160, 120), frames=3),
        BenchmarkItem("test", "kick", 2, sensor="tof", resolution=(176, 144), frames=2),
    )
    entries = write_benchmark(tmp_path, workers=1, items=items)
    manifest = json.loads((tmp_path / "manifest.json").read_text())["sequences"]
    assert manifest == entries
    assert [e["split"] for e in manifest] == ["tune", "test"]
    for e in manifest:
        assert set(e) >= {"name", "split", "motion", "seed", "sensor", "resolution", "frames", "subject_height"}
        seq = load_sequence_npz(tmp_path / e["file"])
        assert len(seq) == e["frames"] and [seq.width, seq.height] == e["resolution"]
        assert np.isfinite(seq.joints).all()
    assert (tmp_path / "tune" / "wave_s1_kinect.npz").exists()


def test_quick_set_small_and_apart_from_the_benchmark():
    assert {i.split for i in QUICK} == {"tune", "test"} and all(i.frames <= 30 for i in QUICK)
    assert {"cmu_131_01", "wave"} == {i.motion for i in QUICK}  # a bundled clip and a procedural motion
    assert not {i.name for i in QUICK} & {i.name for i in BENCHMARK}


def test_benchmark_quick_writes_the_quick_set(tmp_path, monkeypatch, capsys):
    import rangetrack.synth.benchmark as benchmark

    small = (BenchmarkItem("tune", "cmu_131_01", 9, resolution=(160, 120), frames=2),)
    monkeypatch.setattr(benchmark, "QUICK", small)
    assert main(["synth", "--benchmark", str(tmp_path), "--quick", "--workers", "1"]) == 0
    assert "1 sequences, 2 frames" in capsys.readouterr().out
    assert len(load_sequence_npz(tmp_path / "tune" / "cmu_131_01_s9_kinect.npz")) == 2


def test_demo_writes_sequence_picture_and_video(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--output-dir", str(out), "--frames", "2"]) == 0
    printed = capsys.readouterr().out
    seq = load_sequence_npz(out / "demo.npz")
    assert len(seq) == 2 and (seq.width, seq.height) == (320, 240)
    assert (out / "demo.png").stat().st_size > 0
    video = [p for p in out.iterdir() if p.suffix in (".mp4", ".gif")]
    assert len(video) == 1 and video[0].stat().st_size > 0
    for p in ("demo.npz", "demo.png", video[0].name):
        assert p in printed


def test_demo_bad_frames_exit_2(tmp_path, capsys):
    assert main(["demo", "--output-dir", str(tmp_path), "--frames", "many"]) == 2
    assert "--frames: 'many', expected an integer" in capsys.readouterr().err


@pytest.mark.parametrize("argv, body", [([], "mesh"), (["--body", "primitives"], "primitives"),
                                        (["--body", "mesh"], "mesh")])  # fmt: skip
def test_the_mesh_body_is_the_default(argv, body, tmp_path):
    out = tmp_path / "s.npz"
    assert main(["--quiet", "synth", "--motion", "wave", "--frames", "1", "--resolution", "80x60", *argv,
                 "-o", str(out)]) == 0  # fmt: skip
    assert str(load_sequence_npz(out).extras["body"]) == body


def test_benchmark_has_mesh_bodies_and_the_test_split_with_primitive_ones_beside(tmp_path, monkeypatch):
    import rangetrack.synth.benchmark as benchmark

    small = (BenchmarkItem("tune", "wave", 1, resolution=(80, 60), frames=2),
             BenchmarkItem("test", "kick", 2, resolution=(80, 60), frames=2))  # fmt: skip
    monkeypatch.setattr(benchmark, "BENCHMARK", small)
    monkeypatch.setattr(benchmark, "PRIMITIVES_TEST", (BenchmarkItem("test_primitives", "kick", 2, resolution=(80, 60),
                                                                     frames=2, body="primitives"),))  # fmt: skip
    for split in ("PEOPLE_BENCHMARK", "REALSENSE_BENCHMARK", "CLOSE_BENCHMARK"):
        monkeypatch.setattr(benchmark, split, ())
    assert main(["--quiet", "synth", "--benchmark", str(tmp_path / "m"), "--workers", "1"]) == 0
    rows = json.loads((tmp_path / "m" / "manifest.json").read_text())["sequences"]
    assert [(e["split"], e["body"]) for e in rows] == [("tune", "mesh"), ("test", "mesh"), ("test_primitives", "primitives")]
    mesh, prim = (load_sequence_npz(tmp_path / "m" / s / "kick_s2_kinect.npz") for s in ("test", "test_primitives"))
    assert str(mesh.extras["body"]) == "mesh" and str(prim.extras["body"]) == "primitives"
    np.testing.assert_array_equal(prim.depth_mm, load_sequence_npz(_primitive(tmp_path)).depth_mm)
    assert main(["--quiet", "synth", "--benchmark", str(tmp_path / "p"), "--workers", "1", "--body", "primitives"]) == 0
    rows = json.loads((tmp_path / "p" / "manifest.json").read_text())["sequences"]
    assert [(e["split"], e["body"]) for e in rows] == [("tune", "primitives"), ("test", "primitives")]


def _primitive(tmp_path):
    """The test item of the benchmark above rendered by ``synth --body primitives``."""
    out = tmp_path / "kick_primitives.npz"
    assert main(["--quiet", "synth", "--motion", "kick", "--seed", "2", "--frames", "2", "--resolution", "80x60",
                 "--body", "primitives", "-o", str(out)]) == 0  # fmt: skip
    return out
