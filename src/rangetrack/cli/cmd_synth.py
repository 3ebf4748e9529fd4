"""``rangetrack synth``: render synthetic depth sequences with ground truth."""

from __future__ import annotations

import time
from pathlib import Path

from ..errors import InputError
from ._common import add_jobs, add_output, declare_io, jobs_from_args, say
from ._help import examples
from ._progress import show_progress


def register(sub) -> None:
    p = sub.add_parser(
        "synth",
        help="render a synthetic depth sequence with ground truth (or the benchmark set)",
        description="Render a synthetic depth sequence (procedural motion or BVH motion capture) "
        "as a Kinect v1, time-of-flight or RealSense (active stereo) sensor sees it, with ground-truth joints and "
        "masks. With "
        "--people N, N people (2-4) in one scene, each with its own subject, motion, ground truth and "
        "exact mask (docs/synth.md, the file's people keys in docs/FORMAT.md).",
        epilog=examples("rangetrack synth --list", "rangetrack synth --motion wave --frames 60 -o wave.npz",
                        "rangetrack synth --people 2 --scenario crossing --frames 240 -o crossing.npz",
                        "rangetrack synth --people 3 --scenario side_by_side --motion wave,kick,arms_cross "
                        "-o three.npz",
                        "rangetrack synth --benchmark out/bench"),
    )
    what = p.add_mutually_exclusive_group()
    what.add_argument("--motion", metavar="NAME", help="a motion of --list (with --people: one per person, "
                      "comma-separated, e.g. cmu_131_01,cmu_131_02 for the two walkers of --scenario crossing)")
    what.add_argument("--bvh", metavar="FILE", help="a BVH motion capture file (y up, metres)")
    what.add_argument("--list", action="store_true", help="list the motions and exit")
    what.add_argument("--benchmark", metavar="DIR", help="write the fixed benchmark set into DIR/{tune,test} (and "
                      "the test split with primitive bodies into DIR/test_primitives), "
                      "the multi-person split into DIR/{people,people_alone}, the test split as a RealSense "
                      "D435 sees it into DIR/realsense and the close-range split into DIR/close/{tune,test}")
    # Numbers are parsed here, not by argparse, so a bad value is a one-line InputError.
    p.add_argument("--frames", metavar="N", help="number of frames (default 300; 240 with --people; a motion "
                   "capture clip may be shorter: it is not looped)")
    p.add_argument("--seed", help="random seed: subject, camera, scene, noise (default 0)")
    p.add_argument("--sensor", help="kinect, tof, kinect-v2 (time of flight), realsense (a D435: active stereo) "
                   "or realsense-d455 (default kinect; docs/synth.md)")
    p.add_argument("--resolution", metavar="WxH", help="image size (default 320x240 kinect, 176x144 tof, 512x424 "
                   "kinect-v2, "
                   "848x480 realsense, which also takes 640x480 and its other depth modes)")
    p.add_argument("--filters", metavar="LIST", help="realsense: the SDK's post-processing filters, "
                   "comma-separated: spatial, temporal (default none, as a .bag records the depth)")
    p.add_argument("--people", metavar="N", help="render N people (2-4) in one scene, in --scenario")
    p.add_argument("--scenario", metavar="NAME", help="with --people: side_by_side (default), crossing, "
                   "passing_behind or enter_leave (see --list)")
    p.add_argument("--body", choices=("mesh", "primitives"), default="mesh",
                   help="the person's surface: the skinned MakeHuman mesh (default) or the ellipsoids and cones of "
                   "earlier versions (also with --people); with --benchmark, mesh renders the set with mesh bodies "
                   "and keeps the test split with primitive ones in test_primitives/, primitives the primitive set "
                   "of earlier versions (the close-range split follows --body too)")
    add_jobs(p, "processes for --benchmark (default 2)", default="2")
    p.add_argument("--only", choices=("single", "people", "realsense", "close"), help="with --benchmark: only "
                   "this split (single: tune/ and test/; people: people/ and people_alone/; realsense: realsense/; "
                   "close: the close-range close/tune/ and close/test/); the other splits' files and manifests "
                   "are left alone")
    p.add_argument("--quick", action="store_true", help="with --benchmark: a small set instead (2 sequences "
                   "of 30 frames, in seconds) to check an installation; not for tuning or reporting")
    add_output(p, "OUT.npz", "sequence file to write", required=False)
    declare_io(p, reads={"bvh": "--bvh"}, writes={"output": "-o", "benchmark": "--benchmark"})
    p.set_defaults(func=run)


