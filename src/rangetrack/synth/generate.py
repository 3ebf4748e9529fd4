"""Synthetic sequences end to end: motion -> body -> scene and camera -> ray casting -> sensor."""

from __future__ import annotations

import os
from pathlib import Path
from typing import NamedTuple

import numpy as np
from tqdm import tqdm

from ..errors import InputError
from ..io import ArraySequence
from ..joints import N_JOINTS
from . import _kernels
from .body import N_PARAMS, N_PARTS, PLANE, Build, Subject, body_primitives
from .motions import PROCEDURAL, motion_points
from .render import Scene, place_camera, render_view, scene_primitives
from .sensors import SensorModel, imperfect_mask, make_sensor, measure_shadowed, tof_measure
from .skeleton import POINT_INDEX

#: The person's surface: the skinned MakeHuman mesh (:mod:`.mesh`) or the primitives of :mod:`.body`.
BODIES: tuple[str, ...] = ("mesh", "primitives")
#: The person's surface when none is asked for: the skinned MakeHuman mesh, whose front and back
#: differ as people's do (docs/synth.md, "Mesh body"); "primitives" renders what versions before
#: the mesh rendered, the same arrays.
DEFAULT_BODY = "mesh"


def pose_subject_mesh(points: np.ndarray, subject: Subject, seed, shape=None):
    """The mesh body of a subject posed into body points (:func:`.mesh.pose_mesh`).

    The shape (unless given) is drawn from its own stream ``default_rng([seed, 0x6D657368])``:
    gender, age and muscle at random, weight from the subject's girth, proportions from its build
    (drawn over :data:`.body.BUILD_RANGES` when the subject has the prototype's).
    """
    from .mesh import MeshShape, pose_mesh, shaped_body  # noqa: PLC0415 - loads the asset on first use

    if shape is None:
        seed_list = list(seed) if isinstance(seed, (tuple, list)) else [int(seed)]
        shape_rng = np.random.default_rng(seed_list + [0x6D657368])
        build = subject.build if subject.build != Build() else Build.random(shape_rng)
        shape = MeshShape.random(shape_rng, subject.girth, build)
    return pose_mesh(points, shaped_body(shape, float(subject.height)))


def _turn(points: np.ndarray, yaw_deg: float) -> np.ndarray:
    """Rotate points about the vertical axis through the first frame's pelvis."""
    a = np.deg2rad(yaw_deg)
    rot = np.array([[np.cos(a), 0.0, np.sin(a)], [0.0, 1.0, 0.0], [-np.sin(a), 0.0, np.cos(a)]])
    pivot = points[0, POINT_INDEX["pelvis"]] * np.array([1.0, 0.0, 1.0])
    return (points - pivot) @ rot.T


def _face_forward(points: np.ndarray) -> np.ndarray:
    """Turn a motion so its first frame faces +z with the pelvis above the origin."""
    lat = points[0, POINT_INDEX["left_hip"]] - points[0, POINT_INDEX["right_hip"]]
    facing = np.cross(lat, [0.0, 1.0, 0.0])
    return _turn(points, -np.rad2deg(np.arctan2(facing[0], facing[2])))


