"""Segmentation benchmark: IoU against the true mask per sequence, ms/frame, tracking with it.

Runs the segmenter (no mask, no background frames: the hard case) on every sequence of a
folder and prints, per sequence, the mean IoU against ``extras["mask_true"]``; then the mean
over the set and the time per frame. With ``--track`` (and when ``rangetrack.tracker`` is
present) it also tracks each sequence with the ``full`` preset three times: with the given
masks, with the masks computed here, and with no mask (the tracker then segments each frame
itself, passing its last pose as ``near_joints``), and prints the accuracies.

Usage::

    python benchmarks/bench_segmentation.py out/bench/test            # a folder of sequence files
    python benchmarks/bench_segmentation.py out/bench --split test    # DIR/test/ of the benchmark set
    python benchmarks/bench_segmentation.py out/bench --split test --track
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from rangetrack.io import ArraySequence, load_sequence_npz
from rangetrack.segmentation import Segmenter, mask_iou


def sequence_files(root: Path, split: str | None) -> list[Path]:
    """The split's files as listed by ``root/manifest.json`` (rangetrack synth --benchmark), else a glob."""
    manifest = root / "manifest.json"
    if split and manifest.exists():
        entries = json.loads(manifest.read_text()).get("sequences", [])
        listed = [root / e["file"] for e in entries if e.get("split") == split and "file" in e]
        if listed:
            return listed
    return sorted((root / split if split else root).glob("*.npz"))


def segment_timed(seq: ArraySequence) -> tuple[np.ndarray, float]:
    """Masks (T, H, W) bool and the mean time per frame in milliseconds."""
    seg = Segmenter(seq.intrinsics, (seq.height, seq.width))
    masks = np.zeros(seq.depth_mm.shape, bool)
    t0 = time.perf_counter()
    for t in range(len(seq)):
        masks[t] = seg(seq.depth_mm[t])
    return masks, (time.perf_counter() - t0) * 1000.0 / max(len(seq), 1)


def tracking_accuracy(seq: ArraySequence) -> float | None:
    """Accuracy of the ``full`` tracker on ``seq`` (fraction of joints within 0.10 m), or None.

    Frames without a mask are segmented by the tracker itself, fed its last pose.
    """
    try:
        from rangetrack.evaluation.metrics import accuracy, joint_errors
        from rangetrack.tracker import TrackerConfig, track_sequence
    except ImportError:
        return None
    track = track_sequence(seq, TrackerConfig.preset("full"))
    return accuracy(joint_errors(track.joints, seq.joints))


def with_mask(seq: ArraySequence, mask) -> ArraySequence:
    return ArraySequence(seq.depth_mm, seq.intrinsics, mask=mask, joints=seq.joints, fps=seq.fps,
                         timestamps_s=seq.timestamps_s, name=seq.name)  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("root", type=Path, help="folder of sequence .npz files, or the benchmark folder with --split")
    ap.add_argument("--split", help="subfolder of the benchmark set (tune or test)")
    ap.add_argument("--track", action="store_true", help="also compare tracking accuracy with given and computed masks")
    args = ap.parse_args(argv)

    files = sequence_files(args.root, args.split)
    if not files:
        print(f"no sequence files in {args.root / (args.split or '')}", file=sys.stderr)
        return 2
    # compile the kernels outside the timing
    warm = load_sequence_npz(files[0])
    Segmenter(warm.intrinsics, (warm.height, warm.width))(warm.depth_mm[0])

    rows = []
    for path in files:
        seq = load_sequence_npz(path)
        if "mask_true" not in seq.extras:
            print(f"{path.name}: no mask_true, skipped", file=sys.stderr)
            continue
        masks, ms = segment_timed(seq)
        iou = mask_iou(masks, seq.extras["mask_true"])
        row = {"sequence": path.stem, "frames": len(seq), "iou": float(np.nanmean(iou)),
               "iou_min": float(np.nanmin(iou)), "ms_per_frame": ms, "size": (seq.height, seq.width)}  # fmt: skip
        if seq.has_mask:
            row["iou_given_mask"] = float(np.nanmean(mask_iou(seq.mask, seq.extras["mask_true"])))
        if args.track and seq.has_joints:
            given = tracking_accuracy(seq)
            if given is not None:
                row["acc_given"] = given
                row["acc_segmented"] = tracking_accuracy(with_mask(seq, masks))
                row["acc_in_loop"] = tracking_accuracy(with_mask(seq, None))
        rows.append(row)
        extra = f"  given mask {row['iou_given_mask']:.3f}" if "iou_given_mask" in row else ""
        if "acc_given" in row:
            extra += (f"  tracking acc given {row['acc_given']:.3f} segmented {row['acc_segmented']:.3f}"
                      f" in-loop {row['acc_in_loop']:.3f}")  # fmt: skip
        print(f"{row['sequence']:<32} IoU {row['iou']:.3f} (min {row['iou_min']:.3f})  {ms:5.2f} ms/frame{extra}")

    if not rows:
        return 2
    mean_iou = np.mean([r["iou"] for r in rows])
    frames = sum(r["frames"] for r in rows)
    speed = []
    for size in sorted({r["size"] for r in rows}, reverse=True):
        same = [r for r in rows if r["size"] == size]
        n = sum(r["frames"] for r in same)
        speed.append(f"{sum(r['ms_per_frame'] * r['frames'] for r in same) / n:.2f} ms/frame at {size[1]}x{size[0]}")
    print(f"mean IoU {mean_iou:.3f} over {len(rows)} sequences ({frames} frames); {', '.join(speed)}")
    if all("acc_given" in r for r in rows):
        given, seg, loop = (np.mean([r[k] for r in rows]) for k in ("acc_given", "acc_segmented", "acc_in_loop"))
        print(f"tracking accuracy (full): given masks {given:.3f}; segmented masks {seg:.3f} ({seg - given:+.3f}); "
              f"segmented in the tracking loop with the last pose {loop:.3f} ({loop - given:+.3f})")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
