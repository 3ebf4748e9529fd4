"""Arguments shared by ``rangetrack track`` and ``rangetrack eval``: the variant and the switches."""

from __future__ import annotations

from ..tracker import TrackerConfig

SWITCHES = (
    ("zsurface", "Z-surface (free-space) constraint"),
    ("silhouette", "silhouette constraint"),
    ("jumps", "jump proposals (the library's and the limb proposals)"),
    ("limb_proposals", "data-driven limb proposals (the library's jumps stay on)"),
    ("self_collision", "self-collision constraint"),
)


def add_tracker_arguments(p) -> None:
    """Add ``--variant`` and the ``--no-<switch>`` flags to a parser."""
    p.add_argument("--variant", choices=("full", "aicp"), default="full",
                   help="full: ray-constrained ICP (default); aicp: the articulated-ICP baseline")
    for name, what in SWITCHES:
        p.add_argument(f"--no-{name.replace('_', '-')}", dest=f"no_{name}", action="store_true", help=f"turn off the {what}")


def config_from_args(args) -> TrackerConfig:
    """The configuration the arguments ask for: the variant's preset, then the switches."""
    cfg = TrackerConfig.preset(args.variant)
    off = {name: False for name, _ in SWITCHES if getattr(args, f"no_{name}")}
    return cfg.with_(**off) if off else cfg


def variant_label(args) -> str:
    """``full``, ``aicp``, or the variant followed by the switches turned off (``full-no-jumps``)."""
    off = [name.replace("_", "-") for name, _ in SWITCHES if getattr(args, f"no_{name}")]
    return "-no-".join([args.variant] + off) if off else args.variant