def make_sequence(
    motion: str | None = None,
    frames: int = 300,
    seed: int = 0,
    sensor: str = "kinect",
    resolution: tuple[int, int] | None = (320, 240),
    bvh: str | os.PathLike | None = None,
    fps: float = 30.0,
    progress: bool = False,
    max_approach_m: float = 2.0,
    yaw_deg: float = 0.0,
    part_labels: bool = False,
    subject: Subject | None = None,
    body: str = DEFAULT_BODY,
    shape=None,
) -> ArraySequence:
    """Render a synthetic depth sequence with ground truth.

    Parameters
    ----------
    motion : str, a name of :func:`rangetrack.synth.list_motions` (ignored when ``bvh`` is given)
    frames : int, number of frames (a motion capture clip may be shorter: it is not looped)
    seed : int, seeds the subject, its motion's variation, camera, scene and sensor noise
    sensor : "kinect" or "tof"
    resolution : (width, height) in pixels, or None for the sensor's native size
    bvh : path of a BVH file (y up, any length unit, CMU or Mixamo joint names) to use instead
        of a named motion
    fps : float, frame rate
    progress : bool, show a progress bar on stderr
    max_approach_m : float, metres. A motion capture subject that walks toward the camera over
        a longer path is kept only for its last ``max_approach_m`` of approach: the camera is
        placed before the path's near end, and a long walk would otherwise start beyond a depth
        camera's working range (5-8 m for the CMU walks).
    yaw_deg : float, degrees. The motion is turned about the vertical axis by this angle, on
        top of the seeded turn of up to +-10 degrees (90: a walk towards the camera becomes a
        walk across its view, seen side-on).
    part_labels : bool, also label every person pixel with its body part
        (:mod:`rangetrack.detector.labels`); off by default, and drawing nothing from the seed's
        random stream, so the rest of the sequence is the same either way
    body : "mesh" (default, :data:`DEFAULT_BODY`) or "primitives": the person's surface, the
        MakeHuman mesh posed by skinning (:mod:`.mesh`) or the ellipsoids and cones of :mod:`.body`
        (what versions before the mesh rendered, the same arrays). The mesh's shape is
        drawn from a stream of its own (seeded by ``seed``), so motion, camera, scene and noise
        draw the same numbers either way; its ground-truth joints are the posed rig's.
    shape : rangetrack.synth.mesh.MeshShape, the mesh body's shape (default: drawn, its weight
        following the subject's girth and its proportions the subject's build)

    Returns
    -------
    ArraySequence
        ``depth_mm`` (T, H, W) uint16 as the sensor measures it; ``mask`` (T, H, W) bool, a
        realistically imperfect foreground mask; ``joints`` (T, 15, 3) float64, ground truth in
        the camera frame, metres; ``extras``: ``mask_true`` (T, H, W) uint8 (the exact person
        mask), ``subject_height`` () float64 metres, ``cam_from_world`` (3, 4) float64 (world: y up,
        floor y = 0); with ``part_labels``, ``parts_true`` (T, H, W) uint8, the part of
        :data:`rangetrack.detector.labels.PART_NAMES` the renderer shows at each pixel of
        ``mask_true`` (the true surface, also where the sensor reads nothing), 255 elsewhere.

    Raises
    ------
    InputError
        Unknown motion or sensor, bad resolution or frame count, unreadable BVH file.
    """
    if motion is None and bvh is None:
        raise InputError("--motion", "no motion given, expected --motion NAME or --bvh FILE")
    if int(frames) < 1:
        raise InputError("--frames", f"{frames}, expected a positive number of frames")
    if body not in BODIES:
        raise InputError("--body", f"'{body}', expected one of {', '.join(BODIES)}")
    model = make_sensor(sensor, resolution)
    rng = np.random.default_rng(seed)
    subject, points = sequence_points(rng, motion, frames, bvh, fps, max_approach_m, yaw_deg, subject)
    posed = None
    if body == "mesh":
        posed = pose_subject_mesh(points, subject, seed, shape)
        points = posed.points
        body_kinds, body_params = np.zeros(0, dtype=np.int64), np.zeros((points.shape[0], 0, N_PARAMS))
    else:
        body_kinds, body_params = body_primitives(points, subject)
    pose = place_camera(points, model.intrinsics, model.width, model.height, rng)
    scene = Scene.random(points, rng, camera_z=float(pose.centre_world[2]))
    kinds, params_cam = scene_primitives(body_kinds, body_params, scene, pose)
    feet_cam = pose.to_cam(points[:, [POINT_INDEX[n] for n in ("left_foot", "right_foot", "left_toe", "right_toe")]])

    t_count, h, w = points.shape[0], model.height, model.width
    depth_mm = np.zeros((t_count, h, w), dtype=np.uint16)
    mask = np.zeros((t_count, h, w), dtype=bool)
    mask_true = np.zeros((t_count, h, w), dtype=np.uint8)
    parts_true = None
    if part_labels:
        # imported here: rangetrack.detector builds on rangetrack.synth, not the other way round
        from ..detector.labels import part_labels as label_parts

        parts_true = np.zeros((t_count, h, w), dtype=np.uint8)
    joints = pose.to_cam(points[:, :N_JOINTS])
    for t in tqdm(range(t_count), desc=f"render {motion or Path(bvh).stem}", disable=not progress, leave=False):
        meshes = None if posed is None else [(pose.to_cam(posed.vertices[t].astype(np.float64)), posed.faces, posed.face_part)]
        shot = render_frame(kinds, params_cam[t], model, feet_cam[t], rng, meshes=meshes)
        depth_mm[t] = shot.depth_mm
        mask_true[t] = shot.mask_true
        mask[t] = shot.mask
        if parts_true is not None:
            parts_true[t] = label_parts(shot.index, shot.depth_z, model.intrinsics, joints[t])

    cam_from_world = np.concatenate([pose.cam_from_world, pose.translation[:, None]], axis=1)
    name = f"{motion if bvh is None else Path(bvh).stem}_s{seed}_{model.name}"
    return ArraySequence(
        depth_mm=depth_mm,
        intrinsics=model.intrinsics,
        mask=mask,
        joints=joints,
        fps=float(fps),
        timestamps_s=np.arange(t_count) / fps,
        name=name,
        extras={
            "mask_true": mask_true,
            "subject_height": np.float64(subject.height),
            "cam_from_world": cam_from_world,
            "body": np.array(body),
            **({"parts_true": parts_true} if parts_true is not None else {}),
        },
    )


