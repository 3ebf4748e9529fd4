import numpy as np
import pytest

from rangetrack.errors import InputError
from rangetrack.io import Track, load_track_npz, save_track_npz, write_track
from rangetrack.io.track import track_arrays


def _track(t=4, seed=0):
    rng = np.random.default_rng(seed)
    objective = rng.normal(size=t)
    objective[2] = np.nan
    return Track(
        joints=rng.normal(size=(t, 15, 3)),
        scale=np.full(t, 1.02),
        proposal=np.array([0, 1, 0, 7][:t], dtype=np.int16),
        objective=objective,
        model_joints=rng.normal(size=(t, 17, 3)),
    )


def test_round_trip(tmp_path):
    tr = _track()
    path = tmp_path / "track.npz"
    write_track(tr, path)
    back = load_track_npz(path)
    np.testing.assert_array_equal(back.joints, tr.joints)
    np.testing.assert_array_equal(back.proposal, tr.proposal)
    np.testing.assert_array_equal(back.model_joints, tr.model_joints)
    assert list(back.lost) == [False, False, True, False]
    with np.load(path, allow_pickle=False) as data:
        assert int(data["format_version"]) == 1
        assert data["proposal"].dtype == np.int16


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda a: a.pop("scale"), r"track\.npz: missing required key 'scale'"),
        (lambda a: a.update(format_version=np.int64(2)), r"format_version is .*, expected 1"),
        (lambda a: a.update(scale=a["scale"][:2]), r"scale has shape \(2,\), expected \(4,\)"),
        (lambda a: a.update(joints=a["joints"].astype(np.int32)), r"joints has dtype int32, expected float64"),
    ],
)
def test_validation(tmp_path, change, message):
    arrays = track_arrays(_track())
    change(arrays)
    path = tmp_path / "track.npz"
    np.savez(path, **arrays)
    with pytest.raises(InputError, match=message):
        load_track_npz(path)


def test_unknown_extension(tmp_path):
    with pytest.raises(InputError, match=r"out\.xyz: unknown track format '\.xyz'"):
        write_track(_track(), tmp_path / "out.xyz")
