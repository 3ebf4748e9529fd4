"""Track loss and recovery: frames until the per-frame accuracy is back at 0.9 or above.

Usage: ``python benchmarks/bench_recovery.py [--resolution 320x240] [--seeds 3] [--json OUT]
[--set FIELD=VALUE ...]``

Scenarios (built by ``tests/reliability/scenarios.py`` from rendered sequences):

* ``body``: the whole person removed (empty scene, empty mask) for one second, then back;
* ``arm``: the raised arm cut out of depth and mask for one second, then back;
* ``turn``: the ``turn_sideways`` motion, an arm hidden behind the body while the person is
  side-on (the frames found from the ground truth and the depth);
* ``leave``: the person gone for one second, then back elsewhere (moved sideways by 30% of the
  image width, or as far as the image allows).

For each, ``recovery`` is the frames from the return to the first frame at >= 0.9 accuracy over
the 15 joints, ``base`` the same count on the unmodified sequence (the tracker's own level
there; "-" = never within the sequence), and ``after`` the mean accuracy from the return on.
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the scenarios live beside their tests

from _fields import parse_resolution, parse_set  # noqa: E402  (benchmarks/_fields.py, beside this script)
from rangetrack.synth import make_sequence  # noqa: E402
from rangetrack.tracker import TrackerConfig, track_sequence  # noqa: E402
from tests.reliability.scenarios import (  # noqa: E402
    arm_hidden, hide_arm, hide_body, intervals, leave_and_return, per_frame_accuracy, raised_arm, recovery_frames,
)

MOTIONS = ("wave", "arms_cross", "kick", "bend_forward", "tennis_swing")
START, GAP = 30, 30  # hidden from 1 s to 2 s
FRAMES = 120


def _row(scenario, name, acc, acc0, back):
    return {
        "scenario": scenario,
        "sequence": name,
        "back_at": int(back),
        "recovery": recovery_frames(acc, back),
        "base": recovery_frames(acc0, back),
        "after": float(np.mean(acc[back:])),
        "base_after": float(np.mean(acc0[back:])),
    }


def measure(resolution, seeds, cfg, body: str = "mesh") -> list[dict]:
    rows = []
    for motion in MOTIONS:
        for seed in range(seeds):
            seq = make_sequence(motion, frames=FRAMES, seed=seed, resolution=resolution, body=body)
            acc0 = per_frame_accuracy(track_sequence(seq, cfg).joints, seq.joints)
            back = START + GAP
            hidden = hide_body(seq, START, GAP)
            rows.append(_row("body", seq.name, per_frame_accuracy(track_sequence(hidden, cfg).joints, seq.joints),
                             acc0, back))
            arm = hide_arm(seq, raised_arm(seq), START, GAP)
            rows.append(_row("arm", seq.name, per_frame_accuracy(track_sequence(arm, cfg).joints, seq.joints),
                             acc0, back))
            moved, shift = leave_and_return(seq, START, GAP)
            # against the moved ground truth; the base is the unmodified sequence at the same frames
            acc_moved = per_frame_accuracy(track_sequence(moved, cfg).joints, moved.joints)
            rows.append(_row("leave", f"{seq.name} ({shift:+.2f} m)", acc_moved, acc0, back))
            print(*(f"{r['scenario']:5s} {r['sequence']:34s} recovery {r['recovery']!s:>4} base {r['base']!s:>4} "
                    f"after {r['after']:.3f} (base {r['base_after']:.3f})" for r in rows[-3:]), sep="\n", flush=True)
    for seed in range(seeds):
        seq = make_sequence("turn_sideways", frames=240, seed=seed, resolution=resolution, body=body)
        acc = per_frame_accuracy(track_sequence(seq, cfg).joints, seq.joints)
        for side in ("left", "right"):
            for a, b in intervals(arm_hidden(seq, side), min_length=3, max_gap=15):
                if b >= len(seq):
                    continue
                row = _row("turn", f"{seq.name} {side} {a}-{b}", acc, acc, b)
                row["during"] = float(np.min(acc[a:b]))
                rows.append(row)
                print(f"turn  {row['sequence']:34s} recovery {row['recovery']!s:>4} min during {row['during']:.3f} "
                      f"after {row['after']:.3f}", flush=True)
    return rows


def summary(rows) -> dict:
    out = {}
    for scenario in ("body", "arm", "leave", "turn"):
        sel = [r for r in rows if r["scenario"] == scenario]
        # only where the tracker reaches 0.9 on the unmodified sequence after the same frame
        fair = [r for r in sel if r["base"] is not None]
        rec = [r["recovery"] for r in fair if r["recovery"] is not None]
        out[scenario] = {
            "cases": len(sel),
            "comparable": len(fair),
            "never": len(fair) - len(rec),
            "median": float(np.median(rec)) if rec else None,
            "max": int(max(rec)) if rec else None,
            "mean_after": float(np.mean([r["after"] for r in sel])) if sel else None,
            "mean_base_after": float(np.mean([r["base_after"] for r in sel])) if sel else None,
        }
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolution", default="320x240", help="WxH of the rendered sequences")
    ap.add_argument("--seeds", type=int, default=3, help="seeds per motion")
    ap.add_argument("--body", choices=("mesh", "primitives"), default="mesh",
                    help="the person's surface (default mesh, as synth's; primitives: what the figures measured before it were)")
    ap.add_argument("--json", help="also write the rows and the summary to this file")
    ap.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE",
                    help="change fields of the full preset (values as Python literals)")
    args = ap.parse_args()
    w, h = parse_resolution(args.resolution)
    changes = parse_set(args.set)
    rows = measure((w, h), args.seeds, TrackerConfig.preset("full").with_(**changes), args.body)
    s = summary(rows)
    print("\nscenario  cases  comparable  never  median  max  mean acc after (unmodified)")
    for k, v in s.items():
        print(f"{k:8s} {v['cases']:6d} {v['comparable']:11d} {v['never']:6d} {v['median']!s:>7} {v['max']!s:>4}  "
              f"{v['mean_after']:.3f} ({v['mean_base_after']:.3f})")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps({"resolution": [w, h], "rows": rows, "summary": s}, indent=1))


if __name__ == "__main__":
    main()
