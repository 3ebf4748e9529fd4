"""A file from a stranger never runs code: data-only readers, pickles refused.

The catalogue (test_bad_input.py) feeds an .npz holding a pickled object array to every
command as the sequence (``npz-pickled-object``) and to ``view --track`` as the track
(``track-pickled-object``); here the remaining .npz input (``segment --background``) and a
check of the source itself.
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np

import rangetrack
from rangetrack.io import save_sequence_npz

from ._inputs import run_cli, snapshot

SRC = Path(rangetrack.__file__).parent


def _calls(name: str):
    """(file, call node) for every call of ``<something>.<name>(...)`` or ``name(...)`` in src/."""
    for path in SRC.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call):
                f = node.func
                called = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)
                if called == name:
                    yield path, node


def test_every_np_load_refuses_pickles():
    loads = [(p, n) for p, n in _calls("load") if isinstance(n.func, ast.Attribute)
             and getattr(n.func.value, "id", None) == "np"]
    assert loads, "no np.load found: the check would pass vacuously"
    for path, node in loads:
        kw = {k.arg: k.value for k in node.keywords}
        assert "allow_pickle" in kw and isinstance(kw["allow_pickle"], ast.Constant) \
            and kw["allow_pickle"].value is False, f"{path.name}:{node.lineno} np.load without allow_pickle=False"


def test_no_unpickling_or_code_loading_in_readers():
    for name in ("loads", "load", "eval", "exec"):
        for path, node in _calls(name):
            owner = getattr(getattr(node.func, "value", None), "id", None)
            assert owner not in ("pickle", "marshal", "dill", "yaml"), f"{path.name}:{node.lineno} {owner}.{name}"
            assert not (owner is None and name in ("eval", "exec")), f"{path.name}:{node.lineno} {name}()"


def test_h5py_files_opened_for_reading_only():
    opened = [(p, n) for p, n in _calls("File") if getattr(n.func.value, "id", None) == "h5py"]
    readers = [(p, n) for p, n in opened if not (n.args[1:] and isinstance(n.args[1], ast.Constant)
                                                    and n.args[1].value == "w")]
    assert readers
    for path, node in readers:
        assert len(node.args) > 1 and node.args[1].value == "r", f"{path.name}:{node.lineno} h5py.File not 'r'"


def test_segment_refuses_a_pickled_background(tmp_path, good):
    seq, bg, out = tmp_path / "seq.npz", tmp_path / "bg.npz", tmp_path / "out"
    out.mkdir()
    save_sequence_npz(good, seq)
    with open(bg, "wb") as fh:
        np.savez(fh, depth=np.array([print], dtype=object), intrinsics=np.ones(4))
    status, stdout, stderr = run_cli(["segment", seq, "--background", bg, "-o", out / "s.npz", "--no-progress"])
    assert status == 2 and stdout == ""
    assert stderr.strip() == "rangetrack: error: bg.npz: depth holds pickled Python objects, refused (data arrays only)"
    assert snapshot(out) == []
