import imageio.v3 as iio
import numpy as np
import pytest

from rangetrack.viz.plots import plot_accuracy_vs_threshold, plot_error_over_time, plot_per_joint_accuracy


def test_plots_write_pngs(tmp_path):
    rng = np.random.default_rng(1)
    err = np.abs(rng.normal(0.05, 0.02, 50))
    err[10:13] = np.nan
    p1 = plot_error_over_time(err, tmp_path / "err.png", "error", fps=30.0)
    p2 = plot_per_joint_accuracy({"full": rng.random(15), "aicp": rng.random(15)}, tmp_path / "joints.png")
    th = np.linspace(0, 0.2, 21)
    p3 = plot_accuracy_vs_threshold({"full": (th, np.clip(th * 8, 0, 1))}, tmp_path / "thr.png")
    shapes = [iio.imread(p).shape for p in (p1, p2, p3)]
    assert shapes[0][:2] == (384, 960) and shapes[1][:2] == (456, 1200) and shapes[2][:2] == (480, 720)
    assert sorted(x.name for x in tmp_path.iterdir()) == ["err.png", "joints.png", "thr.png"]


def test_plots_refuse_bad_shapes(tmp_path):
    with pytest.raises(ValueError, match=r"expected \(15,\)"):
        plot_per_joint_accuracy({"full": np.ones(14)}, tmp_path / "x.png")
    with pytest.raises(ValueError, match="differ"):
        plot_accuracy_vs_threshold({"full": (np.ones(3), np.ones(4))}, tmp_path / "y.png")
    assert not list(tmp_path.iterdir())
