"""Arguments shared by ``rangetrack track`` and ``rangetrack eval``: the variant and the switches."""

from __future__ import annotations

import argparse

from ..detector import Detector
from ..errors import InputError
from ..tracker import TrackerConfig
from ..tracker.config import PRESETS
from ..tracker.tracker import detector_model

#: ``--variant`` of track and eval: the tracker's presets and the body-part detector alone.
VARIANTS = (*PRESETS, "detector")

SWITCHES = (
    ("zsurface", "Z-surface (free-space) constraint"),
    ("silhouette", "silhouette constraint"),
    ("jumps", "jump proposals (the library's and the limb proposals)"),
    ("limb_proposals", "data-driven limb proposals (the library's jumps stay on)"),
    ("self_collision", "self-collision constraint"),
)


def add_tracker_arguments(p) -> None:
    """Add ``--variant`` and the ``--no-<switch>`` flags to a parser."""
    p.add_argument("--variant", choices=VARIANTS, default="full",
                   help="full: ray-constrained ICP (default); aicp: the articulated-ICP baseline; detector: the "
                        "body-part detector alone, frame by frame, without tracking (each joint's most confident "
                        "detection)")
    p.add_argument("--detector", metavar="MODEL|none", default=None,
                   help="the body-part detector's model file (default: the one shipped with rangetrack); none: "
                        "track without the detector")
    for name, what in SWITCHES:
        p.add_argument(f"--no-{name.replace('_', '-')}", dest=f"no_{name}", action="store_true", help=f"turn off the {what}")
    p.add_argument("--shape-adaptation", action=argparse.BooleanOptionalAction, default=None,
                   help="estimate the person's bone lengths while tracking and hold the links to them (default off: "
                        "it made two tune sequences worse, docs/tracker.md); --no-shape-adaptation: the prototype body "
                        "times h")
    add_upper_body_argument(p)
    p.add_argument("--acquisition-rounds", type=rounds_arg, default=0, metavar="N",
                   help="rounds of the jump library when the person is (re-)acquired (default 0; 2 finds people "
                        "caught mid-motion better, at about 27 ms per acquisition: see docs/tracker.md)")


def add_upper_body_argument(p) -> None:
    """``--upper-body``: the seated mode (``TrackerConfig.upper_body``)."""
    p.add_argument("--upper-body", action="store_true",
                   help="the legs are never seen (a desk, a sofa, a camera at chest height): acquire the person as "
                        "cut off, fit no leg to the depth, mark knees and feet inferred, like the Kinect SDK's seated "
                        "mode (default: automatic, docs/tracker.md)")


def rounds_arg(text: str) -> int:
    """``--acquisition-rounds``: a whole number, 0 or more."""
    try:
        n = int(text)
    except ValueError:
        n = -1
    if n < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number of rounds, 0 or more, got {text!r}")
    return n


def config_from_args(args) -> TrackerConfig:
    """The configuration the arguments ask for: the variant's preset, then the switches; a
    ``--detector`` model file is read here, so that a bad one is refused before any work."""
    cfg = TrackerConfig.preset("full" if args.variant == "detector" else args.variant)
    changes = {name: False for name, _ in SWITCHES if getattr(args, f"no_{name}")}
    if args.detector is not None and args.detector.lower() == "none":
        if args.variant == "detector":
            raise InputError("--detector", "none, expected a model file (or the default) for --variant detector")
        changes["detections"] = False
    elif args.detector is not None:
        detector_model(args.detector)  # (read once: the tracker takes it from the same cache)
        changes["detector_model"] = args.detector
    if args.acquisition_rounds:
        changes["acquisition_rounds"] = args.acquisition_rounds
    if getattr(args, "shape_adaptation", None) is not None:
        changes["shape_adaptation"] = args.shape_adaptation
    if getattr(args, "upper_body", False):
        changes["upper_body"] = True
    return cfg.with_(**changes) if changes else cfg


def detector_from_args(args, intrinsics) -> Detector:
    """The detector of ``--detector`` (default the shipped model) for images of ``intrinsics``."""
    return Detector(detector_model(args.detector), intrinsics)


def variant_label(args) -> str:
    """``full``, ``aicp``, or the variant followed by the switches turned off (``full-no-jumps``), and
    ``-shape-adaptation`` when that (off by default) is turned on."""
    off = [name.replace("_", "-") for name, _ in SWITCHES if getattr(args, f"no_{name}")]
    if args.variant != "detector" and args.detector is not None and args.detector.lower() == "none":
        off.append("detector")
    shape = getattr(args, "shape_adaptation", None)
    if shape is False and TrackerConfig.shape_adaptation:
        off.append("shape-adaptation")
    label = "-no-".join([args.variant] + off) if off else args.variant
    label = label + "-shape-adaptation" if shape and not TrackerConfig.shape_adaptation else label
    return label + "-upper-body" if getattr(args, "upper_body", False) else label


def people_arg(text: str) -> int | None:
    """``--people N|auto``: a whole number of people, 1 or more, or ``auto`` (None: any number)."""
    if text.strip().lower() == "auto":
        return None
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected a number of people (1 or more) or auto, got {text!r}")
    return n


def add_people_argument(p) -> None:
    """Add ``--people N|auto`` (default 1: the single-person tracker, unchanged)."""
    p.add_argument("--people", type=people_arg, default=1, metavar="N|auto",
                   help="track up to N people at once, each with a stable id (auto: any number); default 1, the "
                        "single-person tracker (docs/people.md)")
