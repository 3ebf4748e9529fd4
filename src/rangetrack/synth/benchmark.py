"""The fixed, seeded benchmark set of synthetic sequences, split into ``tune/`` and ``test/``.

The tracker is tuned on ``tune/`` only; ``test/`` is for reporting. Each half mixes easy motions
(motion capture walks, waving) with hard ones (fast, inverted, self-occluding), every procedural
motion appears at least once, and each half holds a time-of-flight sequence. ``tune/`` has more
sequences than ``test/`` (more subjects and seeds of its motions), so that tuning sees the spread
of the results.

The multi-person split (:data:`PEOPLE_BENCHMARK`) is written beside them: ``people/`` holds
sequences of two to four people in the four scenarios of :mod:`.people`, ``people_alone/``
each of their people rendered alone (``<name>_p<id>.npz``: the same camera, scene, subject and
motion, nobody else), so a tracker's accuracy on a person among others can be set against its
accuracy on the same motion alone. ``people/manifest.json`` lists them; the single-person
``manifest.json`` and ``tune/``, ``test/`` are what they were without it.

People have mesh bodies (:mod:`.mesh`) by default, the multi-person and RealSense splits too. The
set of ``rangetrack synth --benchmark DIR`` also holds ``test_primitives/``
(:data:`PRIMITIVES_TEST`): the sequences of ``test/`` again with the primitive body (the same
seeds, motions, cameras and scenes, the arrays of ``test/`` as versions before the mesh default
rendered them), for comparison with earlier figures. ``--body primitives`` (:func:`with_body`)
writes the primitive set of those versions instead. The close-range split
(:data:`CLOSE_BENCHMARK`) has primitive bodies: :mod:`.closerange` renders no mesh yet.
"""

from __future__ import annotations

import dataclasses
import json
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ..errors import InputError
from ..io import atomic_path, save_sequence_npz
from .body import Build, Subject
from .generate import DEFAULT_BODY, make_sequence
from .motions import PROCEDURAL, mocap_motions
from .people import plan_people, render_alone, render_people


@dataclass(frozen=True)
class BenchmarkItem:
    """One sequence of the set."""

    split: str
    motion: str
    seed: int
    sensor: str = "kinect"
    resolution: tuple = (320, 240)
    frames: int = 300
    yaw_deg: float = 0.0
    subject: tuple | None = None
    """(height m, girth, leg, arm, shoulder, hip) of the person (:class:`rangetrack.synth.body.Subject`,
    :class:`~rangetrack.synth.body.Build`) instead of the seed's random one."""
    body: str = DEFAULT_BODY
    """The person's surface (:func:`rangetrack.synth.make_sequence`'s ``body``)."""

    def make_subject(self) -> Subject | None:
        """The item's :class:`Subject`, or None for the seed's."""
        if self.subject is None:
            return None
        height, girth, leg, arm, shoulder, hip = self.subject
        return Subject(height=float(height), girth=float(girth), build=Build(leg, arm, shoulder, hip))

    @property
    def name(self) -> str:
        yaw = f"_yaw{self.yaw_deg:+g}" if self.yaw_deg else ""
        return f"{self.motion}_s{self.seed}{yaw}_{self.sensor}"


BENCHMARK: tuple[BenchmarkItem, ...] = (
    BenchmarkItem("tune", "cmu_131_01", 1001),
    BenchmarkItem("tune", "wave", 1002),
    BenchmarkItem("tune", "arms_cross", 1003),
    BenchmarkItem("tune", "turn_sideways", 1004),
    BenchmarkItem("tune", "hand_stand", 1005),
    BenchmarkItem("tune", "tennis_swing", 1006),
    BenchmarkItem("tune", "kick", 1007, sensor="tof", resolution=(176, 144)),
    # more subjects, seeds and sensors of the tuning motions: with 7 sequences, one sequence's
    # chaotic +-0.1 swing between near-identical configurations decided what was "better"
    BenchmarkItem("tune", "cmu_131_01", 1011),
    BenchmarkItem("tune", "arms_cross", 1012),
    BenchmarkItem("tune", "turn_sideways", 1013),
    BenchmarkItem("tune", "hand_stand", 1014, sensor="tof", resolution=(176, 144)),
    BenchmarkItem("tune", "tennis_swing", 1015),
    BenchmarkItem("tune", "kick", 1016),
    BenchmarkItem("tune", "wave", 1017, resolution=(640, 480)),
    BenchmarkItem("tune", "arms_cross", 1018, sensor="tof", resolution=(176, 144)),
    # the facing: full turns, walking away and back, turning round, a backward roll
    BenchmarkItem("tune", "pirouette", 1019),
    BenchmarkItem("tune", "walk_away", 1020),
    BenchmarkItem("tune", "turn_around", 1021, yaw_deg=30.0),
    BenchmarkItem("tune", "back_roll", 1022),
    BenchmarkItem("test", "cmu_131_02", 2001),
    BenchmarkItem("test", "cmu_131_03", 2002),
    BenchmarkItem("test", "wave", 2003),
    BenchmarkItem("test", "bend_forward", 2004),
    BenchmarkItem("test", "sit_floor", 2005),
    BenchmarkItem("test", "cartwheel", 2006),
    BenchmarkItem("test", "kick", 2007),
    BenchmarkItem("test", "tennis_swing", 2008, sensor="tof", resolution=(176, 144)),
)


