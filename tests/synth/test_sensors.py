"""Sensor models against their stated noise, quantisation, shadow and flying-pixel behaviour."""

import numpy as np
import pytest

from rangetrack.camera import kinect_v1_intrinsics
from rangetrack.synth import _kernels
from rangetrack.synth.body import BOX, N_PARAMS, PLANE
from rangetrack.synth.render import render_depth
from rangetrack.synth.sensors import (
    KINECT_BASELINE,
    KINECT_FOCAL_NATIVE,
    KINECT_SUBPIXEL,
    kinect_measure,
    kinect_sigma,
    kinect_step,
    make_sensor,
    tof_measure,
    tof_sigma,
)
from rangetrack.errors import InputError


@pytest.mark.parametrize("z", [2.0, 4.0])
def test_kinect_noise_on_a_flat_wall_matches_sigma(z):
    sensor = make_sensor("kinect", (320, 240))
    rng = np.random.default_rng(int(z))
    samples = []
    for _ in range(8):
        d = kinect_measure(np.full((240, 320), z), np.zeros((240, 320), bool), sensor, rng)
        samples.append(d[d > 0] / 1000.0)
    s = np.concatenate(samples)
    sigma = float(kinect_sigma(z))
    assert sigma == pytest.approx(1.43e-3 * z * z)
    assert s.std() == pytest.approx(sigma, rel=0.08)
    assert abs(s.mean() - z) < 0.2 * sigma
    # Every value lies on the disparity grid (1/8 px at 580 px, 7.5 cm), up to mm rounding.
    d8 = KINECT_FOCAL_NATIVE * KINECT_BASELINE * KINECT_SUBPIXEL / np.unique(s)
    assert np.abs(d8 - np.round(d8)).max() < 0.05
    step = float(kinect_step(z))
    assert step == pytest.approx(z * z / (KINECT_FOCAL_NATIVE * KINECT_BASELINE * KINECT_SUBPIXEL))
    gaps = np.diff(np.unique(s))
    assert np.median(gaps) == pytest.approx(step, rel=0.1)
    holes = 1.0 - s.size / (8 * 240 * 320)
    assert 0.0 < holes < 0.02  # speckle holes exist but are rare on a flat wall
    # Part of the noise is correlated between neighbouring pixels (the matching window).
    a, b = d[:, :-1].astype(float), d[:, 1:].astype(float)
    both = (a > 0) & (b > 0)
    corr = np.corrcoef(a[both], b[both])[0, 1]
    assert 0.15 < corr < 0.6


def _box_before_wall(width, height, k, box_z=1.5, wall_z=3.0):
    kinds = np.array([BOX, PLANE], dtype=np.int64)
    params = np.zeros((2, N_PARAMS))
    params[0, 0:3] = [0.0, 0.0, box_z]
    params[0, 3:12] = np.eye(3).reshape(9)
    params[0, 12:15] = [0.2, 0.2, 0.05]
    params[1, 0:4] = [0.0, 0.0, 1.0, wall_z]
    return kinds, params


def test_kinect_projector_shadow_band_left_of_objects():
    """The projector at +x leaves a band of no depth on the wall to the left of a box."""
    k = kinect_v1_intrinsics(320, 240)
    kinds, params = _box_before_wall(320, 240, k)
    z, _ = render_depth(kinds, params, k, 320, 240)
    zp, _ = render_depth(kinds, params, k, 320, 240, origin=(KINECT_BASELINE, 0.0, 0.0))
    shadow = np.zeros((240, 320), bool)
    _kernels.projector_shadow(z, zp, k.fx, k.cx, KINECT_BASELINE, 0.01, 0.01, shadow)
    row = 120
    box_cols = np.nonzero(z[row] < 2.0)[0]
    band = np.nonzero(shadow[row])[0]
    expected = k.fx * KINECT_BASELINE * (1 / 1.45 - 1 / 3.0)  # front face at 1.45 m
    assert band.size == pytest.approx(expected, abs=1.5)
    assert band.max() < box_cols.min()  # left of the box, nothing on its right
    assert not shadow[z < 2.0].any()  # the box itself is lit