def _int(name: str, text: str, minimum: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise InputError(name, f"'{text}', expected an integer") from None
    if value < minimum:
        raise InputError(name, f"{value}, expected at least {minimum}")
    return value


def _resolution(text: str | None, sensor: str) -> tuple[int, int] | None:
    if text is None:
        return (320, 240) if sensor == "kinect" else None
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.isdigit() for p in parts):
        raise InputError("--resolution", f"'{text}', expected WxH such as 320x240")
    return int(parts[0]), int(parts[1])


def run(args) -> int:
    from ..synth.motions import PROCEDURAL, mocap_motions

    if args.list or args.benchmark:
        given = [f"--{k}" for k in ("frames", "seed", "sensor", "resolution", "people", "scenario", "filters")
                 if getattr(args, k) is not None]  # fmt: skip
        given += ["-o"] if args.output else []
        if given:
            what = "--list" if args.list else "--benchmark"
            raise InputError(given[0], f"does not apply to {what}, which has its own fixed settings")
    if args.quick and not args.benchmark:
        raise InputError("--quick", "applies to --benchmark DIR only")
    if args.only and not args.benchmark:
        raise InputError("--only", "applies to --benchmark DIR only")
    if args.list:
        for name, m in PROCEDURAL.items():
            print(f"{name}\tprocedural\t{m.difficulty}\t{m.description}")
        for name, path in mocap_motions().items():
            print(f"{name}\tmocap\t\t{path}")
        from ..synth.people import SCENARIOS

        for name, description in SCENARIOS.items():
            print(f"{name}\tscenario (--people)\t\t{description}")
        return 0
    if args.benchmark:
        from ..synth import benchmark as b

        def chosen(split: str, full, quick):
            return () if args.only not in (None, split) else quick if args.quick else full

        items = b.with_body(chosen("single", b.BENCHMARK, b.QUICK), args.body)
        if args.body == "mesh" and not args.quick and args.only in (None, "single"):
            items = items + b.PRIMITIVES_TEST
        close_items = b.with_body(chosen("close", b.CLOSE_BENCHMARK, b.CLOSE_QUICK), args.body)
        start = time.perf_counter()
        written = b.write_benchmark(args.benchmark, workers=jobs_from_args(args), items=items,
                                    people=b.with_body(chosen("people", b.PEOPLE_BENCHMARK, b.PEOPLE_QUICK), args.body),
                                    progress=show_progress(args),
                                    realsense=b.with_body(chosen("realsense", b.REALSENSE_BENCHMARK, b.REALSENSE_QUICK),
                                                          args.body),
                                    close=close_items)  # fmt: skip
        elapsed = time.perf_counter() - start
        close = written[len(written) - len(close_items):]
        written = written[: len(written) - len(close_items)]
        realsense = [e for e in written if e["split"] == "realsense"]
        entries = [e for e in written if e["split"] not in ("people", "realsense")]
        people = [e for e in written if e["split"] == "people"]
        size = sum(f.stat().st_size for f in Path(args.benchmark).rglob("*.npz"))
        frames = sum(e["frames"] for e in entries)
        if entries or args.only is None:
            say(args, f"{args.benchmark}: {len(entries)} sequences, {frames} frames, {size / 1e6:.1f} MB "
                  f"in {elapsed:.1f} s; manifest {Path(args.benchmark) / 'manifest.json'}")  # fmt: skip
        if people:
            say(args, f"{Path(args.benchmark) / 'people'}: {len(people)} sequences of several people, "
                  f"{sum(e['frames'] for e in people)} frames, and their {sum(len(e['alone']) for e in people)} "
                  f"people alone in {Path(args.benchmark) / 'people_alone'}; manifest "
                  f"{Path(args.benchmark) / 'people' / 'manifest.json'}")  # fmt: skip
        if realsense:
            print(f"{Path(args.benchmark) / 'realsense'}: {len(realsense)} sequences as a RealSense D435 sees them, "
                  f"{sum(e['frames'] for e in realsense)} frames; manifest "
                  f"{Path(args.benchmark) / 'realsense' / 'manifest.json'}")  # fmt: skip
        if close:
            print(f"{Path(args.benchmark) / 'close'}: {len(close)} close-range sequences "
                  f"({sum(e['split'] == 'tune' for e in close)} tune, {sum(e['split'] == 'test' for e in close)} test), "
                  f"{sum(e['frames'] for e in close)} frames in {elapsed:.1f} s; manifest "
                  f"{Path(args.benchmark) / 'close' / 'manifest.json'}")  # fmt: skip
        return 0
    if args.scenario is not None and args.people is None:
        raise InputError("--scenario", "applies to --people N only")
    if args.people is not None:
        return _run_people(args)
    if not args.motion and not args.bvh:
        raise InputError("synth", "nothing to do, expected --motion NAME, --bvh FILE, --people N, --list or "
                         "--benchmark DIR")  # fmt: skip
    if not args.output:
        raise InputError("-o", "no output file, expected -o OUT.npz")
    if not args.output.lower().endswith(".npz"):
        raise InputError(args.output, "output must be a .npz sequence file")
    frames = _int("--frames", args.frames or "300", 1)
    seed = _int("--seed", args.seed or "0", 0)
    sensor = args.sensor or "kinect"
    resolution = _resolution(args.resolution, sensor)

    from ..io import save_sequence_npz
    from ..synth import make_sequence

    filters = _filters(args.filters, sensor)
    seq = make_sequence(args.motion, frames=frames, seed=seed, sensor=sensor, resolution=resolution,
                        bvh=args.bvh, progress=show_progress(args), body=args.body)  # fmt: skip
    if filters:
        from ..synth.sensors import make_sensor, realsense_filters

        seq.depth_mm = realsense_filters(seq.depth_mm, make_sensor(sensor, resolution), spatial="spatial" in filters,
                                         temporal="temporal" in filters)  # fmt: skip
        seq.mask &= seq.depth_mm > 0
    save_sequence_npz(seq, args.output)
    short = f"; the clip ends there, {frames} asked for" if len(seq) < frames else ""
    say(args, f"{args.output}: {len(seq)} frames {seq.width}x{seq.height} ({seq.name}{short})")
    return 0


