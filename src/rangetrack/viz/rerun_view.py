"""Live 3D view with rerun: the point cloud, the joints and the model's segments, frame by frame.

rerun-sdk is an optional extra (``pip install 'rangetrack[rerun]'``, API of 0.23 and later)
imported only here, only when called. The world frame is the camera frame (x right, y down,
z forward, metres); timelines ``frame`` (index) and ``time`` (seconds) are both set.
"""

from __future__ import annotations

import os
import sys

import numpy as np
from tqdm import tqdm

from ..io import Sequence, Track, atomic_path
from ..joints import BONES, JOINT_NAMES
from .colors import EST_COLOUR, GT_COLOUR, depth_colours, depth_range_mm
from .panel import mean_joint_error_m
from .sideview import foreground_points
from .video import iter_frames

#: Message for a missing extra, as the CLI prints it after ``rangetrack: error: ``.
MISSING_EXTRA = "view --rerun needs the 'rerun' extra: pip install 'rangetrack[rerun]'"
#: Points logged at most per frame.
RERUN_MAX_POINTS = 20000
#: Sizes drawn in the viewer, metres: points, joints, and bones when no capsule radii are given.
POINT_RADIUS_M = 0.005
JOINT_RADIUS_M = 0.025
BONE_RADIUS_M = 0.008


class RerunMissing(ImportError):
    """rerun-sdk is not installed."""


def import_rerun():
    """Import rerun, or raise :class:`RerunMissing` with the install hint."""
    try:
        import rerun
    except ImportError as exc:
        raise RerunMissing(MISSING_EXTRA) from exc
    return rerun


def _bone_strips(joints: np.ndarray):
    """The bones whose two joints are known, as (2, 3) strips, and their indices in BONES."""
    ok = np.all(np.isfinite(joints), axis=1)
    keep = [i for i, (a, b) in enumerate(BONES) if ok[a] and ok[b]]
    return [joints[[BONES[i][0], BONES[i][1]]] for i in keep], keep


def _log_skeleton(rr, entity: str, joints: np.ndarray, colour, radii: np.ndarray | None) -> None:
    ok = np.all(np.isfinite(joints), axis=1)
    rr.log(
        f"{entity}/joints",
        rr.Points3D(joints[ok], radii=JOINT_RADIUS_M, colors=colour,
                    labels=[n for n, k in zip(JOINT_NAMES, ok) if k], show_labels=False),
    )
    strips, keep = _bone_strips(joints)
    rr.log(
        f"{entity}/segments",
        rr.LineStrips3D(strips, radii=BONE_RADIUS_M if radii is None else radii[keep], colors=colour),
    )


def log_to_rerun(
    sequence: Sequence,
    track: Track | None = None,
    frames: slice = slice(None),
    *,
    save: str | os.PathLike | None = None,
    segment_radii_m: np.ndarray | None = None,
) -> None:
    """Log a sequence (and its track) to rerun, frame by frame.

    Each frame logs the depth image under a pinhole camera at the origin, the mask, the
    foreground's back-projected points (coloured as in the depth pictures), the ground-truth
    joints and bones (green), the estimated joints and the model's segments between them
    (orange), and the per-frame mean joint error.

    Parameters
    ----------
    sequence : Sequence
    track : Track or None, with ``len(track) == len(sequence)``
    frames : slice, step 1
    save : path or None
        Write the recording to this ``.rrd`` file (no viewer needed); otherwise spawn a viewer.
    segment_radii_m : ndarray (14,) float or None
        Radius of the capsule on each bone of :data:`rangetrack.joints.BONES` at scale 1,
        metres; multiplied by the track's per-frame scale. Without it segments are thin lines.

    Raises
    ------
    RerunMissing
        If rerun-sdk is not installed.
    """
    rr = import_rerun()
    n = len(sequence)
    if track is not None and len(track) != n:
        raise ValueError(f"track has {len(track)} frames, the sequence {n}")
    indices = range(*frames.indices(n))
    if segment_radii_m is not None:
        segment_radii_m = np.asarray(segment_radii_m, dtype=np.float64).reshape(len(BONES))

    rr.init("rangetrack", spawn=False)
    if save is None:
        rr.spawn()
        _log_frames(rr, sequence, track, indices, segment_radii_m)
        return
    with atomic_path(save) as tmp:
        rr.save(os.fspath(tmp))
        try:
            _log_frames(rr, sequence, track, indices, segment_radii_m)
        finally:
            # Flushes and closes the file before it is renamed into place.
            rr.disconnect()


def _log_frames(rr, sequence: Sequence, track: Track | None, indices: range, segment_radii_m) -> None:
    k = sequence.intrinsics
    rr.log("world", rr.ViewCoordinates.RDF, static=True)
    rr.log(
        "world/camera",
        rr.Pinhole(focal_length=[k.fx, k.fy], principal_point=[k.cx, k.cy],
                   width=sequence.width, height=sequence.height, camera_xyz=rr.ViewCoordinates.RDF),
        static=True,
    )
    for frame in tqdm(iter_frames(sequence, indices), total=len(indices), desc=f"rerun {sequence.name}",
                      unit="frame", file=sys.stderr):
        rr.set_time("frame", sequence=frame.index)
        rr.set_time("time", duration=frame.timestamp_s)
        rr.log("world/camera/depth", rr.DepthImage(frame.depth_mm, meter=1000.0))
        if frame.mask is not None:
            rr.log("world/camera/mask", rr.SegmentationImage(frame.mask.astype(np.uint8)))
        points, d = foreground_points(frame.depth_mm, frame.mask, k, RERUN_MAX_POINTS)
        near, far = depth_range_mm(frame.depth_mm, frame.mask)
        rr.log("world/points", rr.Points3D(points, colors=depth_colours(d, near, far), radii=POINT_RADIUS_M))
        if frame.joints_gt is not None:
            _log_skeleton(rr, "world/ground_truth", np.asarray(frame.joints_gt, float), GT_COLOUR, None)
        if track is not None:
            est = track.joints[frame.index]
            radii = None if segment_radii_m is None else segment_radii_m * float(track.scale[frame.index])
            _log_skeleton(rr, "world/estimate", est, EST_COLOUR, radii)
            if frame.joints_gt is not None:
                err = mean_joint_error_m(est, frame.joints_gt)
                if np.isfinite(err):
                    rr.log("metrics/mean_error_cm", rr.Scalars(100.0 * err))
