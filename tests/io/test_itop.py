import h5py
import numpy as np
import pytest

from rangetrack.camera import project
from rangetrack.errors import InputError
from rangetrack.io import collect, open_sequence
from rangetrack.io.itop import INTRINSICS, ITOP_JOINTS, ItopSequence, write_itop
from rangetrack.joints import JOINT_INDEX
from tests.io._scene import rigid_joints, scene_sequence


def _itop_scene(t=3):
    seq = scene_sequence(t=t, h=240, w=320)
    return seq.depth_mm / 1000.0, seq.joints, seq.mask


def test_published_pixel_relation_is_our_pinhole():
    # ITOP: x = (u - 160) z 0.0035, y = (120 - v) z 0.0035 (y up); ours is y down
    u, v, z = 250.0, 40.0, 2.5
    itop_xyz = np.array([(u - 160) * z * 0.0035, (120 - v) * z * 0.0035, z])
    ours = itop_xyz * [1, -1, 1]
    np.testing.assert_allclose(project(ours, INTRINSICS), [u, v])


def test_round_trip_depth_mask_joints(tmp_path):
    depth_m, joints, mask = _itop_scene()
    seg = np.where(mask, 3, -1)
    path = tmp_path / "ITOP_side_test_depth_map.h5"
    valid = np.array([1, 0, 1])
    write_itop(path, depth_m, joints, is_valid=valid, segmentation=seg)
    seq = open_sequence(path)
    assert isinstance(seq, ItopSequence) and seq.name == "ITOP_side_test"
    assert (len(seq), seq.height, seq.width) == (3, 240, 320)
    assert seq.intrinsics == INTRINSICS and seq.has_mask and seq.has_joints
    got = collect(seq)
    assert np.abs(got.depth_mm.astype(int) - np.rint(depth_m * 1000)).max() <= 1
    np.testing.assert_array_equal(got.mask, mask)
    np.testing.assert_allclose(got.joints[[0, 2]], joints[[0, 2]], atol=1e-6)
    assert np.isnan(got.joints[1]).all()  # is_valid 0


def test_itop_joint_order_maps_to_canonical(tmp_path):
    j = rigid_joints(1)
    path = tmp_path / "ITOP_top_train_depth_map.h5"
    write_itop(path, np.full((1, 240, 320), 2.0), j)
    with h5py.File(tmp_path / "ITOP_top_train_labels.h5", "r") as f:
        raw = f["real_world_coordinates"][0]
    # the file holds ITOP's order with y up; e.g. its index 2 is the right shoulder
    assert ITOP_JOINTS[2] == "right_shoulder" and ITOP_JOINTS[8] == "torso"
    np.testing.assert_allclose(raw[2], j[0, JOINT_INDEX["right_shoulder"]] * [1, -1, 1], atol=1e-6)
    got = next(iter(open_sequence(path))).joints_gt
    np.testing.assert_allclose(got, j[0], atol=1e-6)


def test_depth_only_file_and_nonfinite_pixels(tmp_path):
    depth_m, _, _ = _itop_scene(2)
    depth_m[0, 5, 7] = np.nan
    depth_m[1, :3, :3] = np.inf
    path = tmp_path / "ITOP_x_depth_map.h5"
    write_itop(path, depth_m)
    seq = open_sequence(path)
    assert not seq.has_joints and not seq.has_mask
    frames = list(seq)
    assert frames[0].depth_mm[5, 7] == 0 and (frames[1].depth_mm[:3, :3] == 0).all()
    assert seq.nonfinite_pixels == 10


def test_missing_data_refused(tmp_path):
    path = tmp_path / "ITOP_bad_depth_map.h5"
    with h5py.File(path, "w") as f:
        f.create_dataset("depth", data=np.zeros((1, 4, 4)))
    with pytest.raises(InputError, match=r"^ITOP_bad_depth_map\.h5: missing dataset 'data'"):
        open_sequence(path)


def test_bad_labels_and_depth_refused(tmp_path):
    path = tmp_path / "ITOP_b_depth_map.h5"
    write_itop(path, np.full((2, 240, 320), 2.0), rigid_joints(2))
    with h5py.File(tmp_path / "ITOP_b_labels.h5", "a") as f:
        del f["is_valid"]
    with pytest.raises(InputError, match=r"ITOP_b_labels\.h5: missing dataset 'is_valid'"):
        open_sequence(path)
    path2 = tmp_path / "ITOP_mm_depth_map.h5"
    write_itop(path2, np.full((1, 240, 320), 2500.0))  # millimetres by mistake
    with pytest.raises(InputError, match=r"data\[0\] holds depth 2500 m, expected at most 65\.535 m"):
        list(open_sequence(path2))
    (tmp_path / "junk.h5").write_bytes(b"not hdf5")
    with pytest.raises(InputError, match=r"junk\.h5: is not a readable HDF5 file"):
        open_sequence(tmp_path / "junk.h5")


def test_rendered_sequence_round_trip(tmp_path):
    from tests.io._scene import rendered_sequence

    seq = rendered_sequence()
    # ITOP's camera is fixed: render-independent check of depth, mask and joints only
    path = tmp_path / "ITOP_r_depth_map.h5"
    write_itop(path, seq.depth_mm / 1000.0, seq.joints, segmentation=np.where(seq.mask, 0, -1))
    got = collect(open_sequence(path))
    assert np.abs(got.depth_mm.astype(int) - seq.depth_mm).max() <= 1
    np.testing.assert_array_equal(got.mask, seq.mask)
    np.testing.assert_allclose(got.joints, seq.joints, atol=1e-6)


def test_other_sizes_scale_the_intrinsics_or_are_refused(tmp_path):
    import pytest

    from rangetrack.errors import InputError

    depth = np.full((2, 60, 80), 2.0)
    path = tmp_path / "ITOP_small_depth_map.h5"
    write_itop(path, depth)
    seq = open_sequence(path)
    assert seq.intrinsics == INTRINSICS.scaled(0.25)
    # a quarter-size image: pixel centres scaled, so the principal point is not simply 160 / 4
    assert np.isclose(seq.intrinsics.cx, (160.0 + 0.5) / 4 - 0.5)
    path = tmp_path / "ITOP_odd_depth_map.h5"
    write_itop(path, np.full((2, 60, 100), 2.0))
    with pytest.raises(InputError, match="100x60 frames, expected 320x240"):
        open_sequence(path)