def _filters(text: str | None, sensor: str) -> set[str]:
    """``--filters``: the RealSense filters asked for (only with a realsense sensor)."""
    if text is None:
        return set()
    if not sensor.startswith("realsense"):
        raise InputError("--filters", f"applies to --sensor realsense only, not {sensor}")
    names = {t.strip() for t in text.split(",") if t.strip()}
    unknown = sorted(names - {"spatial", "temporal"})
    if unknown or not names:
        raise InputError("--filters", f"'{text}', expected spatial, temporal or spatial,temporal")
    return names


def _output(args) -> str:
    if not args.output:
        raise InputError("-o", "no output file, expected -o OUT.npz")
    if not args.output.lower().endswith(".npz"):
        raise InputError(args.output, "output must be a .npz sequence file")
    return args.output


def _run_people(args) -> int:
    """``--people N``: several people in one scene."""
    if args.bvh:
        raise InputError("--bvh", "does not apply to --people, expected --motion NAME,NAME,... or none")
    if args.filters:
        raise InputError("--filters", "does not apply to --people")
    n = _int("--people", args.people, 2)
    output = _output(args)
    frames = _int("--frames", args.frames or "240", 1)
    seed = _int("--seed", args.seed or "0", 0)
    sensor = args.sensor or "kinect"
    resolution = _resolution(args.resolution, sensor)
    motions = [m.strip() for m in args.motion.split(",")] if args.motion else None

    from ..io import save_sequence_npz
    from ..synth.people import plan_people, render_people

    plan = plan_people(args.scenario or "side_by_side", n, motions, frames, seed, sensor, resolution, body=args.body)
    seq = render_people(plan, progress=show_progress(args))
    save_sequence_npz(seq, output)
    who = ", ".join(f"{p.person_id}: {p.motion}" for p in plan.people)
    say(args, f"{output}: {len(seq)} frames {seq.width}x{seq.height}, {seq.n_people} people ({who}) ({seq.name})")
    return 0
