"""The tracker: ray-constrained articulated ICP on the capsule body (sections 3-4 of the paper)."""

from .config import TrackerConfig
from .tracker import N_PROPOSALS, STAGES, Pose, Tracker, track_sequence, warm_up

__all__ = ["N_PROPOSALS", "STAGES", "Pose", "Tracker", "TrackerConfig", "track_sequence", "warm_up"]
