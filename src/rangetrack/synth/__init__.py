"""Synthetic depth sequences with ground truth: motion, body surface, renderer, sensor models.

>>> from rangetrack.synth import make_sequence, list_motions
>>> seq = make_sequence("wave", frames=120, seed=0, sensor="kinect", resolution=(320, 240))

See :mod:`.skeleton` for the joint convention, :mod:`.motions` for the motions, :mod:`.body`
for the surface, :mod:`.render` for scene and camera, :mod:`.sensors` for the sensor models.
"""

from .generate import make_sequence
from .motions import list_motions

__all__ = ["list_motions", "make_sequence"]
