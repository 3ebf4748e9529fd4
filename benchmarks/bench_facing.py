"""Does the detector tell front from back? Left/right order of its shoulders and hips by yaw.

Sequences of mesh bodies (``make_sequence(..., body="mesh")``) are rendered with the person
turned to the centre of every 30-degree bin (plus the seed's up to 10 degrees), for motions of the test
split and held-out seeds (none of them in the benchmark set or the detector's training frames),
and the upside-down ones of ``hand_stand`` and ``cartwheel``. On every ``--every``-th frame the
detector runs on the sensor's depth and the realistic mask; a frame counts as *facing right*
when the detector's most confident left and right shoulders lie in the true left/right order
(``(det_left - det_right) . (true_left - true_right) > 0``) and so do its hips; a joint without
a proposal counts as wrong.

Frames are binned by the person's yaw to the camera (the angle, about the vertical of the
image, between the body's facing direction ``(left - right) x (neck - pelvis)`` and the
direction to the camera: 0 facing it, 180 turned away), 12 bins of 30 degrees; upside-down
frames (the neck below the pelvis by more than 45 degrees from the vertical) are reported apart.

With ``--facing FACING.npz`` (a facing model, ``train-detector --facing``) every detector is run
a second time with it (``name+facing``: its detections' left and right exchanged where they point
against the confident estimate), and the estimate itself is scored (``facing alone``: its
left-right axis within 90 degrees of the true one's, in the camera's x-z plane; and, for the
upside-down frames, its probability of upside down above 0.5).

    python benchmarks/bench_facing.py [--model MODEL.npz ...] [--facing FACING.npz] [--every 3] [--body mesh|primitives]
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402

import numpy as np  # noqa: E402

from rangetrack.joints import JOINT_INDEX as J  # noqa: E402

#: Upright motions (of the test split's kinds) and the ones that turn people upside down.
UPRIGHT = ("wave", "kick", "bend_forward", "cmu_131_02")
INVERTED = ("hand_stand", "cartwheel")
SEED0 = 7100


def yaw_to_camera(joints_cam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per frame, the yaw to the camera in degrees [0, 360) and whether the person is upside down.

    Parameters
    ----------
    joints_cam : ndarray (T, 15, 3), camera frame (y down), metres
    """
    j = joints_cam
    lat = j[:, J["left_shoulder"]] + j[:, J["left_hip"]] - j[:, J["right_shoulder"]] - j[:, J["right_hip"]]
    pelvis = 0.5 * (j[:, J["left_hip"]] + j[:, J["right_hip"]])
    up = j[:, J["neck"]] - pelvis
    facing = np.cross(lat, up)
    to_cam = -j[:, J["torso"]]
    # angles in the camera's x-z plane (about the image's vertical)
    a = np.arctan2(facing[:, 0], facing[:, 2]) - np.arctan2(to_cam[:, 0], to_cam[:, 2])
    yaw = np.degrees(a) % 360.0
    cos_up = -up[:, 1] / np.maximum(np.linalg.norm(up, axis=1), 1e-9)  # camera y points down
    return yaw, cos_up < -np.cos(np.radians(45.0))


def order_right(dets: np.ndarray, truth: np.ndarray) -> bool:
    """The top proposals of both shoulders and both hips in the true left/right order."""
    top = {}
    for row in dets:
        top.setdefault(int(row[0]), row[1:4])
    for a, b in (("left_shoulder", "right_shoulder"), ("left_hip", "right_hip")):
        if J[a] not in top or J[b] not in top:
            return False
        if np.dot(top[J[a]] - top[J[b]], truth[J[a]] - truth[J[b]]) <= 0.0:
            return False
    return True


