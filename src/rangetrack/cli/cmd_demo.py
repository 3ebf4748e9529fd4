"""``rangetrack demo``: render the default synthetic sequence, track it, print accuracy and speed,
write a picture and a video of the tracked skeleton over the depth."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from ._common import add_output, declare_io
from ._help import examples
from ._progress import show_progress
from ._smoothing import add_smoothing_args, smoothing_from_args
from ._tracking import people_arg

#: The default sequence: real motion capture, a CMU walk bundled with the package.
DEMO_MOTION = "cmu_131_01"
DEMO_SEED = 0
#: The person's surface in the demo: the skinned mesh, as ``rangetrack synth`` renders by default.
DEMO_BODY = "mesh"
#: Frames of the demo's walk: the clip's last 2 m of approach (``make_sequence``'s ``max_approach_m``).
DEMO_WALK_FRAMES = 101
#: Frames of the multi-person demo by default.
DEMO_PEOPLE_FRAMES = 150


def register(sub) -> None:
    p = sub.add_parser("demo", help="render the default synthetic sequence, track it, print accuracy and fps, "
                       "write a picture and a video of the tracked skeleton",
                       epilog=examples("rangetrack demo", "rangetrack demo --frames 60 -o out/short --quiet",
                                       "rangetrack demo --people 2", "rangetrack demo --smooth one-euro"))
    add_output(p, "DIR", "folder for the files (default out/demo)", required=False, aliases=("--output-dir",),
               default="out/demo")
    p.add_argument("--frames", default=None, metavar="N",
                   help=f"at most N frames (default: the whole walk, {DEMO_WALK_FRAMES} frames: the clip is not "
                        "looped; with --people: 150)")
    p.add_argument("--people", type=people_arg, default=1, metavar="N",
                   help="render N people (2-4; the crossing scenario: two walk across the view, one in front of "
                        "the other) and track them all, each with its id and colour; default 1")
    add_smoothing_args(p)
    declare_io(p, reads={}, writes={"output": "-o"})
    p.set_defaults(func=run)


def run(args) -> int:
    from ..io import save_sequence_npz
    from ..synth import make_sequence
    from ..viz import write_view

    frames = None
    if args.frames is not None:
        try:
            frames = int(args.frames)
        except ValueError:
            raise InputError("--frames", f"'{args.frames}', expected an integer") from None
        if frames < 1:
            raise InputError("--frames", f"{frames}, expected at least 1")
    out = Path(args.output)
    smoothing = smoothing_from_args(args)
    if args.people != 1:
        return _run_people(args, frames or DEMO_PEOPLE_FRAMES, out, smoothing)
    out.mkdir(parents=True, exist_ok=True)
    seq = make_sequence(DEMO_MOTION, frames=frames or 10**6, seed=DEMO_SEED, sensor="kinect", resolution=(320, 240),
                        progress=show_progress(args), body=DEMO_BODY)  # fmt: skip
    seq_path = out / "demo.npz"
    save_sequence_npz(seq, seq_path)
    short = f"; the walk ends there, {frames} asked for" if frames and len(seq) < frames else ""
    print(f"sequence: {seq_path} ({seq.name}: {len(seq)} frames {seq.width}x{seq.height}{short})")
    from ..io import save_track_npz
    from ..tracker import TrackerConfig
    from .cmd_eval import evaluate_sequence, frames_text, mm_text, steadiness_figures

    poses: list = []
    result = evaluate_sequence(seq, TrackerConfig.preset("full"), progress=show_progress(args), poses=poses)
    steady = steadiness_figures(result, seq.joints, smoothing, seq.fps or 30.0)
    track = result["track"]
    save_track_npz(track, out / "demo_track.npz")
    print(f"track:    {out / 'demo_track.npz'} (ray-constrained ICP, variant full)")
    print(f"accuracy: {result['accuracy']:.3f} of joints within 10 cm, mean error {result['mean_error_m'] * 100:.1f} cm")
    print(f"speed:    {result['fps']:.0f} frames/s on one thread")
    jit = steady["jitter"]
    line = (f"jitter:   95th percentile of the joints' second difference {mm_text(jit['p95_mm'])} "
            f"(truth {mm_text(jit['truth_p95_mm'])})")
    if smoothing.enabled:
        line += f", {mm_text(steady['raw']['jitter']['p95_mm'])} before smoothing ({smoothing.method})"
    print(f"{line}, lag {frames_text(steady['lag_frames'])}")
    picture = write_view(seq, out / "demo.png", track, progress=show_progress(args))
    print(f"picture:  {picture}")
    video = write_view(seq, out / "demo.mp4", track, progress=show_progress(args))
    print(f"video:    {video}")
    return 0


#: The multi-person demo: two people walking across the view, one passing in front of the other.
DEMO_PEOPLE_SCENARIO = "crossing"


def _run_people(args, frames: int, out: Path, smoothing) -> int:
    """``demo --people N``: a multi-person synthetic sequence, every person tracked, scored and drawn."""
    from ..io import save_sequence_npz, save_track_npz  # noqa: PLC0415
    from ..synth.people import make_people_sequence  # noqa: PLC0415
    from ..tracker import TrackerConfig  # noqa: PLC0415
    from ..viz import write_view  # noqa: PLC0415
    from .cmd_eval import evaluate_people_sequence  # noqa: PLC0415

    if args.people is None:
        raise InputError("--people", "auto, expected a number of people (2-4) for the demo to render")
    seq = make_people_sequence(DEMO_PEOPLE_SCENARIO, args.people, frames=frames, seed=DEMO_SEED,
                               resolution=(320, 240), progress=show_progress(args), body=DEMO_BODY)  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    seq_path = out / "demo_people.npz"
    save_sequence_npz(seq, seq_path)
    print(f"sequence: {seq_path} ({seq.name}: {len(seq)} frames {seq.width}x{seq.height}, {args.people} people)")
    result = evaluate_people_sequence(seq, TrackerConfig.preset("full"), args.people, progress=show_progress(args),
                                      smoothing=smoothing)
    track = result["track"]
    save_track_npz(track, out / "demo_people_track.npz")
    ids = [] if track.person_ids is None else [int(i) for i in track.person_ids]
    print(f"track:    {out / 'demo_people_track.npz'} (people {ids})")
    per = ", ".join(f"person {pid}: {v['accuracy']:.3f}" for pid, v in result["per_person"].items())
    print(f"accuracy: {result['accuracy']:.3f} of joints within 10 cm ({per})")
    print(f"identity: MOTA {result['mota']:.3f}, IDF1 {result['idf1']:.3f}, {result['idsw']} identity switches")
    print(f"speed:    {result['fps']:.0f} frames/s on one thread ({args.people} people)")
    picture = write_view(seq, out / "demo_people.png", track, progress=show_progress(args), people=True)
    print(f"picture:  {picture}")
    video = write_view(seq, out / "demo_people.mp4", track, progress=show_progress(args), people=True)
    print(f"video:    {video}")
    return 0
