"""``rangetrack experiments --quick`` end to end on a tiny benchmark, and its building blocks."""

from __future__ import annotations

import json
import re
import numpy as np
import pytest

from rangetrack.camera import backproject, project
from rangetrack.cli import main
from rangetrack.errors import InputError
from rangetrack.evaluation.detections import sample_detections
from rangetrack.evaluation.experiments import (
    QUICK_PLAN,
    component_configs,
    load_benchmark,
    loss_episodes,
    subsample,
)
from rangetrack.evaluation.jobs import DetectorSpec, Job, run_jobs
from rangetrack.tracker import TrackerConfig

from ..conftest import tiny_sequence

FRAMES = 40  # below the quick plan's 50: the report tracks the files whole, as `rangetrack eval` does


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    from rangetrack.synth.benchmark import BenchmarkItem, write_benchmark

    root = tmp_path_factory.mktemp("bench")
    items = (BenchmarkItem("test", "wave", 11, resolution=(160, 120), frames=FRAMES),
             BenchmarkItem("test", "kick", 12, resolution=(160, 120), frames=FRAMES),
             BenchmarkItem("tune", "wave", 13, resolution=(160, 120), frames=8))  # fmt: skip
    write_benchmark(root, workers=1, items=items)
    return root


@pytest.fixture(scope="module")
def quick_run(bench, tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert main(["experiments", "--data", str(bench), "--out", str(out), "--quick", "--jobs", "2"]) == 0
    return out, json.loads((out / "results.json").read_text())


def test_report_structure(quick_run):
    out, results = quick_run
    text = (out / "report.md").read_text()
    headings = [line for line in text.splitlines() if line.startswith("#")]
    for fig in ("Fig. 4", "Fig. 5 (left)", "Fig. 5 (right)", "Fig. 6"):
        assert any(fig in h for h in headings), fig
    assert any("published figures" in h for h in headings)
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    # Fig. 4 twice, Fig. 5 twice, Fig. 6, scaling, one error-over-time plot per sequence.
    assert len(images) == 6 + len(results["sequences"])
    for name in images:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    assert [s["name"] for s in results["sequences"]] == ["wave_s11_kinect", "kick_s12_kinect"]
    assert [s["body"] for s in results["sequences"]] == ["mesh", "mesh"] and "frames, mesh bodies" in text
    assert f"| accuracy (10 cm) | {results['headline']['accuracy']['full']:.3f} |" in text
    assert f"| jitter: 95th percentile (mm) | {results['headline']['steadiness']['full']['p95_mm']:.1f} |" in text


def test_results_are_consistent(quick_run):
    _, r = quick_run
    combos = {(c["zsurface"], c["silhouette"], c["jumps"], c["detections"]): c for c in r["fig6"]["combinations"]}
    assert len(combos) == 16
    # All four components on is the full tracker, none the articulated-ICP baseline, all but the
    # detector the full tracker without it.
    assert combos[(True, True, True, True)]["accuracy"] == r["fig4"]["accuracy"]["full"]
    assert combos[(False, False, False, False)]["accuracy"] == r["fig4"]["accuracy"]["aicp"]
    assert combos[(True, True, True, False)]["accuracy"] == r["fig4"]["accuracy"]["no_detector"]
    assert r["detector"]["average_precision"]["mean"] > 0.0
    thresholds = r["fig4"]["accuracy_vs_threshold"]["thresholds_m"]
    assert thresholds[0] == 0.02 and thresholds[-1] == 0.20
    for v in ("full", "aicp"):
        curve = r["fig4"]["accuracy_vs_threshold"][v]
        assert np.all(np.diff(curve) >= 0)
        assert curve[thresholds.index(0.1)] == r["fig4"]["accuracy"][v]
    det = r["fig5_detectors"]
    assert det["sequence"] == min(r["per_sequence"], key=lambda s: s["full"]["accuracy"])["name"]
    assert np.asarray(det["accuracy"]).shape == (len(QUICK_PLAN.recall), len(QUICK_PLAN.precision))
    assert det["accuracy"][0] == [det["no_detections"]] * len(QUICK_PLAN.precision)
    assert set(r["fig5_timing"]["stage_ms"]["full"]) >= {"preprocess", "correspondence", "gradient", "proposals"}
    assert r["fig5_timing"]["fps"]["full"] > 0
    assert [(x["width"], x["height"]) for x in r["scaling"]["resolution"]] == list(QUICK_PLAN.resolutions)
    assert [x["max_points"] for x in r["scaling"]["points"]] == list(QUICK_PLAN.points)
    assert r["paper"]["accuracy_full"] == 0.971
    for s in r["per_sequence"]:
        assert len(s["frame_error_m"]["full"]) == FRAMES
    steady = r["headline"]["steadiness"]
    assert set(steady) == {"full", "no_detector", "aicp", "detector"}
    for v in steady.values():
        assert 0.0 <= v["median_mm"] <= v["p95_mm"] and v["truth_median_mm"] <= v["truth_p95_mm"]
        assert np.isfinite(v["lag_frames"]) and v["samples"] > 0


def test_numbers_agree_with_rangetrack_eval(quick_run, bench, capsys):
    _, r = quick_run
    capsys.readouterr()
    for entry, row in zip(load_benchmark(bench, "test"), r["per_sequence"]):
        for variant in ("full", "aicp"):
            assert main(["eval", entry.path, "--variant", variant, "--json"]) == 0
            summary = json.loads(capsys.readouterr().out)
            assert summary["frames"] == row["frames"]
            assert summary["accuracy"] == row[variant]["accuracy"]
            assert summary["mean_error_m"] == pytest.approx(row[variant]["mean_error_m"], rel=1e-12)


def test_dask_cluster_gives_the_pool_numbers(bench):
    distributed = pytest.importorskip("distributed")
    entries = load_benchmark(bench, "test")
    full, aicp = TrackerConfig.preset("full"), TrackerConfig.preset("aicp")
    jobs = [Job(e.path, cfg) for e in entries for cfg in (full, aicp)]
    jobs.append(Job(entries[1].path, full, 20, DetectorSpec(0.6, 0.6, seed=5)))
    pool = run_jobs(jobs, n_jobs=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        remote = run_jobs(jobs, dask_address=cluster.scheduler_address, progress=False)
    for a, b in zip(pool, remote):
        np.testing.assert_array_equal(a.joints, b.joints)
        np.testing.assert_array_equal(a.proposal, b.proposal)
    assert len(remote[-1].joints) == 20


def test_missing_dask_extra_is_one_line_error(monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "distributed", None)
    with pytest.raises(InputError, match=r"rangetrack\[dask\]"):
        run_jobs([Job("x.npz", TrackerConfig())], dask_address="tcp://127.0.0.1:1")


def test_bad_input_exits_2(tmp_path, capsys):
    assert main(["experiments", "--data", str(tmp_path / "none"), "--out", str(tmp_path / "o")]) == 2
    assert "not a folder" in capsys.readouterr().err
    assert main(["experiments", "--data", str(tmp_path), "--out", str(tmp_path / "o"), "--jobs", "0"]) == 2
    assert "--jobs: 0, expected at least 1" in capsys.readouterr().err
    assert main(["experiments", "--data", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    assert "no sequences of split 'test'" in capsys.readouterr().err
    assert main(["experiments", "--data", str(tmp_path), "--out", str(tmp_path / "o"), "--split", "x"]) == 2
    assert "--split: 'x', expected test or tune" in capsys.readouterr().err


# ------------------------------------------------------------------------------------------ units
def test_component_configs_are_the_sixteen_combinations():
    combos = component_configs()
    assert len({c["config"] for c in combos}) == 16
    on = next(c["config"] for c in combos if c["zsurface"] and c["silhouette"] and c["jumps"] and c["detections"])
    off = next(c["config"] for c in combos
               if not (c["zsurface"] or c["silhouette"] or c["jumps"] or c["detections"]))
    assert on == TrackerConfig.preset("full")
    assert off == TrackerConfig.preset("aicp")
    assert all(c["config"].self_collision for c in combos)


def test_loss_episodes_hand_worked():
    e = np.array([0.05, 0.2, 0.3, 0.05, np.nan, 0.11, np.inf, 0.2])
    assert loss_episodes(e, 0.1) == [
        {"start": 1, "end": 3, "frames": 2, "recovered": True},
        {"start": 5, "end": 8, "frames": 3, "recovered": False},
    ]
    assert loss_episodes(np.full(4, 0.01), 0.1) == []


def test_subsample_keeps_geometry():
    seq = tiny_sequence(t=2, h=24, w=32)
    for factor in (2, 4):
        small = subsample(seq, factor)
        assert small.depth_mm.shape == (2, 24 // factor, 32 // factor)
        o = factor // 2
        np.testing.assert_array_equal(small.depth_mm[1], seq.depth_mm[1, o::factor, o::factor])
        # A small pixel and the large pixel it was taken from see the same 3-D point.
        u, v = np.array([0.0, 3.0, 5.0]), np.array([1.0, 2.0, 4.0])
        z = np.array([1.0, 2.0, 3.0])
        p = backproject(u, v, z, small.intrinsics)
        np.testing.assert_allclose(p, backproject(factor * u + o, factor * v + o, z, seq.intrinsics))
        np.testing.assert_allclose(project(p, seq.intrinsics)[:, 0], factor * u + o)
    assert subsample(seq, 1) is seq


def test_detections_follow_recall_and_precision():
    rng = np.random.default_rng(0)
    gt = rng.normal(size=(400, 15, 3))
    none = sample_detections(gt, 0.0, 1.0, seed=1)
    assert all(d.shape == (0, 5) for d in none)
    perfect = sample_detections(gt, 1.0, 1.0, seed=1)
    for t, d in enumerate(perfect):
        np.testing.assert_array_equal(d[:, 0], np.arange(15))
        np.testing.assert_array_equal(d[:, 1:4], gt[t])
        assert (d[:, 4] == 1.0).all()
    wrong = sample_detections(gt, 1.0, 0.0, seed=1)
    for t, d in enumerate(wrong):
        # Every label wrong: at another joint's true position of the same frame, never its own.
        dist = np.linalg.norm(d[:, None, 1:4] - gt[t][None], axis=2)
        src = dist.argmin(axis=1)
        assert np.allclose(dist[np.arange(15), src], 0) and (src != d[:, 0]).all()
    mixed = sample_detections(gt, 0.6, 0.3, seed=1)
    n = sum(len(d) for d in mixed)
    assert n / gt[:, :, 0].size == pytest.approx(0.6, abs=0.03)
    correct = sum(np.isclose(d[:, 1:4], gt[t][d[:, 0].astype(int)]).all(axis=1).sum() for t, d in enumerate(mixed))
    assert correct / n == pytest.approx(0.3, abs=0.03)
    # Common random numbers: more recall detects a superset of the joints.
    low = sample_detections(gt, 0.3, 0.3, seed=1)
    assert all(set(a[:, 0]) <= set(b[:, 0]) for a, b in zip(low, mixed))
    again = sample_detections(gt, 0.6, 0.3, seed=1)
    assert all(np.array_equal(a, b) for a, b in zip(mixed, again))


def test_detections_skip_unknown_truth():
    gt = np.zeros((2, 15, 3))
    gt[:, :, 0] = np.arange(15)
    gt[0, 4] = np.nan
    d = sample_detections(gt, 1.0, 1.0, seed=0)
    assert 4 not in d[0][:, 0] and len(d[0]) == 14 and len(d[1]) == 15
    with pytest.raises(ValueError, match="recall"):
        sample_detections(gt, 1.5, 0.5, seed=0)
    with pytest.raises(ValueError, match="expected"):
        sample_detections(gt[:, :3], 0.5, 0.5, seed=0)


def test_detector_job_with_recall_zero_is_the_plain_track(bench):
    path = load_benchmark(bench, "test")[0].path
    cfg = TrackerConfig.preset("full")
    plain, nodet = run_jobs([Job(path, cfg, 12), Job(path, cfg, 12, DetectorSpec(0.0, 0.5, 3))], n_jobs=1,
                            progress=False)  # fmt: skip
    np.testing.assert_array_equal(plain.joints, nodet.joints)


def test_tune_split_and_plain_folder(bench, tmp_path):
    assert [e.name for e in load_benchmark(bench, "tune")] == ["wave_s13_kinect"]
    folder = tmp_path / "plain"
    folder.mkdir()
    from rangetrack.io import save_sequence_npz

    save_sequence_npz(tiny_sequence(), folder / "b.npz")
    save_sequence_npz(tiny_sequence(), folder / "a.npz")
    assert [e.name for e in load_benchmark(folder, "test")] == ["a", "b"]


def test_the_body_is_read_from_the_manifest_and_primitives_without_it(tmp_path):
    from rangetrack.evaluation.experiments import load_benchmark
    from rangetrack.io import save_sequence_npz
    from rangetrack.synth import make_sequence

    (tmp_path / "test").mkdir()
    save_sequence_npz(make_sequence("wave", frames=1, seed=1, resolution=(80, 60), body="primitives"),
                      tmp_path / "test" / "a.npz")  # fmt: skip
    row = {"name": "a", "split": "test", "file": "test/a.npz", "motion": "wave", "seed": 1, "sensor": "kinect"}
    for rows, body in (([row], "primitives"), ([row | {"body": "mesh"}], "mesh")):  # an older manifest has no body
        (tmp_path / "manifest.json").write_text(json.dumps({"generator": "rangetrack.synth", "sequences": rows}))
        assert [e.body for e in load_benchmark(tmp_path, "test")] == [body]
    (tmp_path / "manifest.json").unlink()
    assert [e.body for e in load_benchmark(tmp_path, "test")] == [""]  # plain files: not known