def frames(body: str, every: int, quick: bool):
    """(depth_mm, mask, joints_cam, intrinsics) of the frames measured, with their yaw and flip."""
    from rangetrack.synth.generate import make_sequence

    jobs = []
    for k, yaw in enumerate(range(15, 360, 30)):  # bin centres: the seed turns a body by up to 10 degrees
        for m, motion in enumerate(UPRIGHT[:2] if quick else UPRIGHT):
            jobs.append((motion, 12 if quick else 30, SEED0 + 100 * k + m, float(yaw)))
    for k, yaw in enumerate(range(45, 360, 90)):
        for m, motion in enumerate(INVERTED):
            jobs.append((motion, 120, SEED0 + 5000 + 100 * k + m, float(yaw)))
    for motion, n, seed, yaw in jobs:
        seq = make_sequence(motion, frames=n, seed=seed, yaw_deg=yaw, body=body)
        yaw_cam, flipped = yaw_to_camera(seq.joints)
        for t in range(0, len(seq), every):
            if motion in INVERTED and not flipped[t]:
                continue
            yield seq.depth_mm[t], seq.mask[t], seq.joints[t], seq.intrinsics, yaw_cam[t], bool(flipped[t])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", action="append", default=None, help="detector model(s) (default: the shipped one)")
    ap.add_argument("--every", type=int, default=3, help="every n-th frame (default 3)")
    ap.add_argument("--body", default="mesh", choices=("mesh", "primitives"))
    ap.add_argument("--quick", action="store_true", help="a few sequences only (a smoke test)")
    ap.add_argument("--json", default=None, help="also write the figures to this file")
    ap.add_argument("--facing", default=None, help="a facing model to run with each detector as well")
    ap.add_argument("--facing-confidence", type=float, default=0.0, help="its confidence threshold (default 0)")
    args = ap.parse_args(argv)
    from rangetrack.detector.detector import Detector
    from rangetrack.detector.facing import lateral_axis
    from rangetrack.detector.model import load_model

    paths = args.model or [None]
    models = [load_model(p) for p in paths]
    names = [str(p) for p in paths]
    facing = None if args.facing is None else load_model(args.facing)
    if facing is not None:
        names += [n + "+facing" for n in names]
        models += models
    detectors = {}
    right = {p: {"bins": np.zeros(12), "upside_down": 0} for p in names + ["facing alone"]}
    paths = names
    count = {"bins": np.zeros(12), "upside_down": 0}
    for depth, mask, joints, k, yaw, flipped in frames(args.body, args.every, args.quick):
        b = int(yaw // 30) % 12
        count["upside_down" if flipped else "bins"] += 1 if flipped else np.eye(12)[b]
        for p, model in zip(names, models):
            key = (p, tuple(k))
            if key not in detectors:
                detectors[key] = Detector(model, k, facing=facing if p.endswith("+facing") else None,
                                          facing_confidence=args.facing_confidence)  # fmt: skip
            det = detectors[key]
            ok = order_right(det.detect(depth, mask), joints)
            if flipped:
                right[p]["upside_down"] += ok
            else:
                right[p]["bins"][b] += ok
            if det.facing is not None and p == names[-1]:
                lat = lateral_axis(joints) * np.array([1.0, 0.0, 1.0])
                ok_f = float(det.facing.lateral @ lat > 0.0)
                if flipped:
                    right["facing alone"]["upside_down"] += ok_f * (det.facing.inverted > 0.5)
                else:
                    right["facing alone"]["bins"][b] += ok_f
    out = {}
    print(f"frames per yaw bin (upright): {count['bins'].astype(int).tolist()}, upside down: {count['upside_down']}")
    header = "yaw bin (deg)            " + " ".join(f"{30 * i:>4d}" for i in range(12)) + "   min  upside-down"
    print(header)
    if facing is not None:
        paths = names + ["facing alone"]
    for p in paths:
        frac = right[p]["bins"] / np.maximum(count["bins"], 1)
        ud = right[p]["upside_down"] / max(count["upside_down"], 1)
        name = p.replace("None", "shipped") if p.startswith("None") else os.path.basename(p)
        print(f"{name[:24]:24s} " + " ".join(f"{f:4.2f}" for f in frac) + f"  {frac.min():4.2f}  {ud:4.2f}")
        out[name] = {"yaw_bins_deg": [30 * i for i in range(12)], "facing_right": [round(float(f), 4) for f in frac],
                     "frames": count["bins"].astype(int).tolist(), "upside_down_right": round(float(ud), 4),
                     "upside_down_frames": int(count["upside_down"])}  # fmt: skip
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"body": args.body, "every": args.every, "models": out}, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