def sequence_points(rng: np.random.Generator, motion: str | None, frames: int, bvh=None, fps: float = 30.0,
                    max_approach_m: float = 2.0, yaw_deg: float = 0.0,
                    subject: Subject | None = None) -> tuple[Subject, np.ndarray]:  # fmt: skip
    """The subject and the body points of :func:`make_sequence` (its first draws from ``rng``).

    Returns
    -------
    subject : Subject (``subject``, or the one drawn)
    points_world : ndarray (T, N_POINTS, 3) float64, world frame (y up, floor y = 0), metres
    """
    drawn = Subject.random(rng)
    subject = subject or drawn
    build = None if subject.build == Build() else subject.build
    if bvh is not None or motion not in PROCEDURAL:
        points = _face_forward(motion_points(motion, bvh, None, fps, rng, subject.height, build))
        points = _last_approach(points, max_approach_m)[: int(frames)]
    else:
        points = motion_points(motion, bvh, int(frames), fps, rng, subject.height, build)
    return subject, _turn(points, rng.uniform(-10.0, 10.0) + yaw_deg)


class Shot(NamedTuple):
    """One rendered and measured image (see :func:`render_frame`)."""

    depth_mm: np.ndarray
    mask: np.ndarray
    mask_true: np.ndarray
    depth_z: np.ndarray
    index: np.ndarray


