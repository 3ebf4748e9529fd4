"""Multi-person evaluation: tracks matched to ground-truth people, per-person accuracy, CLEAR-MOT
and identity metrics.

Definitions (docs/evaluation.md, "Several people", has them with their references):

- A ground-truth person is *present* in a frame when any of its joints is known (not NaN); a
  track is present when any of its joints is estimated. Frames where ``gt_ignore`` is set for a
  person (e.g. hidden behind someone else) count neither as a miss nor, for a track matched to
  them, as a false positive.
- *Distance* of a track to a person in a frame: the mean over the joints known in both of the
  Euclidean joint distance, metres. A pair is *matchable* when it is at most ``gate_m``.
- *Per-frame matching* (CLEAR-MOT, Bernardin & Stiefelhagen 2008): a person matched to a track
  in the previous frame keeps it while they stay matchable; the others are assigned by the
  Hungarian algorithm (minimum total distance) among matchable pairs.
- MOTA = 1 - (misses + false positives + identity switches) / ground-truth detections; MOTP the
  mean distance of the matches. An *identity switch* is a match of a person to a track other
  than the one they were last matched to.
- IDF1 (Ristani et al. 2016): one global one-to-one assignment of tracks to people maximising
  the frames where the assigned pair is matchable (IDTP); IDF1 = 2 IDTP / (2 IDTP + IDFP + IDFN).
- Per-person accuracy: the fraction of that person's known joints, over the frames they are
  present, within ``threshold_m`` of the joints of the track they are matched to in that frame
  (the paper's 10 cm measure); a frame without a match counts all its joints wrong.
- Mostly tracked / lost (Li et al. 2009): matched in at least 80 % / under 20 % of the frames.
- Re-entry: the first counted (present, not ignored) frame of a person after one or more frames
  absent (NaN), having been matched before; it keeps its id when the first track matched to them
  from there is the last one matched before.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..errors import InputError
from ..joints import N_JOINTS
from .metrics import THRESHOLD_M

#: The largest mean joint distance (metres) at which a track can stand for a person.
GATE_M = 0.5


def _check(ids, joints, what: str, t: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    ids = np.asarray(ids).reshape(-1)
    joints = np.asarray(joints, dtype=np.float64)
    if joints.ndim != 4 or joints.shape[2:] != (N_JOINTS, 3) or joints.shape[1] != ids.shape[0]:
        raise InputError(what, f"joints of shape {joints.shape} and {ids.shape[0]} ids, expected (T, {ids.shape[0]}, "
                         f"{N_JOINTS}, 3)")  # fmt: skip
    if t is not None and joints.shape[0] != t:
        raise InputError(what, f"{joints.shape[0]} frames, expected {t} like the ground truth")
    if np.unique(ids).size != ids.size:
        raise InputError(what, f"ids {ids.tolist()} repeat, expected one id per column")
    return ids, joints


def pair_distances(gt_joints: np.ndarray, pred_joints: np.ndarray) -> np.ndarray:
    """Mean joint distance of every (person, track) pair in every frame.

    Parameters
    ----------
    gt_joints : ndarray (T, P, 15, 3), metres, NaN where unknown
    pred_joints : ndarray (T, Q, 15, 3), metres, NaN where not estimated

    Returns
    -------
    ndarray (T, P, Q) float64, metres; inf where the two have no joint known in both
    """
    gt = np.asarray(gt_joints, dtype=np.float64)[:, :, None]
    pred = np.asarray(pred_joints, dtype=np.float64)[:, None]
    d = np.linalg.norm(gt - pred, axis=-1)  # (T, P, Q, 15), NaN where either is unknown
    known = np.isfinite(d)
    n = known.sum(axis=-1)
    total = np.where(known, d, 0.0).sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, total / np.maximum(n, 1), np.inf)


def match_frames(
    gt_joints: np.ndarray, pred_joints: np.ndarray, gate_m: float = GATE_M
) -> tuple[np.ndarray, np.ndarray]:
    """CLEAR-MOT per-frame matching of tracks to people.

    Parameters
    ----------
    gt_joints : ndarray (T, P, 15, 3), NaN where a person is absent or a joint unknown
    pred_joints : ndarray (T, Q, 15, 3), NaN where a track is absent
    gate_m : largest mean joint distance of a match, metres

    Returns
    -------
    match : ndarray (T, P) int64, the track column matched to each person, -1 for none
    dist : ndarray (T, P, Q) float64, :func:`pair_distances`
    """
    dist = pair_distances(gt_joints, pred_joints)
    t_count, p, q = dist.shape
    match = np.full((t_count, p), -1, dtype=np.int64)
    previous = np.full(p, -1, dtype=np.int64)
    for t in range(t_count):
        d = dist[t]
        ok = d <= gate_m
        taken = np.zeros(q, dtype=bool)
        for k in range(p):  # keep last frame's correspondences that are still valid
            j = previous[k]
            if j >= 0 and ok[k, j] and not taken[j]:
                match[t, k] = j
                taken[j] = True
        free_p = np.flatnonzero((match[t] < 0) & ok.any(axis=1))
        free_q = np.flatnonzero(~taken & ok.any(axis=0))
        if free_p.size and free_q.size:
            sub = d[np.ix_(free_p, free_q)]
            big = gate_m * 1e3 + 1.0
            rows, cols = linear_sum_assignment(np.where(np.isfinite(sub) & (sub <= gate_m), sub, big))
            for r, c in zip(rows, cols):
                if sub[r, c] <= gate_m:
                    match[t, free_p[r]] = free_q[c]
        previous = match[t]
    return match, dist


def evaluate_people(
    pred_ids: np.ndarray,
    pred_joints: np.ndarray,
    gt_ids: np.ndarray,
    gt_joints: np.ndarray,
    threshold_m: float = THRESHOLD_M,
    gate_m: float = GATE_M,
    gt_ignore: np.ndarray | None = None,
    pred_states: np.ndarray | None = None,
    gt_visible: np.ndarray | None = None,
) -> dict:
    """Score a multi-person track against the ground truth.

    Parameters
    ----------
    pred_ids : ndarray (Q,) int, the id of each track column
    pred_joints : ndarray (T, Q, 15, 3), camera frame, metres, NaN where a track is absent
    gt_ids : ndarray (P,) int
    gt_joints : ndarray (T, P, 15, 3), camera frame, metres, NaN where a person is absent or a
        joint unknown
    threshold_m : a joint within this distance of the truth is correct (the paper's 0.10 m)
    gate_m : largest mean joint distance at which a track can stand for a person
    gt_ignore : ndarray (T, P) bool or None, person-frames left out (neither a miss nor, for a
        track matched to them, a false positive; not in the accuracy)
    pred_states : ndarray (T, Q, 15) int or None, each track's per-joint states (2 tracked, 1
        inferred, 0 not tracked: a track file's ``people_joint_state``)
    gt_visible : ndarray (T, P, 15) bool or None, the truth's visible joints
        (:func:`people_joint_visibility`); with ``pred_states``

    Returns
    -------
    dict
        ``mota``, ``motp_m``, ``idf1``, ``idp``, ``idr``, ``idsw`` (identity switches),
        ``misses``, ``false_positives``, ``matches``, ``gt_detections``, ``pred_detections``
        (person- and track-frames counted), ``accuracy`` (pooled over every person's joints),
        ``mostly_tracked``, ``partly_tracked``, ``mostly_lost``, ``missed_people`` (people never
        matched), ``false_people`` (tracks never matched), ``reentries``, ``reentries_same_id``,
        ``reentry_same_id_rate`` (NaN without re-entries), ``id_assignment`` {person id: track
        id or None} (IDF1's), ``per_person`` {person id: {``accuracy``, ``frames``,
        ``matched_frames``, ``mean_error_m``, ``idsw``, ``reentries``, ``reentries_same_id``}},
        ``threshold_m``, ``gate_m``.  With ``pred_states``, also ``accuracy_tracked`` (over the
        matched joints the track marks tracked), pooled and per person; with ``gt_visible`` too,
        ``accuracy_visible`` (over the truly visible joints) and ``joint_state``
        (:func:`rangetrack.evaluation.visibility.state_scores` of the matched tracks' states),
        pooled and per person.
    """
    gt_ids, gt = _check(gt_ids, gt_joints, "ground truth")
    pred_ids, pred = _check(pred_ids, pred_joints, "track", gt.shape[0])
    t_count, p = gt.shape[:2]
    q = pred.shape[1]
    ignore = np.zeros((t_count, p), dtype=bool) if gt_ignore is None else np.asarray(gt_ignore, dtype=bool)
    if ignore.shape != (t_count, p):
        raise InputError("gt_ignore", f"shape {ignore.shape}, expected ({t_count}, {p})")

    gt_present = np.isfinite(gt).all(axis=-1).any(axis=-1)  # (T, P)
    pred_present = np.isfinite(pred).all(axis=-1).any(axis=-1)  # (T, Q)
    match, dist = match_frames(gt, pred, gate_m)
    counted = gt_present & ~ignore
    matched = match >= 0

    # tracks matched to an ignored person are left out, like the person
    pred_ignored = np.zeros((t_count, q), dtype=bool)
    tt, kk = np.nonzero(matched & ignore)
    pred_ignored[tt, match[tt, kk]] = True
    pred_counted = pred_present & ~pred_ignored

    # identity switches: a match to a track other than the one last matched
    idsw_person = np.zeros(p, dtype=np.int64)
    last = np.full(p, -1, dtype=np.int64)
    for t in range(t_count):
        for k in np.flatnonzero(matched[t]):
            j = match[t, k]
            if counted[t, k] and last[k] >= 0 and pred_ids[j] != pred_ids[last[k]]:
                idsw_person[k] += 1
            last[k] = j

    true_matches = matched & counted
    n_gt = int(counted.sum())
    n_matches = int(true_matches.sum())
    misses = n_gt - n_matches
    used = np.zeros((t_count, q), dtype=bool)
    tt, kk = np.nonzero(true_matches)
    used[tt, match[tt, kk]] = True
    false_positives = int((pred_counted & ~used).sum())
    idsw = int(idsw_person.sum())
    mota = 1.0 - (misses + false_positives + idsw) / n_gt if n_gt else float("nan")
    match_d = dist[tt, kk, match[tt, kk]]
    motp = float(match_d.mean()) if match_d.size else float("nan")

    # IDF1: global one-to-one assignment maximising the frames where the pair is matchable
    close = (dist <= gate_m) & counted[:, :, None] & pred_counted[:, None, :]
    overlap = close.sum(axis=0)  # (P, Q)
    idtp = 0
    assignment: dict[int, int | None] = {int(i): None for i in gt_ids}
    if p and q:
        rows, cols = linear_sum_assignment(-overlap)
        for r, c in zip(rows, cols):
            if overlap[r, c] > 0:
                idtp += int(overlap[r, c])
                assignment[int(gt_ids[r])] = int(pred_ids[c])
    n_pred = int(pred_counted.sum())
    idfp, idfn = n_pred - idtp, n_gt - idtp
    idf1 = 2 * idtp / (2 * idtp + idfp + idfn) if (n_gt + n_pred) else float("nan")
    idp = idtp / n_pred if n_pred else float("nan")
    idr = idtp / n_gt if n_gt else float("nan")

    # per-person accuracy over its present frames, joints of the matched track
    per_person = {}
    correct_all = known_all = 0
    ratios = []
    reentries = reentries_same = 0
    for k in range(p):
        frames = np.flatnonzero(counted[:, k])
        known = np.isfinite(gt[frames, k]).all(axis=-1)  # (F, 15)
        err = np.full(known.shape, np.inf)
        m = match[frames, k]
        has = m >= 0
        if has.any():
            est = pred[frames[has], m[has]]
            err[has] = np.linalg.norm(est - gt[frames[has], k], axis=-1)
        err = np.where(np.isfinite(err), err, np.inf)
        good = known & (err <= threshold_m)
        n_known = int(known.sum())
        correct_all += int(good.sum())
        known_all += n_known
        finite = known & np.isfinite(err)
        n_frames = int(frames.size)
        n_matched = int(has.sum())
        ratios.append(n_matched / n_frames if n_frames else np.nan)
        r_total, r_same = _reentries(gt_present[:, k], counted[:, k], match[:, k], pred_ids)
        reentries += r_total
        reentries_same += r_same
        per_person[int(gt_ids[k])] = {
            "accuracy": float(good.sum() / n_known) if n_known else float("nan"),
            "frames": n_frames,
            "matched_frames": n_matched,
            "mean_error_m": float(err[finite].mean()) if finite.any() else float("nan"),
            "idsw": int(idsw_person[k]),
            "reentries": r_total,
            "reentries_same_id": r_same,
        }
    states = {} if pred_states is None else _state_figures(pred_states, gt_visible, gt, pred, match, counted,
                                                           threshold_m, gt_ids, per_person)
    ratios = np.array(ratios, dtype=np.float64)
    ever_matched_tracks = np.zeros(q, dtype=bool)
    ever_matched_tracks[np.unique(match[true_matches])] = True
    return {
        "mota": float(mota),
        "motp_m": motp,
        "idf1": float(idf1),
        "idp": float(idp),
        "idr": float(idr),
        "idsw": idsw,
        "misses": int(misses),
        "false_positives": false_positives,
        "matches": n_matches,
        "gt_detections": n_gt,
        "pred_detections": n_pred,
        "accuracy": float(correct_all / known_all) if known_all else float("nan"),
        "mostly_tracked": int(np.sum(ratios >= 0.8)),
        "partly_tracked": int(np.sum((ratios >= 0.2) & (ratios < 0.8))),
        "mostly_lost": int(np.sum(ratios < 0.2)),
        "missed_people": int(np.sum([per_person[int(i)]["matched_frames"] == 0 and per_person[int(i)]["frames"] > 0
                                     for i in gt_ids])),  # fmt: skip
        "false_people": int(np.sum(pred_counted.any(axis=0) & ~ever_matched_tracks)),
        "reentries": reentries,
        "reentries_same_id": reentries_same,
        "reentry_same_id_rate": float(reentries_same / reentries) if reentries else float("nan"),
        "id_assignment": assignment,
        "per_person": per_person,
        "threshold_m": float(threshold_m),
        "gate_m": float(gate_m),
        **states,
    }


def _state_figures(pred_states, gt_visible, gt, pred, match, counted, threshold_m, gt_ids, per_person) -> dict:
    """The per-joint states' figures of :func:`evaluate_people` (pooled; per person into ``per_person``)."""
    from .visibility import state_scores  # noqa: PLC0415

    t_count, p = counted.shape
    states = np.asarray(pred_states)
    if states.shape != pred.shape[:3]:
        raise InputError("pred_states", f"shape {states.shape}, expected {pred.shape[:3]}")
    vis = None if gt_visible is None else np.asarray(gt_visible, dtype=bool)
    if vis is not None and vis.shape != gt.shape[:3]:
        raise InputError("gt_visible", f"shape {vis.shape}, expected {gt.shape[:3]}")
    # each person's matched track's states and errors, (T, P, 15); unmatched or not counted: left out
    err = np.full(gt.shape[:3], np.nan)
    st = np.zeros(gt.shape[:3], np.uint8)
    tt, kk = np.nonzero((match >= 0) & counted)
    m = match[tt, kk]
    err[tt, kk] = np.linalg.norm(pred[tt, m] - gt[tt, kk], axis=-1)
    st[tt, kk] = states[tt, m]
    known = np.isfinite(err)

    def figures(sel) -> dict:
        e, s_ = err[sel], st[sel]
        ok = np.isfinite(e)
        tracked = ok & (s_ == 2)
        out = {"accuracy_tracked": float(np.mean(e[tracked] <= threshold_m)) if tracked.any() else float("nan")}
        if vis is not None:
            v = vis[sel]
            out["accuracy_visible"] = float(np.mean(e[ok & v] <= threshold_m)) if (ok & v).any() else float("nan")
            out["joint_state"] = state_scores(s_, v, ok)
        return out

    for k in range(p):
        per_person[int(gt_ids[k])].update(figures((slice(None), k)))
    return figures(known.any(axis=-1))


def people_joint_visibility(people_joints: np.ndarray, people_mask: np.ndarray, depth_mm: np.ndarray,
                            intrinsics) -> np.ndarray:  # fmt: skip
    """Which joints of each person are visible: in view, and seen on the person's own pixels at
    the joint's depth (the close-range scenes' definition,
    :func:`rangetrack.synth.closerange.joint_visibility`, with the measured depth as the
    surface): a joint behind someone nearer, or on a limb hidden by the body, is not.

    Parameters
    ----------
    people_joints : ndarray (T, P, 15, 3) float, camera frame, metres (NaN: absent)
    people_mask : ndarray (T, H, W) uint8, 0 no person, k + 1 person column k
    depth_mm : ndarray (T, H, W) uint16
    intrinsics : Intrinsics

    Returns
    -------
    ndarray (T, P, 15) bool
    """
    from ..synth.closerange import joint_visibility  # noqa: PLC0415

    pj = np.asarray(people_joints, dtype=np.float64)
    t_count, p = pj.shape[:2]
    out = np.zeros((t_count, p, N_JOINTS), dtype=bool)
    for t in range(t_count):
        d = np.asarray(depth_mm[t])
        z = np.where(d > 0, d * 1e-3, np.inf)
        labels = np.asarray(people_mask[t])
        for k in range(p):
            j = pj[t, k]
            if not np.isfinite(j).all():
                continue
            out[t, k] = joint_visibility(j, labels == k + 1, z, d, intrinsics)[1]
    return out


def _reentries(present: np.ndarray, counted: np.ndarray, match: np.ndarray, pred_ids: np.ndarray) -> tuple[int, int]:
    """Re-entries of one person and how many kept the id: (count, same id).

    A re-entry is the first counted frame after one or more frames absent, of a person matched
    before; it keeps the id when the first track matched to the person from there (until they
    are next absent) has the id last matched before. Present but ignored frames (a hand at the
    image's edge) neither make nor end an absence.
    """
    total = same = 0
    last_id = None
    away = False
    t_count = present.shape[0]
    for t in range(t_count):
        if not present[t]:
            away = True
            continue
        if counted[t] and away:
            if last_id is not None:
                stop = t
                while stop < t_count and present[stop]:
                    stop += 1
                after = match[t:stop]
                first = after[after >= 0]
                total += 1
                same += int(bool(first.size) and pred_ids[first[0]] == last_id)
            away = False
        if match[t] >= 0:
            last_id = pred_ids[match[t]]
    return total, same


def ignore_hidden(visible_px: np.ndarray, unoccluded_px: np.ndarray, min_fraction: float = 0.25,
                  min_px: int = 0) -> np.ndarray:  # fmt: skip
    """Person-frames to leave out of a score: mostly hidden by someone else, or barely in view.

    Parameters
    ----------
    visible_px, unoccluded_px : ndarray (T, P) int, the extras ``people_visible_px`` and
        ``people_unoccluded_px`` of a synthetic multi-person sequence
    min_fraction : a person with under this fraction of their (unoccluded) pixels in sight is
        left out
    min_px : a person with fewer pixels than this in sight is left out

    Returns
    -------
    ndarray (T, P) bool, for ``evaluate_people(gt_ignore=...)``
    """
    v = np.asarray(visible_px, dtype=np.float64)
    u = np.asarray(unoccluded_px, dtype=np.float64)
    return (u > 0) & ((v < min_fraction * u) | (v < min_px))


__all__ = ["GATE_M", "evaluate_people", "ignore_hidden", "match_frames", "pair_distances", "people_joint_visibility"]
