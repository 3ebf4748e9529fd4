import numpy as np

from rangetrack.camera import Intrinsics
from rangetrack.viz.colors import PANEL_BG
from rangetrack.viz.sideview import _GRID, SideViewFraming, render_side_view


def _two_blobs():
    k = Intrinsics(100.0, 100.0, 39.5, 29.5)
    depth = np.zeros((60, 80), np.uint16)
    depth[20:30, 10:20] = 2000  # near blob, upper left of the image
    depth[35:45, 55:65] = 3000  # far blob, lower right
    return k, depth, depth > 0


def test_near_points_left_far_points_right():
    k, depth, mask = _two_blobs()
    framing = SideViewFraming.fit([depth], [mask], k, 240)
    side = render_side_view(depth, mask, k, framing)
    assert side.shape == (240, framing.width, 3)
    near = np.array([(14.5 - k.cx) * 2.0 / k.fx, (24.5 - k.cy) * 2.0 / k.fy, 2.0])
    far = np.array([(59.5 - k.cx) * 3.0 / k.fx, (39.5 - k.cy) * 3.0 / k.fy, 3.0])
    (cn, rn), (cf, rf) = framing.to_pixels(near), framing.to_pixels(far)
    assert cn < cf  # camera on the left, depth grows to the right
    assert rn < rf  # y down, as in the depth image
    for c, r in ((cn, rn), (cf, rf)):
        patch = side[int(r) - 2 : int(r) + 3, int(c) - 2 : int(c) + 3].reshape(-1, 3)
        assert any(tuple(p) not in (PANEL_BG, _GRID) for p in patch)
    # Nothing drawn where there is no point (between the blobs, away from the grid).
    mid_r = int(0.5 * (rn + rf))
    assert tuple(side[mid_r, int(0.5 * (cn + cf)) + 7]) == PANEL_BG


def test_rows_line_up_with_the_depth_image_at_the_subject_depth():
    k, depth, mask = _two_blobs()
    depth[mask] = 2500
    factor = 4
    framing = SideViewFraming.fit([depth], [mask], k, 60 * factor)
    v = 24
    y = (v - k.cy) * 2.5 / k.fy
    row_side = framing.to_pixels(np.array([0.0, y, 2.5]))[1]
    assert abs(row_side - ((v + 0.5) * factor - 0.5)) < 1e-6


def test_skeleton_drawn_in_side_view():
    k, depth, mask = _two_blobs()
    framing = SideViewFraming.fit([depth], [mask], k, 240)
    joints = np.full((15, 3), np.nan)
    joints[0] = (0.0, -0.2, 2.5)
    joints[1] = (0.0, 0.1, 2.5)
    side = render_side_view(depth, mask, k, framing, [(joints, (0, 255, 0))])
    c, r = framing.to_pixels(0.5 * (joints[0] + joints[1]))
    assert side[int(round(r)), int(round(c)), 1] > 200
