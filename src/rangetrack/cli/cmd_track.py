"""``rangetrack track SEQ -o TRACK.npz``: track a sequence and write the track file."""

from __future__ import annotations

from ..io import open_sequence, write_track
from ..tracker import track_sequence
from ._tracking import add_tracker_arguments, config_from_args


def register(sub) -> None:
    p = sub.add_parser("track", help="track the person in a sequence and write the track (FORMAT.md)")
    p.add_argument("sequence", help="sequence .npz file or any readable recording")
    p.add_argument("-o", "--output", required=True, metavar="TRACK", help="track file (.npz, or any registered format)")
    add_tracker_arguments(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    seq = open_sequence(args.sequence)
    track = track_sequence(seq, config_from_args(args), progress=not args.no_progress)
    write_track(track, args.output, seq)
    return 0
