"""A long motion capture walk toward the camera stays within a depth camera's working range."""

from rangetrack.synth import make_sequence


def test_walk_kept_within_working_range():
    seq = make_sequence("cmu_131_02", frames=400, seed=5, resolution=(160, 120), body="primitives")
    torso_z = seq.joints[:, 2, 2]
    assert torso_z.max() < 6.0, "a walk starting far beyond the Kinect's range was kept"
    assert torso_z.max() - torso_z.min() <= 2.2
    # The clip ends near the camera, where the walk ends.
    assert torso_z[-1] < torso_z[0]
