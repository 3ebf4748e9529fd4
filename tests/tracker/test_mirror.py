"""The facing estimate in the tracker: its calibrated log-odds, the mirror proposal's cue."""

import numpy as np

from rangetrack.body import default_body_model
from rangetrack.body.model import turn_round
from rangetrack.detector.facing import CLASS_NAMES, facing_class, pool_facing
from rangetrack.joints import JOINT_INDEX as J
from rangetrack.tracker import TrackerConfig
from rangetrack.tracker.proposals import (MIRROR_PROPOSAL, ProposalContext, ProposalState, _mirror, facing_logit,
                                          facing_term)


def _pose() -> np.ndarray:
    """The reference body, 3 m in front of the camera, facing it (its left on the image's right)."""
    body = default_body_model()
    x = body.ref_joints.copy()
    x[:, 2] += 3.0
    return x


def _estimate(x: np.ndarray, agree: float):
    """A facing estimate giving ``x``'s facing class ``agree`` and the turned-round one the rest."""
    p = np.zeros((1, len(CLASS_NAMES)), np.float32)
    c = facing_class(x[:15])
    p[0, c] = agree
    p[0, facing_class(turn_round(x)[:15])] = 1.0 - agree
    return pool_facing(p, np.ones(1), x[J["torso"]])


def test_the_logit_is_calibrated_and_antisymmetric():
    x = _pose()
    assert facing_class(x[:15]) >= 0
    f = _estimate(x, 0.6)
    k = facing_logit(f, 9.0, x)
    assert abs(k - 9.0 * np.log(0.6 / 0.4)) < 1e-5  # (float32 probabilities)
    assert abs(facing_logit(f, 9.0, turn_round(x)) + k) < 1e-9
    assert abs(facing_term(f, 1.0, 9.0, x) - facing_term(f, 1.0, 9.0, turn_round(x)) - k) < 1e-9
    assert facing_logit(None, 9.0, x) == 0.0
    lying = x.copy()
    lying[:, [1, 2]] = lying[:, [2, 1]]
    assert facing_logit(f, 9.0, lying) == 0.0


def _ctx(config, state, facing):
    return ProposalContext(config, None, None, 1.0, 1, np.log(0.998), np.log(0.002 / 7), None, None, None, None, state,
                           facing)  # fmt: skip


def test_the_mirror_comes_after_evidence_accumulates_and_not_against_it():
    cfg = TrackerConfig().with_(facing=True, **{"proposals.mirror_cue": 4.0, "proposals.mirror_decay": 0.7})
    x = _pose()
    state = ProposalState(cfg.proposals.walk_frames)
    against = _estimate(x, 0.4)  # 9 x logit(0.6) = 3.65 a frame against the pose
    assert _mirror(_ctx(cfg, state, against), x, x) == []  # one frame is not enough
    out = _mirror(_ctx(cfg, state, against), x, x)  # 0.7 x 3.65 + 3.65 > 4
    assert len(out) == 1 and out[0].m == MIRROR_PROPOSAL
    np.testing.assert_allclose(out[0].start, turn_round(x))
    assert out[0].log_pm > np.log(0.998)  # the evidence is the mirror's
    state.after_frame(cfg, turn_round(x), MIRROR_PROPOSAL)
    assert state.mirror_cue == 0.0
    agreeing = _estimate(x, 0.7)
    for _ in range(10):
        assert _mirror(_ctx(cfg, state, agreeing), x, x) == []
    assert _mirror(_ctx(cfg, state, None), x, x) == []  # frames without an estimate leave the cue
