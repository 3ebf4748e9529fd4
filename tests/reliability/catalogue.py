"""Print the bad-input catalogue of docs/bad_input.md from the cases themselves.

``python -m tests.reliability.catalogue > table.md`` runs every case of ``_inputs.py`` through
``rangetrack track`` (and ``rangetrack info``, and ``view --track`` for the track files and the
argument cases of test_bad_input.py) and prints one markdown row per case with the exit status
and the message actually given, so the table cannot drift from the code.
"""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

from rangetrack.io import save_sequence_npz
from rangetrack.synth import make_sequence

from ._inputs import SEQUENCE_CASES, TRACK_CASES, run_cli

#: What each case feeds in, for the table.
INPUT = {
    "npz-missing": "no such file",
    "npz-truncated": "the first half of a valid file",
    "npz-depth-dtype": "`depth` float32",
    "npz-depth-shape": "`depth` (H, W), one frame without the T axis",
    "npz-mask-dtype": "`mask` float32",
    "npz-mask-size": "`mask` one row smaller than `depth`",
    "npz-joints-shape": "`joints` (T, 14, 3)",
    "npz-joints-inf": "`joints` infinite",
    "npz-intrinsics-nan": "`intrinsics` NaN",
    "npz-intrinsics-zero": "`intrinsics` all 0",
    "npz-intrinsics-negative": "`fy` < 0",
    "npz-joint-names": "`joint_names` in reverse order",
    "npz-joint-names-missing": "`joints` without `joint_names`",
    "npz-pickled-object": "`depth` a pickled object array",
    "npz-mask-all-one": "`mask` 1 on every pixel",
    "npz-depth-all-zero": "`depth` 0 everywhere (no measurement)",
    "npz-mask-all-zero": "`mask` 0 everywhere",
    "npz-people-ids-missing": "`people_joints` without `person_ids`",
    "npz-people-ids-repeated": "`person_ids` [3, 3]",
    "npz-people-joints-shape": "`people_joints` of 2 people, 3 `person_ids`",
    "npz-people-mask-label": "`people_mask` label 3 with 2 people",
    "png-missing": "no such folder",
    "png-intrinsics-missing": "no `intrinsics.json`",
    "png-intrinsics-zero": "`fx` = 0",
    "png-intrinsics-negative": "`fy` < 0",
    "png-intrinsics-nan": "`cx` NaN",
    "png-truncated-frame": "frame 2 cut in half",
    "png-depth-8bit": "frame 2 an 8-bit PNG",
    "png-depth-3-channels": "frame 2 with 3 channels",
    "png-depth-size": "frame 2 one row larger",
    "png-mask-size": "mask of frame 2 one row smaller than the depth",
    "png-mask-all-one": "mask of frame 2 all 255",
    "png-joints-shape": "`joints.npy` (T, 14, 3)",
    "png-joints-pickled": "`joints.npy` a pickled object array",
    "png-mask-all-zero": "mask of frame 2 all 0",
    "itop-missing": "no such file",
    "itop-truncated": "the first half of the depth file",
    "itop-labels-truncated": "the first half of the labels file",
    "itop-depth-dtype": "`data` int32",
    "itop-size": "`data` 70x60 frames, not 4:3",
    "itop-depth-shape": "`data` (N, W)",
    "itop-mask-size": "`segmentation` one row smaller than `data`",
    "itop-joints-shape": "`real_world_coordinates` (N, 14, 3)",
    "itop-depth-negative": "`data` negative",
    "itop-depth-millimetres": "`data` in millimetres (values > 65.535)",
    "itop-mask-all-one": "`segmentation` >= 0 on every pixel",
    "itop-depth-nan-inf": "`data` NaN and inf in patches",
    "itop-depth-all-nan": "`data` NaN everywhere",
    "itop-mask-all-zero": "`segmentation` -1 everywhere",
    "eval-missing": "no such file",
    "eval-truncated": "1.3 records",
    "eval-misaligned": "record 1 with another magic number",
    "eval-points-all-nan": "point images NaN everywhere",
    "eval-points-all-zero": "point images 0 everywhere",
    "eval-points-nan-inf": "point images NaN and inf in patches",
    "bag-missing": "no such file",
    "bag-garbage": "100 zero bytes named `.bag`",
    "mkv-garbage": "100 zero bytes named `.mkv`",
    "mkv-no-calibration": "Azure Kinect layout without the `calibration.json` attachment",
    "mkv-no-depth": "Azure Kinect layout, COLOR and IR tracks only (depth camera off)",
    "mkv-passive-ir": "Azure Kinect layout in depth mode `PASSIVE_IR` (IR track only)",
    "track-missing": "no such file",
    "track-truncated": "the first half of a valid track",
    "track-joints-dtype": "`joints` int32",
    "track-joints-shape": "`joints` (T, 3, 3)",
    "track-joints-inf": "`joints` infinite",
    "track-joint-names": "`joint_names` in reverse order",
    "track-pickled-object": "`objective` a pickled object array",
    "track-format-version": "`format_version` 2",
    "track-state-value": "`joint_state` 5 everywhere",
    "track-state-dtype": "`joint_state` float32",
    "track-state-shape": "`joint_state` (T, 14)",
    "track-state-alone": "`joint_state` without `joint_confidence`",
    "track-confidence-range": "`joint_confidence` 1.5 everywhere",
    "track-length": "3 frames for a 6-frame sequence",
}


def _message(stderr: str) -> str:
    lines = [s for s in re.split(r"[\r\n]", stderr) if s.strip() and not re.search(r"\|\s*\d+/\d+ \[", s)]
    return " / ".join(lines)


def rows() -> list[str]:
    good = make_sequence("wave", frames=6, seed=0, resolution=(80, 60))
    good320 = make_sequence("wave", frames=3, seed=0, resolution=(320, 240))
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for case in SEQUENCE_CASES:
            d = Path(tmp) / case.id
            (d / "out").mkdir(parents=True)
            path = case.build(d, good, good320) if case.eval320 else case.build(d, good)
            status, _, err = run_cli(["track", path, "-o", d / "out" / "t.npz", "--no-progress"])
            info_status = run_cli(["info", path])[0]
            msg = _message(err).replace("|", "\\|")
            if case.message is None:
                lost = "all frames" if case.lost and len(case.lost) == 6 else (
                    f"frame {', '.join(map(str, case.lost))}" if case.lost else "none")
                msg = f"accepted (not an error): track written, frames lost: {lost}" + (f"; stderr: {msg}" if msg else "")
            out.append(f"| `{case.id}` | {case.reader} | {INPUT[case.id]} | {status} | {info_status} | {msg} |")
        seq = Path(tmp) / "seq.npz"
        save_sequence_npz(good, seq)
        run_cli(["track", seq, "-o", Path(tmp) / "good_track.npz", "--no-progress"])
        for name, build, _ in TRACK_CASES:
            d = Path(tmp) / name
            (d / "out").mkdir(parents=True)
            track = build(d, Path(tmp) / "good_track.npz")
            status, _, err = run_cli(["view", seq, "--track", track, "-o", d / "out" / "v.png"])
            out.append(f"| `{name}` | track (`view --track`) | {INPUT[name]} | {status} | - | "
                       f"{_message(err).replace('|', chr(92) + '|')} |")
    return out


if __name__ == "__main__":
    print("| case | reader | input | `track` exit | `info` exit | message (stderr) |")
    print("|---|---|---|---|---|---|")
    print("\n".join(rows()))
