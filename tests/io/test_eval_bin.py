import numpy as np
import pytest

from rangetrack.camera import points_cam_from_depth
from rangetrack.errors import InputError
from rangetrack.io import collect, open_sequence
from rangetrack.io.eval_bin import OPENNI_JOINT_IDS, RECORD_DTYPE, RECORD_SIZE, EvalSequence, write_eval_bin
from rangetrack.joints import JOINT_INDEX, JOINT_NAMES
from tests.io._scene import scene_sequence

ID_OF = {name: i for i, name in OPENNI_JOINT_IDS.items()}

# data axes from our camera axes: rows are the data channels as signed camera axes
CONVENTIONS = {
    # the public reader's finding: negate all three and swap x and y
    "negated-swapped": np.array([[0, -1, 0], [-1, 0, 0], [0, 0, -1]]),
    "depth-first": np.array([[0, 0, 1], [1, 0, 0], [0, -1, 0]]),
    "identity": np.eye(3),
}


def test_record_size_is_the_published_one():
    assert 4 + 4 + 240 * 320 * 3 * 4 + 4 + 32 * (256 + 12) + 4 + 32 * 16 == 930_704
    assert RECORD_SIZE == RECORD_DTYPE.itemsize == 930_704


def _write(path, seq, data_from_cam, invalid_nan=False, joints_mm=False, markers=True):
    pts = np.stack([points_cam_from_depth(d / 1000.0, seq.intrinsics) for d in seq.depth_mm])
    pts[seq.depth_mm == 0] = np.nan if invalid_nan else 0.0
    data = pts @ data_from_cam.T
    unit = 1000.0 if joints_mm else 1.0
    joints_rec, markers_rec = [], []
    for j in seq.joints:
        jd = j @ data_from_cam.T * unit
        joints_rec.append([(ID_OF[n], jd[JOINT_INDEX[n]]) for n in JOINT_NAMES] + [(99, np.ones(3))])
        markers_rec.append([("Subj:LSHO", jd[JOINT_INDEX["left_shoulder"]]), ("Subj:LFHD", jd[0] + 0.05 * unit),
                            ("Subj:RFHD", jd[0] - 0.05 * unit), ("Subj:XYZ", np.zeros(3))])
    write_eval_bin(path, data, markers=markers_rec if markers else None, joints=joints_rec, magic=0x4556,
                   frame_numbers=100 + 2 * np.arange(len(data)))  # a dropped frame between records


@pytest.mark.parametrize("convention", sorted(CONVENTIONS))
def test_axes_depth_intrinsics_and_joints_recovered(tmp_path, convention):
    seq = scene_sequence(t=3, h=240, w=320)
    path = tmp_path / "seq_a.bin"
    _write(path, seq, CONVENTIONS[convention], invalid_nan=convention == "identity")
    back = open_sequence(path)
    assert isinstance(back, EvalSequence) and len(back) == 3
    np.testing.assert_array_equal(back.fit.cam_from_data, np.asarray(CONVENTIONS[convention]).T)
    np.testing.assert_allclose(back.intrinsics, seq.intrinsics, atol=1e-3)
    assert back.fit_residual_px < 1e-3
    assert not back.has_mask and back.has_joints and back.joints_from == "joints"
    got = collect(back)
    assert np.abs(got.depth_mm.astype(int) - seq.depth_mm).max() <= 1
    np.testing.assert_allclose(got.joints, seq.joints, atol=1e-5)
    np.testing.assert_allclose(got.timestamps_s, 2 * np.arange(3) / 30.0)
    assert back.reader_info["fit_residual_px"] == back.fit_residual_px


def test_markers_by_name_and_millimetre_joints(tmp_path):
    seq = scene_sequence(t=2, h=240, w=320)
    path = tmp_path / "seq_m.bin"
    _write(path, seq, CONVENTIONS["negated-swapped"], joints_mm=True)
    back = EvalSequence(path, joints_from="markers")
    assert back.joint_scale == 0.001
    j = collect(back).joints
    np.testing.assert_allclose(j[:, JOINT_INDEX["left_shoulder"]], seq.joints[:, JOINT_INDEX["left_shoulder"]], atol=1e-5)
    # two head markers averaged; unmapped joints NaN
    np.testing.assert_allclose(j[:, JOINT_INDEX["head"]], seq.joints[:, JOINT_INDEX["head"]], atol=1e-5)
    assert np.isnan(j[:, JOINT_INDEX["right_knee"]]).all()


def test_truncated_file_refused(tmp_path):
    seq = scene_sequence(t=2, h=240, w=320)
    path = tmp_path / "seq_t.bin"
    _write(path, seq, np.eye(3))
    with open(path, "r+b") as fh:
        fh.truncate(RECORD_SIZE * 2 - 100)
    with pytest.raises(InputError, match=r"^seq_t\.bin: size 1861308 bytes is not a multiple of the 930704-byte EVAL frame record"):
        open_sequence(path)


def test_wrong_magic_refused(tmp_path):
    seq = scene_sequence(t=2, h=240, w=320)
    path = tmp_path / "seq_w.bin"
    _write(path, seq, np.eye(3))
    with open(path, "r+b") as fh:
        fh.seek(RECORD_SIZE)
        fh.write(np.int32(7).tobytes())
    with pytest.raises(InputError, match=r"record 1 has magic 7, expected 17750 like record 0"):
        open_sequence(path)


def test_misaligned_counts_refused(tmp_path):
    seq = scene_sequence(t=1, h=240, w=320)
    path = tmp_path / "seq_c.bin"
    _write(path, seq, np.eye(3))
    rec = np.fromfile(path, dtype=RECORD_DTYPE)
    rec["n_markers"] = 40
    rec.tofile(path)
    with pytest.raises(InputError, match=r"record 0 has n_markers = 40, expected 0\.\.32"):
        open_sequence(path)


def test_empty_point_image_refused(tmp_path):
    path = tmp_path / "seq_e.bin"
    write_eval_bin(path, np.zeros((1, 240, 320, 3), np.float32))
    with pytest.raises(InputError, match=r"has 0 valid points in its first frames"):
        open_sequence(path)


def test_rendered_kinect_sequence_through_the_public_convention(tmp_path):
    from tests.io._scene import rendered_sequence

    seq = rendered_sequence()  # sensor noise, quantisation and holes like a Kinect
    path = tmp_path / "seq_r.bin"
    _write(path, seq, CONVENTIONS["negated-swapped"], markers=False)
    back = open_sequence(path)
    np.testing.assert_allclose(back.intrinsics, seq.intrinsics, atol=1e-3)
    assert back.fit_residual_px < 1e-3
    got = collect(back)
    assert np.abs(got.depth_mm.astype(int) - seq.depth_mm).max() <= 1
    np.testing.assert_allclose(got.joints, seq.joints, atol=1e-5)


def test_lateral_axis_of_one_sign_is_not_taken_for_depth(tmp_path):
    # principal point far left of the image: every x is positive, like depth
    seq = scene_sequence(t=2, h=240, w=320)
    seq.intrinsics = seq.intrinsics._replace(cx=-400.0)
    path = tmp_path / "seq_o.bin"
    _write(path, seq, CONVENTIONS["depth-first"], markers=False)
    back = open_sequence(path)
    np.testing.assert_array_equal(back.fit.cam_from_data, CONVENTIONS["depth-first"].T)
    assert back.intrinsics.cx == pytest.approx(-400.0, abs=1e-3) and back.fit_residual_px < 1e-3
