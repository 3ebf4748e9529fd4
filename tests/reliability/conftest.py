"""Fixtures of the reliability tests: small rendered sequences, made once per session."""

from __future__ import annotations

import pytest

from rangetrack.synth import make_sequence


@pytest.fixture(scope="session")
def good():
    """A 6-frame 80x60 rendered sequence (waving) with mask and ground truth."""
    return make_sequence("wave", frames=6, seed=0, resolution=(80, 60))


@pytest.fixture(scope="session")
def good320():
    """A 3-frame 320x240 rendered sequence: the size of an EVAL record."""
    return make_sequence("wave", frames=3, seed=0, resolution=(320, 240))
