import numpy as np
import pytest

from rangetrack.errors import InputError
from rangetrack.io import load_sequence_npz, save_sequence_npz
from rangetrack.joints import JOINT_NAMES

from ..conftest import tiny_sequence


def _arrays(seq):
    return {
        "depth": seq.depth_mm,
        "intrinsics": np.asarray(seq.intrinsics, dtype=np.float64),
        "mask": seq.mask.astype(np.uint8),
        "joints": seq.joints,
        "joint_names": np.array(JOINT_NAMES),
        "fps": np.float64(30.0),
    }


def test_round_trip(tmp_path, tiny):
    path = tmp_path / "seq.npz"
    save_sequence_npz(tiny, path)
    back = load_sequence_npz(path)
    np.testing.assert_array_equal(back.depth_mm, tiny.depth_mm)
    np.testing.assert_array_equal(back.mask, tiny.mask)
    np.testing.assert_array_equal(back.joints, tiny.joints)  # NaN compares equal here
    assert back.intrinsics == tiny.intrinsics
    assert back.fps == 30.0
    assert back.name == "seq"
    assert len(back) == 3 and back.height == 24 and back.width == 32
    frames = list(back)
    assert frames[1].index == 1 and frames[1].depth_mm.shape == (24, 32)
    assert not list(tmp_path.glob(".*part*")), "temporary file left behind"


def test_file_written_keys_match_format(tmp_path, tiny):
    path = tmp_path / "seq.npz"
    save_sequence_npz(tiny, path)
    with np.load(path, allow_pickle=False) as data:
        assert data["depth"].dtype == np.uint16
        assert data["intrinsics"].dtype == np.float64 and data["intrinsics"].shape == (4,)
        assert data["mask"].dtype == np.uint8
        assert data["joints"].dtype == np.float64
        assert list(data["joint_names"]) == list(JOINT_NAMES)
        assert data["fps"].shape == ()


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda a: a.update(depth=a["depth"].astype(np.float32)), r"seq\.npz: depth has dtype float32, expected uint16"),
        (lambda a: a.update(depth=a["depth"][0]), r"seq\.npz: depth has shape \(24, 32\), expected \(T, H, W\)"),
        (lambda a: a.pop("depth"), r"seq\.npz: missing required key 'depth'"),
        (lambda a: a.pop("intrinsics"), r"seq\.npz: missing required key 'intrinsics'"),
        (lambda a: a.update(mask=a["mask"][:, :-1]), r"seq\.npz: mask has shape \(3, 23, 32\), expected \(3, 24, 32\) like depth"),
        (lambda a: a.update(mask=a["mask"].astype(np.float32)), r"mask has dtype float32, expected uint8 or bool"),
        (lambda a: a.update(joints=a["joints"][:, :14]), r"joints has shape \(3, 14, 3\), expected \(3, 15, 3\)"),
        (lambda a: a.update(joint_names=np.array(JOINT_NAMES[:14])), r"joint_names has 14 names, expected the 15 canonical"),
        (lambda a: a.update(joint_names=np.array(["Head", *JOINT_NAMES[1:]])), r"joint_names\[0\] is 'Head', expected 'head'"),
        (lambda a: a.pop("joint_names"), r"missing key 'joint_names', required with 'joints'"),
        (lambda a: a.update(intrinsics=np.array([0.0, 30.0, 1.0, 1.0])), r"intrinsics has fx=0, fy=30, expected positive focal lengths"),
        (lambda a: a.update(intrinsics=np.array([-5.0, 30.0, 1.0, 1.0])), r"expected positive focal lengths"),
        (lambda a: a.update(intrinsics=np.array([30.0, 30.0, 1.0])), r"intrinsics has shape \(3,\), expected \(4,\)"),
        (lambda a: a.update(intrinsics=np.array([np.nan, 30.0, 1.0, 1.0])), r"intrinsics holds NaN or infinite"),
        (lambda a: a.update(joints=np.full((3, 15, 3), np.inf)), r"joints holds infinite values"),
        (lambda a: a.update(fps=np.float64(-1)), r"fps is -1, expected a positive frame rate"),
        (lambda a: a.update(depth=np.zeros((0, 24, 32), np.uint16)), r"depth has shape \(0, 24, 32\), expected at least one frame"),
    ],
)
def test_validation_errors(tmp_path, tiny, change, message):
    arrays = _arrays(tiny)
    change(arrays)
    path = tmp_path / "seq.npz"
    np.savez(path, **arrays)
    with pytest.raises(InputError, match=message):
        load_sequence_npz(path)


def test_missing_and_truncated_files(tmp_path, tiny):
    with pytest.raises(InputError, match=r"nope\.npz: file not found"):
        load_sequence_npz(tmp_path / "nope.npz")
    path = tmp_path / "seq.npz"
    save_sequence_npz(tiny, path)
    data = path.read_bytes()
    cut = tmp_path / "cut.npz"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match=r"cut\.npz: .*(truncated|corrupt)"):
        load_sequence_npz(cut)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip at all")
    with pytest.raises(InputError, match=r"junk\.npz: "):
        load_sequence_npz(junk)


def test_pickled_object_array_is_refused(tmp_path, tiny):
    arrays = _arrays(tiny)
    arrays["evil"] = np.array([{"a": 1}], dtype=object)
    path = tmp_path / "evil.npz"
    np.savez(path, **arrays)
    with pytest.raises(InputError, match=r"evil\.npz: evil holds pickled Python objects, refused"):
        load_sequence_npz(path)


def test_interrupted_write_leaves_nothing(tmp_path, monkeypatch):
    seq = tiny_sequence()
    path = tmp_path / "seq.npz"

    def boom(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(np.lib.format, "write_array", boom)
    with pytest.raises(KeyboardInterrupt):
        save_sequence_npz(seq, path)
    assert list(tmp_path.iterdir()) == []


def test_written_file_has_the_usual_permissions(tmp_path, tiny):
    import os

    path = tmp_path / "seq.npz"
    save_sequence_npz(tiny, path)
    umask = os.umask(0)
    os.umask(umask)
    assert (path.stat().st_mode & 0o777) == (0o666 & ~umask)