#: The test split with the primitive body, written to ``test_primitives/`` beside a mesh-body set.
PRIMITIVES_TEST: tuple[BenchmarkItem, ...] = tuple(
    dataclasses.replace(i, split="test_primitives", body="primitives") for i in BENCHMARK if i.split == "test"
)


def with_body(items, body: str) -> tuple[BenchmarkItem, ...]:
    """The items with every person's surface ``body`` ("mesh" or "primitives")."""
    return tuple(dataclasses.replace(i, body=body) for i in items)


#: A quick, small set of the same layout (a bundled mocap walk and a procedural time-of-flight
#: sequence, 30 frames each) for smoke tests of an installation; not for tuning or reporting.
QUICK: tuple[BenchmarkItem, ...] = (
    BenchmarkItem("tune", "cmu_131_01", 9001, frames=30),
    BenchmarkItem("test", "wave", 9002, sensor="tof", resolution=(176, 144), frames=30),
)


@dataclass(frozen=True)
class PeopleItem:
    """One multi-person sequence of the set (:func:`.people.plan_people`)."""

    scenario: str
    n_people: int
    seed: int
    sensor: str = "kinect"
    resolution: tuple = (320, 240)
    frames: int = 240
    body: str = DEFAULT_BODY

    @property
    def name(self) -> str:
        return f"people_{self.scenario}_n{self.n_people}_s{self.seed}_{self.sensor}"


#: The multi-person split: the four scenarios, 2 to 4 people, both sensors, 150-270 frames, 10 sequences.
PEOPLE_BENCHMARK: tuple[PeopleItem, ...] = (
    PeopleItem("side_by_side", 2, 3001),
    PeopleItem("side_by_side", 4, 3002, frames=150),
    PeopleItem("crossing", 2, 3003),
    PeopleItem("crossing", 3, 3004, sensor="tof", resolution=(176, 144)),
    PeopleItem("passing_behind", 2, 3012),  # (3005 starts with the walker behind the one standing)
    PeopleItem("passing_behind", 3, 3006),
    PeopleItem("enter_leave", 2, 3007, frames=270),
    PeopleItem("enter_leave", 2, 3008, sensor="tof", resolution=(176, 144), frames=270),
    # more re-entries: one per enter_leave sequence
    PeopleItem("enter_leave", 3, 3009, frames=270),
    PeopleItem("enter_leave", 2, 3010, frames=270),
)

#: The test split as an Intel RealSense D435 sees it (active stereo at 848x480, docs/synth.md):
#: the same motions, seeds and frame counts, written to ``realsense/`` with its own
#: ``realsense/manifest.json``, to set the tracker's accuracy on stereo depth against Kinect v1's.
REALSENSE_BENCHMARK: tuple[BenchmarkItem, ...] = tuple(
    BenchmarkItem("realsense", i.motion, i.seed, sensor="realsense", resolution=(848, 480), frames=i.frames,
                  yaw_deg=i.yaw_deg, subject=i.subject)  # fmt: skip
    for i in BENCHMARK if i.split == "test"
)
#: The quick set's RealSense sequence: a procedural motion, 30 frames at the D435's 424x240 mode.
REALSENSE_QUICK: tuple[BenchmarkItem, ...] = (
    BenchmarkItem("realsense", "wave", 9004, sensor="realsense", resolution=(424, 240), frames=30),
)

#: The quick set's multi-person sequence: two people side by side, 30 frames.
PEOPLE_QUICK: tuple[PeopleItem, ...] = (PeopleItem("side_by_side", 2, 9003, frames=30),)


