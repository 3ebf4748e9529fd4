"""Shared fixtures: small sequences made on the spot, the shared data folder."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rangetrack.camera import Intrinsics
from rangetrack.io import ArraySequence

SHARED = Path(__file__).resolve().parents[2] / "shared"
if not SHARED.exists():  # CI clones beside a copy of shared/
    SHARED = Path(__file__).resolve().parents[1].parent / "shared"


@pytest.fixture
def shared_dir() -> Path:
    """The shared data folder beside the project (``../shared``)."""
    if not SHARED.exists():
        pytest.skip("../shared not present")
    return SHARED


def tiny_sequence(t: int = 3, h: int = 24, w: int = 32, seed: int = 0) -> ArraySequence:
    """A small random sequence with mask and joints, for format tests."""
    rng = np.random.default_rng(seed)
    depth = rng.integers(500, 4000, size=(t, h, w)).astype(np.uint16)
    mask = rng.random((t, h, w)) > 0.5
    joints = rng.normal(size=(t, 15, 3))
    joints[0, 3] = np.nan
    return ArraySequence(
        depth_mm=depth,
        intrinsics=Intrinsics(30.0, 30.0, w / 2 - 0.5, h / 2 - 0.5),
        mask=mask,
        joints=joints,
        fps=30.0,
        timestamps_s=np.arange(t) / 30.0,
        name="tiny",
    )


@pytest.fixture
def tiny() -> ArraySequence:
    return tiny_sequence()
