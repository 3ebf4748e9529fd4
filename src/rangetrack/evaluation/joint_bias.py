"""Why tracked joints are wrong: systematic offsets in the body's own frame, scatter, failures.

A tracker's error on a joint is a mix of three things that call for different fixes:

- a **bias**: the joint sits, frame after frame, at the same place relative to the body but off
  the truth (the body model's joint is not where the body's is: a capsule placed or sized
  unlike the real surface around the joint, or another definition of the joint);
- **scatter** about that bias (noise, occlusion, a pose the fit gets slightly wrong);
- **whole-track failures**: frames where the track is lost, mirrored (the legs' or the arms'
  left and right exchanged) or somewhere else altogether.

:func:`frame_classes` sorts frames into those failures; :func:`bias_table` measures, on the
frames that are none of them, each joint's error in the true body's axes (outward from the
midline, up, forward), its mean (the bias) and the spread about it.  ``benchmarks/bench_joint_bias.py``
prints the table for a benchmark split.
"""

from __future__ import annotations

import numpy as np

from ..joints import BONES, JOINT_INDEX, JOINT_NAMES, N_JOINTS
from .metrics import THRESHOLD_M

#: The frame classes of :func:`frame_classes`, in the order of their codes.
CLASSES: tuple[str, ...] = ("ok", "mirrored", "failed", "lost")
#: A frame whose mean joint error exceeds this (metres) and is no mirror is a failed frame.
FAILED_MEAN_M = 0.25
#: Left/right pairs of joints exchanged by a mirror: the legs', the arms'.
MIRROR_GROUPS: dict[str, tuple[tuple[int, int], ...]] = {
    part: tuple((JOINT_INDEX[f"left_{p}"], JOINT_INDEX[f"right_{p}"]) for p in parts)
    for part, parts in (("legs", ("hip", "knee", "foot")), ("arms", ("shoulder", "elbow", "hand")))
}
#: Each joint's parent in :data:`rangetrack.joints.BONES` (the head's: the neck; the neck's: the torso).
PARENT: dict[int, int] = {child: parent for parent, child in BONES}
PARENT[JOINT_INDEX["head"]] = JOINT_INDEX["neck"]
PARENT[JOINT_INDEX["neck"]] = JOINT_INDEX["torso"]
PARENT[JOINT_INDEX["torso"]] = JOINT_INDEX["neck"]


def body_axes(joints: np.ndarray) -> np.ndarray:
    """Each frame's body axes, rows (subject's left, up, forward), as
    :func:`rangetrack.body.model.body_frame` makes them, for many frames at once.

    Parameters
    ----------
    joints : ndarray (T, 15, 3), camera frame, metres

    Returns
    -------
    ndarray (T, 3, 3): per frame, rows left, up, forward (unit, right-handed); NaN where the
    joints are
    """
    j = np.asarray(joints, dtype=np.float64)
    ji = JOINT_INDEX
    left = j[:, ji["left_shoulder"]] - j[:, ji["right_shoulder"]] + j[:, ji["left_hip"]] - j[:, ji["right_hip"]]
    up = j[:, ji["neck"]] - 0.5 * (j[:, ji["left_hip"]] + j[:, ji["right_hip"]])
    with np.errstate(invalid="ignore", divide="ignore"):
        up = up / np.linalg.norm(up, axis=-1, keepdims=True)
        left = left - np.sum(left * up, axis=-1, keepdims=True) * up
        left = left / np.linalg.norm(left, axis=-1, keepdims=True)
    return np.stack([left, up, np.cross(left, up)], axis=1)


