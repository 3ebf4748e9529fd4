"""A short long run: 1,500 frames tracked frame by frame (750 segmenting), memory does not grow.

The full run (30,000 frames, fps drift too) is benchmarks/bench_longrun.py; speed is not
asserted here.
"""

from __future__ import annotations

import pytest

from rangetrack.synth import make_sequence
from rangetrack.tracker import TrackerConfig

from .longrun import LoopedSequence, track_long

#: Python allocations (numpy arrays included) may gain at most this from the end of the first
#: block of 250 frames to the end: a leak of 200 (400 segmenting) bytes a frame fails it. Measured when
#: written: +2 KB with masks, +1.4 KB segmenting (caches of numba and NumPy settling).
MAX_GROWTH_BYTES = 200_000


@pytest.fixture(scope="module")
def wave():
    return make_sequence("wave", frames=60, seed=0, resolution=(80, 60), body="primitives")


# segmenting every frame is three times slower: half the frames
@pytest.mark.parametrize("segment, frames", [(False, 1500), (True, 750)], ids=["masks", "segmented"])
def test_memory_does_not_grow_over_a_long_run(wave, segment, frames):
    run = track_long(LoopedSequence(wave, frames), TrackerConfig(), every=250, trace=True, segment=segment)
    assert run.frames == list(range(250, frames + 1, 250))
    assert run.growth("traced_bytes") < MAX_GROWTH_BYTES, [b - run.traced_bytes[0] for b in run.traced_bytes]
    assert run.nonfinite == 0
    # the loop restarts the motion every 2 s (a jump back): the track must follow every time
    assert min(run.block_accuracy) > 0.85, run.block_accuracy