@dataclass(frozen=True)
class CloseItem:
    """One close-range sequence of the set (:func:`.closerange.make_close_sequence`)."""

    split: str
    motion: str
    setting: str
    cut: str
    seed: int
    sensor: str = "kinect"
    resolution: tuple | None = (320, 240)
    frames: int = 240
    side: str | None = None
    near_clutter: int = 0
    body: str = "primitives"

    @property
    def name(self) -> str:
        side = "" if self.side is None else f"_{self.side}"
        return f"close_{self.setting}_{self.motion}_{self.cut}{side}_s{self.seed}_{self.sensor}"


#: The close-range split (``close/tune``, ``close/test``): every motion, setting and cut in each
#: part, Kinect v1 at 320x240 and 640x480, time of flight at 176x144 and 320x240, 240 frames each.
CLOSE_BENCHMARK: tuple[CloseItem, ...] = (
    CloseItem("tune", "reach", "desk", "waist", 4001),
    CloseItem("tune", "face", "desk", "chest", 4002),
    CloseItem("tune", "cross_arms", "sofa", "hips", 4003),
    CloseItem("tune", "gesture", "standing", "waist", 4004, resolution=(640, 480)),
    CloseItem("tune", "stretch", "standing", "hips", 4005, sensor="tof", resolution=(176, 144)),
    CloseItem("tune", "desk_work", "desk", "hips", 4006, resolution=(640, 480)),
    CloseItem("tune", "reach", "standing", "chest", 4007, sensor="tof", resolution=(320, 240)),
    CloseItem("tune", "face", "sofa", "waist", 4008),
    CloseItem("tune", "cross_arms", "desk", "chest", 4009, sensor="tof", resolution=(176, 144)),
    CloseItem("tune", "gesture", "sofa", "chest", 4010),
    CloseItem("tune", "desk_work", "desk", "waist", 4011),
    CloseItem("tune", "stretch", "desk", "waist", 4012, resolution=(640, 480)),
    CloseItem("test", "reach", "desk", "hips", 5001),
    CloseItem("test", "reach", "sofa", "waist", 5002, resolution=(640, 480)),
    CloseItem("test", "face", "standing", "hips", 5003),
    CloseItem("test", "cross_arms", "desk", "waist", 5004),
    CloseItem("test", "gesture", "desk", "chest", 5005, sensor="tof", resolution=(176, 144)),
    CloseItem("test", "desk_work", "desk", "chest", 5006, resolution=(640, 480)),
    CloseItem("test", "stretch", "sofa", "hips", 5007),
    CloseItem("test", "cross_arms", "standing", "chest", 5008, resolution=(640, 480)),
    CloseItem("test", "face", "desk", "waist", 5009, sensor="tof", resolution=(320, 240)),
    CloseItem("test", "gesture", "standing", "hips", 5010),
)

#: A second close-range set, more varied (``benchmarks/make_close_varied.py``; not part of
#: ``synth --benchmark``): Kinect v2 at 512x424 and Kinect v1 at 640x480, the image's side edge
#: cutting a shoulder and an arm as well as the lower edge cutting the body, things standing
#: beside the person (a lamp, a plant, a shelf), 150 frames each.
CLOSE_VARIED_BENCHMARK: tuple[CloseItem, ...] = (
    CloseItem("tune", "reach", "desk", "waist", 6001, "kinect-v2", None, 150, "left", 2),
    CloseItem("tune", "face", "sofa", "chest", 6002, "kinect-v2", None, 150, None, 1),
    CloseItem("tune", "gesture", "standing", "hips", 6003, "kinect", (640, 480), 150, "right", 2),
    CloseItem("tune", "desk_work", "desk", "hips", 6004, "kinect-v2", None, 150, "right", 0),
    CloseItem("tune", "cross_arms", "sofa", "waist", 6005, "kinect", (640, 480), 150, None, 3),
    CloseItem("tune", "stretch", "standing", "waist", 6006, "kinect-v2", None, 150, "left", 1),
    CloseItem("test", "reach", "sofa", "hips", 7001, "kinect-v2", None, 150, "right", 2),
    CloseItem("test", "face", "desk", "waist", 7002, "kinect", (640, 480), 150, "left", 1),
    CloseItem("test", "gesture", "desk", "chest", 7003, "kinect-v2", None, 150, None, 3),
    CloseItem("test", "desk_work", "desk", "waist", 7004, "kinect", (640, 480), 150, "left", 2),
    CloseItem("test", "cross_arms", "standing", "chest", 7005, "kinect-v2", None, 150, "right", 0),
    CloseItem("test", "stretch", "sofa", "waist", 7006, "kinect-v2", None, 150, None, 2),
)

