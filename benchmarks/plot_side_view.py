"""A frame seen from the front and from the side: the foreground points, the truth's skeleton and
one or more tracks' (where a hand lies in depth: in front of the trunk or behind it).

Usage: ``python benchmarks/plot_side_view.py SEQ.npz FRAME OUT.png LABEL=TRACK.npz [LABEL=TRACK.npz ...]``
(the tracks as ``bench_closerange.py --tracks DIR`` writes them).
"""

from __future__ import annotations

import argparse

import numpy as np

BONES = (("head", "neck"), ("neck", "torso"), ("neck", "left_shoulder"), ("neck", "right_shoulder"),
         ("left_shoulder", "left_elbow"), ("left_elbow", "left_hand"), ("right_shoulder", "right_elbow"),
         ("right_elbow", "right_hand"), ("torso", "left_hip"), ("torso", "right_hip"), ("left_hip", "left_knee"),
         ("left_knee", "left_foot"), ("right_hip", "right_knee"), ("right_knee", "right_foot"))  # fmt: skip


def main() -> None:
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    from rangetrack.io import load_sequence_npz, load_track_npz  # noqa: PLC0415
    from rangetrack.joints import JOINT_INDEX  # noqa: PLC0415

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sequence")
    ap.add_argument("frame", type=int)
    ap.add_argument("out")
    ap.add_argument("tracks", nargs="+", metavar="LABEL=TRACK.npz")
    args = ap.parse_args()
    seq = load_sequence_npz(args.sequence)
    k = seq.intrinsics
    fr = seq.frame(args.frame)
    d = fr.depth_mm.astype(float) / 1000.0
    v, u = np.nonzero(fr.mask & (d > 0))
    z = d[v, u]
    pts = np.stack([(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z], 1)[:: max(1, len(z) // 5000)]
    tracks = [(a.split("=", 1)[0], load_track_npz(a.split("=", 1)[1]).joints[args.frame]) for a in args.tracks]
    fig, axes = plt.subplots(len(tracks), 2, figsize=(9, 4.5 * len(tracks)), squeeze=False)
    for row, (label, est) in enumerate(tracks):
        for ax, (a, b, view) in zip(axes[row], ((0, 1, "front (x, y)"), (2, 1, "side (depth z, y)"))):
            ax.scatter(pts[:, a], pts[:, b], s=1, c="0.75")
            for joints, colour, name in ((seq.joints[args.frame], "tab:green", "truth"), (est, "tab:red", label)):
                for p, q in BONES:
                    ax.plot([joints[JOINT_INDEX[p], a], joints[JOINT_INDEX[q], a]],
                            [joints[JOINT_INDEX[p], b], joints[JOINT_INDEX[q], b]], color=colour, lw=1.5)
                hands = [JOINT_INDEX["left_hand"], JOINT_INDEX["right_hand"]]
                ax.plot(joints[hands, a], joints[hands, b], "o", color=colour, label=f"{name} (hands: dots)")
            ax.set_aspect("equal")
            ax.invert_yaxis()
            ax.set_title(f"{label}: frame {args.frame}, {view}")
            ax.set_xlabel("metres")
        axes[row, 0].legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=70)


if __name__ == "__main__":
    main()
