"""``rangetrack train-detector``: train the body-part detector on rendered frames."""

from __future__ import annotations

import time

from ..errors import InputError
from ._common import add_jobs, add_output, declare_io, jobs_from_args, say
from ._progress import show_progress
from ._help import examples
from .cmd_synth import _int

DEFAULT_FRAMES = 45000


def register(sub) -> None:
    p = sub.add_parser(
        "train-detector",
        help="train the body-part detector (a depth forest with joint votes) on rendered frames",
        description="Render labelled synthetic frames, fit a randomised decision forest over depth-difference "
        "features with scikit-learn (the 'train' extra), learn each leaf's joint votes and write the model "
        "as a plain-array .npz.",
        epilog=examples("rangetrack train-detector -o model.npz",
                        "rangetrack train-detector -o small.npz --frames 3000 --seed 1"),
    )
    add_output(p, "MODEL.npz", "model file to write", aliases=("--out",))
    add_jobs(p, "processes rendering the training frames (default 2)", default="2")
    p.add_argument("--frames", default=str(DEFAULT_FRAMES), help=f"training frames (default {DEFAULT_FRAMES})")
    p.add_argument("--seed", default="0", help="random seed (default 0)")
    p.add_argument("--trees", default=None, help="trees of the forest (default 3)")
    p.add_argument("--depth", default=None, help="maximum tree depth (default 20)")
    p.add_argument("--body", choices=("mesh", "primitives"), default=None,
                   help="the synthetic person's surface: the primitives (default) or the skinned mesh (default "
                   "with --facing)")
    p.add_argument("--away-weight", default=None,
                   help="weight of frames whose person faces away from the camera (default 0.05 with primitive "
                   "bodies, 1 (full weight) with mesh bodies)")
    p.add_argument("--facing", action="store_true",
                   help="train the facing model instead (which way the whole person faces: rangetrack.detector.facing; "
                   "mesh bodies by default)")
    declare_io(p, reads={}, writes={"output": "-o"})
    p.set_defaults(func=run)


def run(args) -> int:
    import dataclasses

    import functools

    from ..detector.train import TrainConfig, dataset_chunk, train_model
    from ..detector.model import save_model

    frames = _int("--frames", args.frames, 1)
    jobs = jobs_from_args(args)
    seed = _int("--seed", args.seed, 0)
    if args.body is None:
        args.body = "mesh" if args.facing else "primitives"
    config = TrainConfig()
    if args.trees is not None:
        config = dataclasses.replace(config, trees=_int("--trees", args.trees, 1))
    if args.depth is not None:
        config = dataclasses.replace(config, depth=_int("--depth", args.depth, 1))
    if args.away_weight is None and args.body == "mesh":
        config = dataclasses.replace(config, away_weight=1.0)
    if args.away_weight is not None:
        try:
            away = float(args.away_weight)
        except ValueError:
            away = -1.0
        if not 0.0 < away <= 1.0:
            raise InputError("--away-weight", f"'{args.away_weight}', expected a number in (0, 1]")
        config = dataclasses.replace(config, away_weight=away)
    if frames < config.trees:
        raise InputError("--frames", f"{frames}, expected at least one frame per tree ({config.trees})")
    try:
        import sklearn  # noqa: F401
    except ImportError:
        raise InputError("train-detector", "scikit-learn is not installed, expected pip install 'rangetrack[train]'") from None
    from ..detector import labels

    from tqdm import tqdm

    if args.facing:
        return _train_facing(args, frames, seed, jobs)
    # chunks of about 250 frames, a whole number per tree, rendered by --jobs worker processes
    n_chunks = config.trees * max(1, round(frames / (250 * config.trees)))
    sizes = tuple(frames // n_chunks + (c < frames % n_chunks) for c in range(n_chunks))
    t0 = time.perf_counter()
    with tqdm(total=frames, desc="training frames", unit="frame", disable=not show_progress(args)) as bar:
        model = train_model(functools.partial(dataset_chunk, sizes=sizes, seed=seed, body=args.body), n_chunks,
                            labels.PART_NAMES, config, seed=seed, meta={"frames_seed": seed, "body": args.body},
                            log=bar.write, workers=jobs,
                            on_chunk=bar.update)  # fmt: skip
    save_model(model, args.output)
    f = model.forest
    say(args, f"{args.output}: {f.n_trees} trees, {f.left.shape[0]} nodes, {f.n_leaves} leaves, "
          f"{frames} frames, trained in {time.perf_counter() - t0:.0f} s")  # fmt: skip
    return 0


def _train_facing(args, frames: int, seed: int, jobs: int) -> int:
    """``--facing``: the facing model (:func:`rangetrack.detector.facing.facing_pixel_set`, then
    :func:`~rangetrack.detector.facing.fit_facing`)."""
    import dataclasses

    from tqdm import tqdm

    from ..detector.facing import FacingTrainConfig, facing_pixel_set, fit_facing
    from ..detector.model import save_model

    cfg = FacingTrainConfig()
    if args.trees is not None:
        cfg = dataclasses.replace(cfg, trees=_int("--trees", args.trees, 1))
    if args.depth is not None:
        cfg = dataclasses.replace(cfg, depth=_int("--depth", args.depth, 1))
    t0 = time.perf_counter()
    with tqdm(total=frames, desc="training frames", unit="frame", disable=not show_progress(args)) as bar:
        pool, features, labels = facing_pixel_set(frames, seed, cfg, workers=jobs, body=args.body,
                                                  on_chunk=bar.update)  # fmt: skip
    if len(labels) == 0:
        raise InputError("--frames", "no training anchors, expected frames showing a person")
    t1 = time.perf_counter()
    model = fit_facing(pool, features, labels, cfg, seed,
                       {"frames": frames, "frames_seed": seed, "body": args.body,
                        "render_seconds": round(t1 - t0, 1)})  # fmt: skip
    model.meta["fit_seconds"] = round(time.perf_counter() - t1, 1)
    save_model(model, args.output)
    f = model.forest
    say(args, f"{args.output}: facing model, {f.n_trees} trees, {f.left.shape[0]} nodes, {len(labels)} anchors of "
              f"{frames} frames, trained in {time.perf_counter() - t0:.0f} s")  # fmt: skip
    return 0