#: The quick set's close-range sequence: 20 frames at a desk.
CLOSE_QUICK: tuple[CloseItem, ...] = (CloseItem("test", "reach", "desk", "waist", 9004, frames=20),)


def _make_close(item: CloseItem, out_dir: str) -> dict:
    from .closerange import make_close_sequence  # noqa: PLC0415 - only the close split needs it

    seq = make_close_sequence(item.motion, item.setting, item.cut, frames=item.frames, seed=item.seed,
                              sensor=item.sensor, resolution=item.resolution, side=item.side,
                              near_clutter=item.near_clutter, body=item.body)  # fmt: skip
    rel = f"close/{item.split}/{item.name}.npz"
    save_sequence_npz(seq, Path(out_dir) / rel)
    in_view, visible = seq.extras["joint_in_view"], seq.extras["joint_visible"]
    entry = asdict(item)
    for key in ("side", "near_clutter"):  # (the close split's manifest stays as it was without them)
        if not entry[key]:
            del entry[key]
    if item.body == "primitives":
        del entry["body"]
    entry.update(name=item.name, file=rel, frames=len(seq), resolution=[seq.width, seq.height],
                 subject_height=round(float(seq.extras["subject_height"]), 4),
                 camera_distance=round(float(seq.extras["camera_distance"]), 3),
                 joints_in_view=round(float(in_view.mean()), 4), joints_visible=round(float(visible.mean()), 4))  # fmt: skip
    return entry


def _make_people(item: PeopleItem, out_dir: str) -> dict:
    plan = plan_people(item.scenario, item.n_people, None, item.frames, item.seed, item.sensor, item.resolution,
                       body=item.body)  # fmt: skip
    seq = render_people(plan)
    rel = f"people/{item.name}.npz"
    save_sequence_npz(seq, Path(out_dir) / rel)
    alone = []
    for k, person in enumerate(plan.people):
        single = render_alone(plan, k)
        alone_rel = f"people_alone/{single.name}.npz"
        save_sequence_npz(single, Path(out_dir) / alone_rel)
        alone.append(alone_rel)
    visible = seq.extras["people_visible_px"]
    unoccluded = seq.extras["people_unoccluded_px"]
    absent = unoccluded == 0
    hidden = ~absent & (visible < 0.25 * unoccluded)
    entry = asdict(item)
    entry.update(
        name=item.name, split="people", file=rel, alone=alone, frames=len(seq), resolution=list(item.resolution),
        person_ids=[int(i) for i in seq.person_ids], motions=[p.motion for p in plan.people],
        roles=[p.role for p in plan.people], subject_heights=[round(p.subject.height, 4) for p in plan.people],
        absent_frames=[int(a) for a in absent.sum(axis=0)],
        reentries=[int(np.count_nonzero(np.diff(a.astype(np.int8)) == -1)) for a in absent.T],
        mostly_hidden_frames=[int(h) for h in hidden.sum(axis=0)],
    )  # fmt: skip
    return entry


def _make_one(item: BenchmarkItem, out_dir: str) -> dict:
    seq = make_sequence(item.motion, frames=item.frames, seed=item.seed, sensor=item.sensor,
                        resolution=item.resolution, yaw_deg=item.yaw_deg, subject=item.make_subject(),
                        body=item.body)  # fmt: skip
    rel = f"{item.split}/{item.name}.npz"
    save_sequence_npz(seq, Path(out_dir) / rel)
    entry = asdict(item)
    if not item.yaw_deg:
        del entry["yaw_deg"]  # the manifest of sets without turned motions stays as it was
    if item.subject is None:
        del entry["subject"]
    else:
        entry["subject"] = dict(zip(("height", "girth", "leg", "arm", "shoulder", "hip"), item.subject))
    procedural = PROCEDURAL.get(item.motion)
    entry.update(name=item.name, file=rel, frames=len(seq), resolution=list(item.resolution),
                 kind="procedural" if procedural else "mocap",
                 difficulty=procedural.difficulty if procedural else "easy",
                 subject_height=round(float(seq.extras["subject_height"]), 4))  # fmt: skip
    return entry