def render_frame(
    kinds: np.ndarray,
    params_cam: np.ndarray,
    model: SensorModel,
    feet_cam: np.ndarray,
    rng: np.random.Generator,
    meshes: list | None = None,
) -> Shot:
    """Ray-cast one image of body and scene, measure it with the sensor, mask the person.

    Parameters
    ----------
    kinds : ndarray (P,) int64, the body's primitives first (:data:`.body.N_PARTS`), then the
        scene's, the floor first
    params_cam : ndarray (P, 16) float64, camera frame, metres
    model : SensorModel
    feet_cam : ndarray (N, 3) float64, points of the feet (ankles, toes), camera frame, metres:
        floor near them may join the imperfect mask
    rng : numpy Generator, draws the sensor noise and the mask's errors
    meshes : list of one ``(vertices_cam (V, 3), faces, face_part)``, the mesh body (then
        ``kinds`` and ``params_cam`` are the scene's only), or None for a primitive body

    Returns
    -------
    Shot
        ``depth_mm`` (H, W) uint16 as measured (0 = none); ``mask`` (H, W) bool, the realistic
        imperfect person mask; ``mask_true`` (H, W) bool, the exact one; ``depth_z`` (H, W)
        float64, the true z in metres (inf where nothing); ``index`` (H, W) int32, the primitive
        hit per pixel (-1 none)
    """
    h, w, k = model.height, model.width, model.intrinsics
    z, index = render_view(kinds, params_cam, k, w, h, meshes=meshes, parts_per_mesh=N_PARTS)
    person = (index >= 0) & (index < N_PARTS)
    if model.has_shadow:
        shadow = np.empty((h, w), dtype=bool)
        # Floor and wall shadow nothing (every object stands on the floor, before the wall),
        # so the projector's view needs the bounded primitives only: a fraction of the image.
        bounded = kinds != PLANE
        z_proj, _ = render_view(kinds[bounded], params_cam[bounded], k, w, h, origin=(model.shadow_baseline_m, 0.0, 0.0),
                                meshes=meshes, parts_per_mesh=N_PARTS)  # fmt: skip
        _kernels.projector_shadow(z, z_proj, k.fx, k.cx, model.shadow_baseline_m, 0.01, 0.01, shadow)
        measured = measure_shadowed(z, shadow, model, rng)
    else:
        measured = tof_measure(z, model, rng)
    floor_near_feet = _floor_near(z, index == N_PARTS, feet_cam, k, 0.12)  # the scene's first primitive: the floor
    # 1.2 px of boundary jitter at 320x240 and up; less on smaller images, where a limb is 2 px.
    jitter_px = 1.2 * min(1.0, w / 320.0)
    mask = imperfect_mask(person, measured, floor_near_feet, rng, jitter_px)
    return Shot(measured, mask, person, z, index)


def _last_approach(points: np.ndarray, max_approach_m: float) -> np.ndarray:
    """Drop the leading frames of a walk toward +z until its pelvis path spans ``max_approach_m``."""
    path_z = points[:, POINT_INDEX["pelvis"], 2]
    near = float(path_z.max())
    first = int(np.argmax(path_z >= near - max_approach_m))
    return points[first:]


def _floor_near(z: np.ndarray, floor: np.ndarray, points_cam: np.ndarray, k, radius: float) -> np.ndarray:
    """Floor pixels whose surface point is within ``radius`` metres of one of ``points_cam`` (N, 3)."""
    h, w = z.shape
    out = np.zeros((h, w), dtype=bool)
    for p in points_cam:
        if p[2] <= radius:
            continue
        reach = (max(k.fx, k.fy) * radius) / (p[2] - radius)
        u, v = k.fx * p[0] / p[2] + k.cx, k.fy * p[1] / p[2] + k.cy
        u0, u1 = max(0, int(u - reach)), min(w, int(u + reach) + 2)
        v0, v1 = max(0, int(v - reach)), min(h, int(v + reach) + 2)
        if u0 >= u1 or v0 >= v1:
            continue
        zz = z[v0:v1, u0:u1]
        vv, uu = np.mgrid[v0:v1, u0:u1]
        x = (uu - k.cx) * zz / k.fx - p[0]
        y = (vv - k.cy) * zz / k.fy - p[1]
        with np.errstate(invalid="ignore"):
            d2 = x * x + y * y + (zz - p[2]) ** 2
        out[v0:v1, u0:u1] |= floor[v0:v1, u0:u1] & (d2 < radius * radius)
    return out
