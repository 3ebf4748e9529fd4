import numpy as np

from rangetrack.joints import JOINT_NAMES
from rangetrack.viz.colors import EST_COLOUR, GT_COLOUR
from rangetrack.viz.overlay import project_joints
from rangetrack.viz.panel import mean_joint_error_m, render_panel, upscale_factor


def _colour_at(img, uv):
    u, v = np.round(uv).astype(int)
    return img[v, u].astype(int)


def test_panel_shape_and_gt_skeleton_where_joints_project(stick):
    frame = stick.frame(2)
    panel = render_panel(frame, stick.intrinsics)
    s = upscale_factor(stick.height)
    assert s == 4
    assert panel.dtype == np.uint8 and panel.shape[0] == stick.height * s
    assert panel.shape[1] > stick.width * s  # the side view beside it
    uv, ok = project_joints(frame.joints_gt, stick.intrinsics.scaled(s))
    assert ok.all()
    for j, name in enumerate(JOINT_NAMES):
        if not name.startswith("left_"):  # left joints carry a white centre
            np.testing.assert_allclose(_colour_at(panel, uv[j]), GT_COLOUR, atol=12, err_msg=name)


def test_estimate_drawn_over_gt_and_error_reported(stick):
    frame = stick.frame(1)
    est = frame.joints_gt + np.array([0.15, 0.0, 0.0])
    panel = render_panel(frame, stick.intrinsics, est)
    uv, _ = project_joints(est, stick.intrinsics.scaled(4))
    np.testing.assert_allclose(_colour_at(panel, uv[0]), EST_COLOUR, atol=12)
    assert abs(mean_joint_error_m(est, frame.joints_gt) - 0.15) < 1e-12
    # The text box (top left) is drawn: its area is darkened and carries orange text.
    box = panel[:80, :300].reshape(-1, 3).astype(int)
    assert np.any(np.all(np.abs(box - EST_COLOUR) < 40, axis=1))


def test_mean_error_ignores_unknown_joints():
    gt = np.zeros((15, 3))
    gt[3] = np.nan
    est = np.zeros((15, 3))
    est[:, 0] = 0.1
    assert abs(mean_joint_error_m(est, gt) - 0.1) < 1e-12
    assert np.isnan(mean_joint_error_m(est, np.full((15, 3), np.nan)))


def test_panel_without_mask_or_joints(stick):
    from rangetrack.io import Frame

    f = stick.frame(0)
    bare = Frame(index=0, depth_mm=f.depth_mm, mask=None, joints_gt=None, timestamp_s=0.0)
    panel = render_panel(bare, stick.intrinsics, min_height=240)
    assert panel.shape[0] == 240


def test_panel_of_a_frame_without_person_or_measurement(stick):
    """A lost frame (empty mask) and a frame with no measurement at all still render."""
    from rangetrack.io import Frame

    f = stick.frame(0)
    empty = Frame(index=0, depth_mm=f.depth_mm, mask=np.zeros_like(f.mask), joints_gt=f.joints_gt, timestamp_s=0.0)
    blank = Frame(index=1, depth_mm=np.zeros_like(f.depth_mm), mask=np.zeros_like(f.mask), joints_gt=None, timestamp_s=0.0)
    for frame in (empty, blank):
        panel = render_panel(frame, stick.intrinsics, np.full((15, 3), np.nan), lost=True)
        assert panel.shape[0] == stick.height * 4
    # No measurement: the depth image is black except for the text box.
    assert not render_panel(blank, stick.intrinsics)[200:, : stick.width * 4].any()