def write_benchmark(out_dir: str | os.PathLike, workers: int = 2, items=BENCHMARK, people=(),
                    progress: bool = True, realsense=(), close=()) -> list[dict]:  # fmt: skip
    """Render the benchmark set into ``out_dir``/{tune,test}/ with ``out_dir``/manifest.json.

    Parameters
    ----------
    out_dir : folder (created)
    workers : int, processes (1 renders in this process)
    items : the set, default :data:`BENCHMARK` (:data:`QUICK` is a small one; ``rangetrack synth
        --benchmark DIR`` writes :data:`BENCHMARK` and :data:`PRIMITIVES_TEST`, ``--body primitives``
        ``with_body(BENCHMARK, "primitives")``)
    people : multi-person items (:data:`PEOPLE_BENCHMARK`, :data:`PEOPLE_QUICK`), written to
        ``out_dir``/people/ and ``out_dir``/people_alone/ with ``out_dir``/people/manifest.json;
        default none
    close : close-range items (:data:`CLOSE_BENCHMARK`, :data:`CLOSE_QUICK`), written to
        ``out_dir``/close/{tune,test}/ with ``out_dir``/close/manifest.json; default none
    progress : bool, show a progress bar on stderr
    realsense : single-person items of one more split (:data:`REALSENSE_BENCHMARK`: "realsense"),
        written to ``out_dir``/SPLIT/ with ``out_dir``/SPLIT/manifest.json; default none

    Returns
    -------
    manifest : list of dict, one per sequence (name, split, motion, kind, difficulty, seed, sensor,
        resolution, frames, subject_height in metres, file relative to ``out_dir``), then one per
        multi-person sequence (split "people": scenario, n_people, seed, sensor, resolution,
        frames, file, alone files, person_ids, motions, roles, subject_heights, and per person
        absent_frames, reentries, mostly_hidden_frames: under a quarter of its pixels in sight),
        then one per close-range sequence (split "tune" or "test" of close/: motion, setting, cut,
        seed, sensor, resolution, frames, file, subject_height, camera_distance in metres, and the
        fractions of (frame, joint) pairs in view and visible)
    """
    missing = sorted({i.motion for i in items if i.motion.startswith("cmu_")} - set(mocap_motions()))
    if missing:
        raise InputError("--benchmark", f"motion capture files for {', '.join(missing)} not found, "
                         "expected them bundled with rangetrack or in $RANGETRACK_MOCAP_DIR")  # fmt: skip
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    entries, people_entries, close_entries = [], [], []
    realsense_entries: list[dict] = []
    jobs = [(_make_one, item, entries) for item in items] + [(_make_people, item, people_entries) for item in people]
    jobs += [(_make_one, item, realsense_entries) for item in realsense]
    jobs += [(_make_close, item, close_entries) for item in close]
    bar = tqdm(total=len(jobs), desc="benchmark set", unit="seq", disable=not progress)
    if workers <= 1:
        for make, item, into in jobs:
            into.append(make(item, str(out)))
            bar.update()
    else:
        # forkserver, not fork: a forked child of a process that ran OpenCV's threads can hang
        with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("forkserver")) as pool:
            # the multi-person sequences first: each is several renderings, the longest jobs
            first = len(items) + len(people)  # the multi-person ones, then the 848x480 RealSense ones
            futures = {pool.submit(make, item, str(out)): into
                       for make, item, into in jobs[len(items):first] + jobs[first:] + jobs[:len(items)]}  # fmt: skip
            for f in as_completed(futures):
                futures[f].append(f.result())
                bar.update()
    bar.close()
    _sort_like(entries, items)
    if items or not (people or close or realsense):  # a run of the other splits only leaves the main manifest alone
        _write_manifest(out / "manifest.json", "rangetrack.synth", entries)
    if people:
        _write_manifest(out / "people" / "manifest.json", "rangetrack.synth.people", _sort_like(people_entries, people))
    if realsense:
        _write_manifest(out / realsense[0].split / "manifest.json", "rangetrack.synth",
                        _sort_like(realsense_entries, realsense))  # fmt: skip
    if close:
        _write_manifest(out / "close" / "manifest.json", "rangetrack.synth.closerange", _sort_like(close_entries, close))
    return entries + people_entries + realsense_entries + close_entries


def _sort_like(entries: list[dict], items) -> list[dict]:
    """``entries`` (manifest rows, written as their jobs finished) sorted in place into the order
    of ``items``, and returned."""
    order = {item.name: k for k, item in enumerate(items)}
    entries.sort(key=lambda e: order[e["name"]])
    return entries


def _write_manifest(path: Path, generator: str, entries: list[dict]) -> None:
    """One split's ``manifest.json`` (atomically): its generator and its sequences' rows."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps({"generator": generator, "sequences": entries}, indent=1) + "\n")
