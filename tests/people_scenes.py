"""Small multi-person scenes for the people tests (rendered once per session) and the check of ids."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from rangetrack.io import ArraySequence
from rangetrack.synth.people import POINT_INDEX, make_people_sequence, plan_people, render_people

#: 160x120: a fifth of the rendering and tracking time of 320x240, people still 60-90 pixels tall.
RESOLUTION = (160, 120)
# The scenes have primitive bodies (not synth's default mesh): the identity tests' seeds, heights
# and bounds were chosen and measured on them.


@functools.lru_cache(maxsize=8)
def people_scene(scenario: str, seed: int, frames: int = 240):
    """A two-person synthetic sequence of ``scenario`` (cached: the tests share them)."""
    return make_people_sequence(scenario, 2, frames=frames, seed=seed, resolution=RESOLUTION,
                                body="primitives")


@functools.lru_cache(maxsize=4)
def swap_scene(gap: int, seed: int = 28, frames: int = 45):
    """Two people of one height (seed 28: 1.869 and 1.852 m) and different build (girth 1.2 and
    0.94), standing side by side for ``frames`` frames, then out of view for ``gap`` frames, then
    back for ``frames`` frames in each other's places (person 0 where person 1 stood)."""
    plan = plan_people("side_by_side", 2, motions=["wave", "arms_cross"], frames=max(frames, gap), seed=seed,
                       resolution=RESOLUTION, body="primitives")  # fmt: skip
    a, b = plan.people
    xa, xb = a.points_world[0, POINT_INDEX["pelvis"], 0], b.points_world[0, POINT_INDEX["pelvis"], 0]

    def moved(dxa: float, dxb: float, t: int) -> ArraySequence:
        pa = dataclasses.replace(a, points_world=a.points_world[:t] + np.array([dxa, 0.0, 0.0]))
        pb = dataclasses.replace(b, points_world=b.points_world[:t] + np.array([dxb, 0.0, 0.0]))
        return render_people(dataclasses.replace(plan, people=(pa, pb)))

    parts = [moved(0.0, 0.0, frames), moved(100.0, 100.0, gap), moved(xb - xa, xa - xb, frames)]

    def cat(f):
        return np.concatenate([f(p) for p in parts])

    return ArraySequence(depth_mm=cat(lambda p: p.depth_mm), intrinsics=parts[0].intrinsics, mask=cat(lambda p: p.mask),
                         joints=cat(lambda p: p.joints), fps=plan.fps, name=f"swap_{gap}",
                         extras={k: cat(lambda p: p.extras[k]) for k in ("people_visible_px", "people_unoccluded_px")},
                         person_ids=parts[0].person_ids, people_joints=cat(lambda p: p.people_joints),
                         people_mask=cat(lambda p: p.people_mask))  # fmt: skip


def ids_per_person(seq, track, visible_px: int = 150, max_error_m: float = 0.3) -> list[set]:
    """For each ground-truth person, the set of the track's ids that lie on it (mean joint error
    under ``max_error_m``, not lost) in the frames where at least ``visible_px`` of its pixels are seen."""
    visible = seq.extras["people_visible_px"]
    if track.person_ids is None:
        ids, joints, objective = np.array([0]), track.joints[:, None], track.objective[:, None]
    else:
        ids, joints, objective = track.person_ids, track.people_joints, track.people_objective
    out = [set() for _ in range(seq.people_joints.shape[1])]
    for t in range(len(track)):
        for c in range(len(out)):
            gt = seq.people_joints[t, c]
            if visible[t, c] < visible_px or not np.isfinite(gt).all():
                continue
            for k, pid in enumerate(ids):
                if np.isfinite(objective[t, k]) and np.mean(np.linalg.norm(joints[t, k] - gt, axis=1)) < max_error_m:
                    out[c].add(int(pid))
    return out