def test_tof_flying_pixels_at_edges_and_noise():
    sensor = make_sensor("tof")
    k = sensor.intrinsics
    kinds, params = _box_before_wall(sensor.width, sensor.height, k, box_z=2.0, wall_z=3.5)
    z, _ = render_depth(kinds, params, k, sensor.width, sensor.height)
    rng = np.random.default_rng(5)
    d = tof_measure(z, sensor, rng) / 1000.0
    between = (d > 1.95 + 5 * tof_sigma(2.0)) & (d < 3.5 - 5 * tof_sigma(3.5))
    edge = np.zeros_like(between)
    fg = z < 2.5
    for axis in (0, 1):
        for s in (-1, 1):
            edge |= np.roll(fg, s, axis) != fg
    assert between[edge].sum() > 0.5 * edge.sum() * 0.5  # about half the edge pixels fly
    assert not between[~edge].any()
    # Noise in the image centre (rays along z) against sigma(r).
    centre = d[60:84, 76:100]
    assert centre.std() == pytest.approx(tof_sigma(1.95), rel=0.25)


def test_sensor_arguments_refused():
    with pytest.raises(InputError, match="expected kinect, tof, kinect-v2, realsense or realsense-d455"):
        make_sensor("lidar")
    with pytest.raises(InputError, match="4:3"):
        make_sensor("kinect", (320, 200))
    assert make_sensor("tof").width == 176 and make_sensor("tof").height == 144


def test_incidence_angle_of_a_tilted_plane_and_grazing_dropout():
    w, h = 320, 240
    k = kinect_v1_intrinsics(w, h)
    n = np.array([0.0, -np.sin(np.deg2rad(80)), -np.cos(np.deg2rad(80))])  # a floor, 80 deg to the axis
    kinds = np.array([PLANE], dtype=np.int64)
    params = np.zeros((1, N_PARAMS))
    params[0, 0:4] = [*n, float(n @ [0.0, 0.2, 3.0])]
    z, _ = render_depth(kinds, params, k, w, h)
    z = np.where(np.isfinite(z), z, 1e3)
    side = np.zeros(z.shape, np.int8)
    _kernels.edge_sides(z, 0.05, 0.02, side)
    cos = np.empty_like(z)
    _kernels.incidence_cos(z, side, k.fx, k.fy, k.cx, k.cy, cos)
    v, u = np.mgrid[0:h, 0:w]
    rays = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones_like(z)], axis=-1)
    expected = np.abs(rays @ n) / np.linalg.norm(rays, axis=-1)
    seen = (z < 8.0) & (side == 0)
    seen[[0, -1], :] = seen[:, [0, -1]] = False
    assert seen.sum() > 10000
    assert cos[seen] == pytest.approx(expected[seen], abs=1e-6)
    # Grazing floor pixels drop out far more often than steep ones.
    d = kinect_measure(np.where(z < 1e3, z, np.inf), np.zeros(z.shape, bool), make_sensor("kinect", (w, h)),
                       np.random.default_rng(0))  # fmt: skip
    grazing = seen & (expected < 0.15)
    steep = seen & (expected > 0.3)
    assert grazing.sum() > 300 and steep.sum() > 1000
    assert (d[grazing] == 0).mean() > 0.3 and (d[steep] == 0).mean() < 0.05


def test_kinect_v2_time_of_flight_noise_range_and_edges():
    sensor = make_sensor("kinect-v2")
    assert (sensor.width, sensor.height) == (512, 424) and not sensor.has_shadow
    k = sensor.intrinsics
    assert k.fx == pytest.approx(365.5) and 2 * np.degrees(np.arctan(256 / k.fx)) == pytest.approx(70.6, abs=1.0)
    assert make_sensor("kinect-v2", (256, 212)).intrinsics.fx == pytest.approx(365.5 / 2)
    kinds, params = _box_before_wall(sensor.width, sensor.height, k, box_z=1.0, wall_z=5.0)
    z, _ = render_depth(kinds, params, k, sensor.width, sensor.height)
    d = tof_measure(z, sensor, np.random.default_rng(3)) / 1000.0
    fg = z < 2.5
    edge = np.zeros_like(fg)
    for axis in (0, 1):
        for s in (-1, 1):
            edge |= np.roll(fg, s, axis) != fg
    assert (d[~fg & ~edge] == 0).all()  # the wall at 5 m is beyond the 4.5 m range
    inner = fg & ~edge
    assert (d[inner] > 0).all()
    assert (d[edge & fg] == 0).mean() > 0.1  # the driver's filter drops edge pixels
    assert (d[edge & fg] > 1.05).any()  # and some of the rest fly
    centre = d[200:224, 240:272]
    assert centre.std() == pytest.approx(tof_sigma(1.0, sensor.tof_sigma), rel=0.3)
    assert tof_sigma(1.0, sensor.tof_sigma) < tof_sigma(1.0)  # quieter than the SR4000 model
