"""``rangetrack experiments``: the paper's Fig. 4, 5 and 6 on a benchmark set, as a report."""

from __future__ import annotations

import shlex
import time

from ._common import add_jobs, add_output, declare_io, jobs_from_args, say
from ._help import examples
from ._progress import show_progress


def register(sub) -> None:
    p = sub.add_parser(
        "experiments",
        help="regenerate the paper's figures (Fig. 4, 5, 6) on a benchmark set: report.md + results.json",
        description="Run the experiments of section 5 of the paper on a benchmark set (rangetrack synth "
        "--benchmark DIR): accuracy per joint and against the threshold (Fig. 4), run time per stage and "
        "the body-part-detector study (Fig. 5), the model components (Fig. 6), per-sequence tracking "
        "losses and the scaling with resolution and sampled points. Writes OUT/report.md with PNG "
        "figures and OUT/results.json. Accuracy figures are deterministic; timings are taken single-"
        "threaded after the parallel accuracy jobs.",
        epilog=examples("rangetrack synth --benchmark out/bench",
                        "rangetrack experiments --data out/bench -o out/report --quick"),
    )
    p.add_argument("--data", required=True, metavar="DIR", help="benchmark folder (manifest.json, tune/, test/)")
    add_output(p, "OUT", "folder for report.md, its PNGs and results.json", aliases=("--out",))
    p.add_argument("--split", default="test", help="test (default), tune, or test_primitives (the test split "
                   "with primitive bodies)")
    p.add_argument("--quick", action="store_true", help="a reduced run (3 sequences, 50 frames, coarse grids)")
    # Parsed by jobs_from_args, not by argparse, so a bad value is a one-line InputError.
    add_jobs(p, "local worker processes (default: all cores)")
    p.add_argument("--dask", metavar="ADDRESS", help="run the tracking jobs on this dask.distributed scheduler "
                   "(needs the 'dask' extra; the data must be readable at the same path on the workers)")
    declare_io(p, reads={"data": "--data"}, writes={"output": "-o"})
    p.set_defaults(func=run)


def run(args) -> int:
    from ..evaluation.experiments import run_experiments

    n_jobs = jobs_from_args(args)
    # The recorded command holds what decides the numbers; --jobs and --dask only decide where they run.
    command = ["rangetrack", "experiments", "--data", args.data, "-o", args.output, "--split", args.split]
    if args.quick:
        command.append("--quick")
    start = time.perf_counter()
    results = run_experiments(args.data, args.output, split=args.split, quick=args.quick, n_jobs=n_jobs,
                              dask_address=args.dask, command=shlex.join(command), progress=show_progress(args))  # fmt: skip
    head = results["headline"]
    say(args, f"{args.output}/report.md: accuracy full {head['accuracy']['full']:.3f}, aicp {head['accuracy']['aicp']:.3f}; "
          f"{head['fps']['full']:.0f} / {head['fps']['aicp']:.0f} fps on one thread; "
          f"{time.perf_counter() - start:.0f} s")  # fmt: skip
    return 0