def frame_classes(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Each frame's class (an index into :data:`CLASSES`).

    - ``lost`` (3): the estimate is not finite where the truth is;
    - ``mirrored`` (1): for the legs or the arms, the labels exchanged between left and right
      put the group's joints less than half as far from the truth as the labels given, and the
      labels given more than :data:`~rangetrack.evaluation.metrics.THRESHOLD_M` from it (mean);
    - ``failed`` (2): no mirror, but the mean error over the joints exceeds :data:`FAILED_MEAN_M`;
    - ``ok`` (0): the rest.

    Frames without any known truth are ``ok`` (they carry no error).

    Parameters
    ----------
    estimate, truth : ndarray (T, 15, 3), camera frame, metres

    Returns
    -------
    ndarray (T,) int64
    """
    est = np.asarray(estimate, dtype=np.float64)
    gt = np.asarray(truth, dtype=np.float64)
    known = np.isfinite(gt).all(-1)
    err = np.linalg.norm(est - gt, axis=-1)
    out = np.zeros(len(est), np.int64)
    mirrored = np.zeros(len(est), bool)
    for pairs in MIRROR_GROUPS.values():
        idx = np.array([i for p in pairs for i in p])
        swp = np.array([i for a, b in pairs for i in (b, a)])
        k = known[:, idx]
        n = np.maximum(k.sum(1), 1)
        with np.errstate(invalid="ignore"):
            given = np.where(k, err[:, idx], 0.0).sum(1) / n
            swapped = np.where(k, np.linalg.norm(est[:, swp] - gt[:, idx], axis=-1), 0.0).sum(1) / n
        mirrored |= (k.any(1) & (given > THRESHOLD_M) & (swapped < 0.5 * given))
    with np.errstate(invalid="ignore"):
        mean = np.where(known, err, 0.0).sum(1) / np.maximum(known.sum(1), 1)
    out[mean > FAILED_MEAN_M] = 2
    out[mirrored] = 1
    out[(known & ~np.isfinite(est).all(-1)).any(1)] = 3
    return out


def body_frame_errors(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Errors (estimate minus truth) in the true body's axes, the lateral axis pointing away
    from the midline: (outward, up, forward) per frame and joint, metres.

    Outward is the subject's left for the left joints, the subject's right for the right ones,
    the left for the midline joints.  NaN where either is unknown.

    Returns
    -------
    ndarray (T, 15, 3)
    """
    est = np.asarray(estimate, dtype=np.float64)
    gt = np.asarray(truth, dtype=np.float64)
    axes = body_axes(gt)
    e = np.einsum("tad,tjd->tja", axes, est - gt)
    sign = np.array([-1.0 if n.startswith("right_") else 1.0 for n in JOINT_NAMES])
    e[:, :, 0] *= sign
    return e


def along_bone(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Each joint's error along its true bone, parent to joint (:data:`PARENT`; metres,
    positive: the joint lies beyond the truth, its bone too long), (T, 15)."""
    est = np.asarray(estimate, dtype=np.float64)
    gt = np.asarray(truth, dtype=np.float64)
    par = np.array([PARENT[j] for j in range(N_JOINTS)])
    d = gt - gt[:, par]
    with np.errstate(invalid="ignore", divide="ignore"):
        d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    return np.sum((est - gt) * d, axis=-1)


def bias_table(sequences: list[tuple[str, np.ndarray, np.ndarray]]) -> dict:
    """The decomposition of the module docstring over several sequences.

    Parameters
    ----------
    sequences : list of (name, estimate (T, 15, 3), truth (T, 15, 3)), camera frame, metres

    Returns
    -------
    dict with
      ``sequences``: per sequence ``name``, ``accuracy`` (10 cm), ``classes`` (class -> fraction
      of its frames) and ``bias_cm`` (joint -> its bias on the sequence's ok frames, cm);
      ``accuracy``, ``classes``: the same pooled over every frame;
      ``miss_share``: class -> the fraction of the (frame, joint) errors above 10 cm that lie on
      frames of that class;
      ``joints``: joint name -> ``accuracy`` (every frame), ``accuracy_ok`` (ok frames),
      ``bias_cm`` (outward, up, forward; mean over the ok frames), ``bias_norm_cm``, ``bone_cm``
      (mean error along the bone), ``sequence_sd_cm`` (the RMS distance of the sequences' biases
      from the pooled one), ``scatter_cm`` (RMS of the error about the bias), and
      ``accuracy_unbiased`` (ok frames, the pooled bias subtracted);
      ``all_joints``: ``accuracy_ok``, ``bias_norm_cm`` (RMS over the joints), ``scatter_cm``,
      ``accuracy_unbiased``.
    """
    per_seq, errs, classes, body_err, bone_err, seq_bias = [], [], [], [], [], []
    for name, est, gt in sequences:
        err = np.linalg.norm(np.asarray(est, dtype=np.float64) - np.asarray(gt, dtype=np.float64), axis=-1)
        err[~np.isfinite(np.asarray(est)).all(-1)] = np.inf
        err[~np.isfinite(np.asarray(gt)).all(-1)] = np.nan
        cls = frame_classes(est, gt)
        be = body_frame_errors(est, gt)
        ok = cls == 0
        with np.errstate(invalid="ignore"):
            b = np.nanmean(be[ok], axis=0) if ok.any() else np.full((N_JOINTS, 3), np.nan)
        known = ~np.isnan(err)
        per_seq.append({"name": name, "accuracy": float(np.mean(err[known] <= THRESHOLD_M)),
                        "classes": {c: float(np.mean(cls == k)) for k, c in enumerate(CLASSES)},
                        "bias_cm": {n: (100 * b[j]).round(2).tolist() for j, n in enumerate(JOINT_NAMES)}})
        errs.append(err)
        classes.append(cls)
        body_err.append(be)
        bone_err.append(along_bone(est, gt))
        seq_bias.append(b)
    err = np.concatenate(errs)
    cls = np.concatenate(classes)
    be = np.concatenate(body_err)
    bone = np.concatenate(bone_err)
    sb = np.stack(seq_bias)  # (S, 15, 3)
    known = ~np.isnan(err)
    miss = known & (err > THRESHOLD_M)
    n_miss = max(int(miss.sum()), 1)
    ok = cls == 0
    joints = {}
    bias_all = np.nanmean(be[ok], axis=0)  # (15, 3)
    unbiased = np.linalg.norm(be[ok] - bias_all, axis=-1)  # (N_ok, 15)
    for j, name in enumerate(JOINT_NAMES):
        kj = known[:, j]
        okj = ok & kj
        dev = be[okj, j] - bias_all[j]
        with np.errstate(invalid="ignore"):
            sd = np.sqrt(np.nanmean(np.sum((sb[:, j] - bias_all[j]) ** 2, axis=-1)))
        joints[name] = {
            "accuracy": float(np.mean(err[kj, j] <= THRESHOLD_M)),
            "accuracy_ok": float(np.mean(err[okj, j] <= THRESHOLD_M)),
            "bias_cm": (100 * bias_all[j]).round(2).tolist(),
            "bias_norm_cm": float(100 * np.linalg.norm(bias_all[j])),
            "bone_cm": float(100 * np.nanmean(bone[okj, j])),
            "sequence_sd_cm": float(100 * sd),
            "scatter_cm": float(100 * np.sqrt(np.mean(np.sum(dev * dev, axis=-1)))),
            "accuracy_unbiased": float(np.mean(unbiased[kj[ok], j][~np.isnan(unbiased[kj[ok], j])] <= THRESHOLD_M)),
        }
    okk = known[ok]
    dev_all = be[ok] - bias_all
    return {
        "sequences": per_seq,
        "accuracy": float(np.mean(err[known] <= THRESHOLD_M)),
        "classes": {c: float(np.mean(cls == k)) for k, c in enumerate(CLASSES)},
        "miss_share": {c: float(miss[cls == k].sum() / n_miss) for k, c in enumerate(CLASSES)},
        "joints": joints,
        "all_joints": {
            "accuracy_ok": float(np.mean(err[ok][okk] <= THRESHOLD_M)),
            "bias_norm_cm": float(100 * np.sqrt(np.mean(np.sum(bias_all ** 2, axis=-1)))),
            "scatter_cm": float(100 * np.sqrt(np.mean(np.sum(dev_all[okk] ** 2, axis=-1)))),
            "accuracy_unbiased": float(np.mean(unbiased[okk] <= THRESHOLD_M)),
        },
    }
