"""Synthetic sequences of several people in one scene, each with its own ground truth and mask.

Two to four people, each an own :class:`.body.Subject` and motion, share one scene, one camera
and one sensor. Every frame is rendered once with all bodies and the scene together (mesh
bodies rasterized into one z-buffer with the ray-cast scene; primitive bodies, the default,
ray-cast with it), so the nearer person hides the farther one exactly, and the label of each
pixel is the person whose surface is seen there; the sensor model then measures the composite image (noise, Kinect
shadows and lost edges act across people as they would in a real room).

Scenarios (:data:`SCENARIOS`), in the world frame of :mod:`.render` (y up, the camera on +z
looking back toward -z):

- ``side_by_side``: everyone stands in a row about a metre apart, each doing an in-place motion;
- ``crossing``: two people walk across the view in opposite directions, one about a metre
  nearer the camera, so their paths cross in the image and the nearer one passes in front;
  any others stand behind at the sides;
- ``passing_behind``: one person stands in the middle while another walks slowly across
  behind them, hidden for up to about two seconds; any others stand at the sides;
- ``enter_leave``: one person stands while another walks out of the view, stays out for a
  second or two and walks back in (a re-entry, for identity); any others stand.

Walkers use the motion capture walks (start, walk, stop; :data:`WALKS` when crossing, the
steadier :data:`SLOW_WALK` otherwise), turned to walk across the view; standing people the
in-place procedural motions (:data:`STANDING`).

:func:`plan_people` draws everything random (subjects, motions, placement, camera, scene) from
the seed; :func:`render_people` renders the plan with everyone, :func:`render_alone` one person of
it alone (the same camera, scene, subject and motion) so a tracker's accuracy on a person among
others can be compared with its accuracy on the same motion with nobody else there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from ..errors import InputError
from ..io import ArraySequence
from ..joints import N_JOINTS
from . import _kernels
from .body import N_PARTS, PLANE, Subject, body_primitives, transform_primitives
from .generate import BODIES, DEFAULT_BODY, _face_forward, _floor_near, _turn, pose_subject_mesh, render_frame
from .motions import PROCEDURAL, mocap_motions, motion_points
from .render import CameraPose, Scene, place_camera, render_view
from .sensors import SensorModel, imperfect_mask, make_sensor, measure_shadowed, tof_measure
from .skeleton import POINT_INDEX

#: The scenarios, with a one-line description each (``rangetrack synth --list``).
SCENARIOS: dict[str, str] = {
    "side_by_side": "everyone stands in a row about a metre apart, each with an in-place motion",
    "crossing": "two people walk across the view in opposite directions, one in front of the other",
    "passing_behind": "one stands in the middle, another walks slowly across behind (hidden up to ~2 s)",
    "enter_leave": "one stands, another walks out of the view and back in (a re-entry)",
}

#: In-place motions given to standing people (the ones that keep a person within about a metre).
STANDING: tuple[str, ...] = ("wave", "arms_cross", "turn_sideways", "kick", "tennis_swing", "bend_forward")

#: Motion capture walks given to walking people: the two of ``crossing``.
WALKS: tuple[str, ...] = ("cmu_131_01", "cmu_131_02")

#: The walk of ``passing_behind`` and ``enter_leave``: steady, about 0.35 m/s.
SLOW_WALK = "cmu_131_02"

MAX_PEOPLE = 4


@dataclass(frozen=True)
class PersonPlan:
    """One person of a :class:`PeoplePlan`.

    Attributes
    ----------
    person_id : int
    motion : str, the motion's name
    role : "stand" or "walk"
    subject : Subject
    points_world : ndarray (T, N_POINTS, 3) float64, world frame (y up), metres (a mesh body's:
        its posed rig's points)
    mesh : rangetrack.synth.mesh.PosedMesh or None, the person's mesh body (None: primitives)
    """

    person_id: int
    motion: str
    role: str
    subject: Subject
    points_world: np.ndarray
    mesh: object = None


@dataclass(frozen=True)
class PeoplePlan:
    """Everything about a multi-person sequence except the sensor noise.

    Attributes
    ----------
    scenario : str, a key of :data:`SCENARIOS`
    people : tuple of PersonPlan
    pose : CameraPose
    scene : Scene
    model : SensorModel
    fps : float
    seed : int
    name : str, ``people_<scenario>_n<P>_s<seed>_<sensor>``
    """

    scenario: str
    people: tuple
    pose: CameraPose
    scene: Scene
    model: SensorModel
    fps: float
    seed: int
    name: str

    @property
    def frames(self) -> int:
        return int(self.people[0].points_world.shape[0])


def _place(points: np.ndarray, x: float, z: float) -> np.ndarray:
    """Move a motion so its first frame's pelvis stands above (x, z)."""
    p0 = points[0, POINT_INDEX["pelvis"]]
    return points + np.array([x - p0[0], 0.0, z - p0[2]])


def _walk(name: str, direction: float, fps: float, rng, height: float, speed: float = 1.0,
          across_deg: float = 90.0) -> np.ndarray:  # fmt: skip
    """A motion capture walk turned to go across the view: toward +x (``direction`` 1) or -x (-1).

    ``across_deg`` is the angle between the walk and the camera's axis: 90 walks straight
    across, seen side-on; 45 walks across and toward the camera, the body half turned to it.
    The clip is played ``speed`` times as fast, from the last frame where the pelvis has made
    under 15 % of its way (the CMU clips start with a few seconds of standing about, and
    ``cmu_131_01`` crouches and steps aside before it sets off) to its end.
    """
    points = _face_forward(motion_points(name, None, None, fps / speed, rng, height))
    points = _turn(points, across_deg if direction > 0 else -across_deg)
    pelvis = points[:, POINT_INDEX["pelvis"]][:, [0, 2]]
    way = pelvis[-1] - pelvis[0]
    progress = (pelvis - pelvis[0]) @ (way / max(float(np.linalg.norm(way)), 1e-9))
    early = np.flatnonzero(progress <= 0.15 * progress[-1])
    start = int(early[early < np.argmax(progress >= 0.5 * progress[-1])].max(initial=0))
    return points[start:]


def _window(points: np.ndarray, centre: int, frames: int) -> np.ndarray:
    """``frames`` frames of ``points`` with frame ``centre`` in the middle, ends held."""
    idx = np.clip(np.arange(frames) - frames // 2 + centre, 0, points.shape[0] - 1)
    return points[idx]


def _halfway(points: np.ndarray) -> int:
    """The frame where the pelvis has covered half of its way across (x)."""
    x = points[:, POINT_INDEX["pelvis"], 0]
    return int(np.argmin(np.abs(np.abs(x - x[0]) - 0.5 * abs(x[-1] - x[0]))))


def _stand(name: str, frames: int, fps: float, rng, height: float) -> np.ndarray:
    points = motion_points(name, None, frames, fps, rng, height)
    return _turn(points, rng.uniform(-15.0, 15.0))


def _check_motions(motions, roles: list[str]) -> list[str | None]:
    if motions is None:
        return [None] * len(roles)
    motions = list(motions)
    if len(motions) != len(roles):
        raise InputError("--motion", f"{len(motions)} motions for {len(roles)} people, expected one per person")
    mocap = mocap_motions()
    for k, (m, role) in enumerate(zip(motions, roles)):
        if m not in PROCEDURAL and m not in mocap:
            raise InputError("--motion", f"unknown motion '{m}' for person {k}, expected a motion of --list")
        if role == "walk" and m not in mocap:
            raise InputError("--motion", f"person {k} walks in this scenario, expected a motion capture walk "
                             f"({', '.join(WALKS)}), not '{m}'")  # fmt: skip
        if role == "stand" and m not in PROCEDURAL:
            raise InputError("--motion", f"person {k} stands in this scenario, expected an in-place motion "
                             f"({', '.join(STANDING)}), not '{m}'")  # fmt: skip
    return motions


ROLES: dict[str, tuple[str, ...]] = {
    "side_by_side": ("stand",) * MAX_PEOPLE,
    "crossing": ("walk", "walk", "stand", "stand"),
    "passing_behind": ("stand", "walk", "stand", "stand"),
    "enter_leave": ("stand", "walk", "stand", "stand"),
}


def plan_people(
    scenario: str = "side_by_side",
    n_people: int = 2,
    motions: list[str] | None = None,
    frames: int = 240,
    seed: int = 0,
    sensor: str = "kinect",
    resolution: tuple[int, int] | None = (320, 240),
    fps: float = 30.0,
    body: str = DEFAULT_BODY,
) -> PeoplePlan:
    """Draw the people, their motions and places, the camera and the scene of a scenario.

    Parameters
    ----------
    scenario : a key of :data:`SCENARIOS`
    n_people : 2 to 4
    motions : one motion name per person, or None to draw them from the seed (walkers get a
        motion capture walk of :data:`WALKS`, standing people a motion of :data:`STANDING`)
    frames : int, number of frames (``enter_leave`` needs at least 150 for the walker to leave
        and come back)
    seed : int, seeds subjects, motions, placement, camera and scene (the sensor noise is drawn
        by :func:`render_people` from the same seed)
    sensor : "kinect" or "tof"
    resolution : (width, height) in pixels, or None for the sensor's native size
    fps : float
    body : "mesh" (default) or "primitives", everyone's surface (as :func:`.generate.make_sequence`'s);
        each mesh body's shape comes from a stream of its own (``[seed, 19, k]``), the camera and
        scene are placed as for primitive bodies

    Raises
    ------
    InputError
        Unknown scenario, sensor or motion; a number of people or frames out of range.
    """
    if body not in BODIES:
        raise InputError("--body", f"'{body}', expected one of {', '.join(BODIES)}")
    if scenario not in SCENARIOS:
        raise InputError("--scenario", f"unknown scenario '{scenario}', expected one of {', '.join(SCENARIOS)}")
    if not 2 <= int(n_people) <= MAX_PEOPLE:
        raise InputError("--people", f"{n_people}, expected 2 to {MAX_PEOPLE} people")
    min_frames = 150 if scenario == "enter_leave" else 2
    if int(frames) < min_frames:
        raise InputError("--frames", f"{frames}, expected at least {min_frames} frames for scenario {scenario}")
    n, t = int(n_people), int(frames)
    roles = list(ROLES[scenario][:n])
    chosen = _check_motions(motions, roles)
    model = make_sensor(sensor, resolution)
    rng = np.random.default_rng([seed, 19])
    subjects = [Subject.random(rng) for _ in range(n)]
    standing = list(rng.permutation(STANDING))
    walks = list(rng.permutation(WALKS))
    names = []
    for k, role in enumerate(roles):
        if chosen[k] is not None:
            names.append(chosen[k])
        elif role == "walk" and scenario != "crossing":
            names.append(SLOW_WALK)  # the steady one: passing behind takes long, leaving is clean
        elif role == "walk":
            names.append(str(walks.pop(0) if walks else WALKS[k % len(WALKS)]))
        else:
            names.append(str(standing.pop(0)))
    pts: list[np.ndarray | None] = [None] * n
    keep_in_view = list(range(n))

    if scenario == "side_by_side":
        gap = rng.uniform(0.95, 1.2)
        xs = (np.arange(n) - 0.5 * (n - 1)) * gap
        for k in range(n):
            pts[k] = _place(_stand(names[k], t, fps, rng, subjects[k].height), xs[k] + rng.uniform(-0.08, 0.08),
                            rng.uniform(-0.3, 0.3))  # fmt: skip
    elif scenario in ("crossing", "passing_behind"):
        if scenario == "crossing":
            # about a metre apart in depth
            walkers, depths = [0, 1], [rng.uniform(0.3, 0.6), -rng.uniform(0.5, 0.8)]
        else:
            # 1.8-2.5 m behind: the one in front hides most of the walker for a second or two
            walkers, depths = [1], [-rng.uniform(1.5, 1.9)]
            pts[0] = _place(_stand(names[0], t, fps, rng, subjects[0].height), rng.uniform(-0.1, 0.1),
                            rng.uniform(0.3, 0.6))  # fmt: skip
        for j, k in enumerate(walkers):
            direction = 1.0 if j % 2 == 0 else -1.0
            # across and toward the camera, at 40-50 degrees to its axis (55-65 passing behind, a
            # shorter time hidden): walking straight across, side-on all the way, the single-person
            # tracker kept 0.15-0.2 of the walkers' joints, at 45 degrees 0.5-0.8
            across = rng.uniform(40.0, 50.0) if scenario == "crossing" else rng.uniform(55.0, 65.0)
            walk = _walk(names[k], direction, fps, rng, subjects[k].height, speed=rng.uniform(0.9, 1.1),
                         across_deg=across)  # fmt: skip
            # halfway across in the middle of the sequence, in the middle of the view, at its depth
            walk = _window(walk, _halfway(walk), t)
            x, z = walk[:, POINT_INDEX["pelvis"], 0], walk[:, POINT_INDEX["pelvis"], 2]
            pts[k] = _place(walk, x[0] - x[t // 2] + rng.uniform(-0.1, 0.1), depths[j] + z[0] - z[t // 2])
            keep_in_view[k] = None
        others = [k for k in range(n) if pts[k] is None]
        for j, k in enumerate(others):
            side = -1.0 if j % 2 == 0 else 1.0
            back = -1.6 if scenario == "crossing" else 0.0
            pts[k] = _place(_stand(names[k], t, fps, rng, subjects[k].height), side * rng.uniform(1.3, 1.6),
                            back + rng.uniform(-0.2, 0.2))  # fmt: skip
    else:  # enter_leave
        pts[0] = _place(_stand(names[0], t, fps, rng, subjects[0].height), -0.7 + rng.uniform(-0.1, 0.1),
                        rng.uniform(-0.2, 0.1))  # fmt: skip
        for j, k in enumerate(range(2, n)):
            pts[k] = _place(_stand(names[k], t, fps, rng, subjects[k].height), -1.8 + 1.1 * j, -1.0 + 0.3 * j)
        keep_in_view = [k for k in range(n) if k != 1]
    if scenario != "enter_leave":
        # walkers need be in view only within 1.2 m of the middle: they may go out at the ends
        fit = []
        for k in range(n):
            if keep_in_view[k] is None:
                x = pts[k][:, POINT_INDEX["pelvis"], 0]
                fit.append(pts[k][np.flatnonzero(np.abs(x) <= 1.2)[[0, -1]].repeat(t // 2 + 1)[:t]])
            else:
                fit.append(pts[k])
        pose = place_camera(np.concatenate(fit, axis=1), model.intrinsics, model.width, model.height, rng)
    else:
        pose = place_camera(np.concatenate([pts[k] for k in keep_in_view], axis=1), model.intrinsics,
                            model.width, model.height, rng)  # fmt: skip
        x_stand = float(pts[0][0, POINT_INDEX["pelvis"], 0])
        pts[1] = _enter_leave_path(names[1], subjects[1].height, pose, model, t, fps, rng, x_stand)
    scene = Scene.random(np.concatenate(pts, axis=1), rng, camera_z=float(pose.centre_world[2]))
    meshes = [None] * n
    if body == "mesh":
        meshes = [pose_subject_mesh(pts[k], subjects[k], (int(seed), 19, k)) for k in range(n)]
        pts = [m.points for m in meshes]
    people = tuple(PersonPlan(k, names[k], roles[k], subjects[k], pts[k], meshes[k]) for k in range(n))
    name = f"people_{scenario}_n{n}_s{seed}_{model.name}"
    return PeoplePlan(scenario, people, pose, scene, model, float(fps), int(seed), name)


def _out_of_view(points_world: np.ndarray, pose: CameraPose, model: SensorModel) -> np.ndarray:
    """(T,) True where every body point, padded by 0.25 m sideways, is beyond the image's right edge."""
    pad = np.array([-0.25, 0.0, 0.0])
    cam = pose.to_cam(points_world + pad)
    z = np.maximum(cam[..., 2], 1e-6)
    u = model.intrinsics.fx * cam[..., 0] / z + model.intrinsics.cx
    return (u > model.width + 2).all(axis=1)


def _enter_leave_path(name, height, pose: CameraPose, model: SensorModel, t: int, fps: float, rng,
                      x_stand: float) -> np.ndarray:  # fmt: skip
    """A walk to the right out of the view, a pause out of it, and the walk back in from where they left.

    The walk back stops (holds its pose) about a metre right of the standing person at
    ``x_stand``, so the two never collide.
    """
    z = rng.uniform(-0.1, 0.3)
    speed = rng.uniform(0.9, 1.1)
    # the image's right edge at the walker's depth, at hip height: the walk starts 1.1 m inside
    # it (the trimmed walk covers about 1.8 m), and at least 0.9 m from the one standing
    xs = np.linspace(-2.0, 6.0, 801)
    cam = pose.to_cam(np.stack([xs, np.full_like(xs, 1.0), np.full_like(xs, z)], axis=1))
    u = model.intrinsics.fx * cam[:, 0] / np.maximum(cam[:, 2], 1e-6) + model.intrinsics.cx
    x_edge = float(xs[np.argmax(u > model.width)]) if (u > model.width).any() else 2.0
    out_walk = _window(_walk(name, 1.0, fps, rng, height, speed=speed), t // 2, t)
    out_walk = _place(out_walk, max(x_stand + 0.9, x_edge - 1.1), z)
    gone = _out_of_view(out_walk, pose, model)
    leave = int(np.argmax(gone)) if gone.any() else t - 1
    pause = int(rng.uniform(0.5, 1.2) * fps)
    start_back = min(t, leave + pause)
    x_left = float(out_walk[leave, POINT_INDEX["pelvis"], 0])
    back_walk = _window(_walk(name, -1.0, fps, rng, height, speed=speed), t // 2, t)
    # 0.25 m farther out than where they left: a swinging hand does not flicker in at the edge
    back_walk = _place(back_walk, x_left + 0.25, z + rng.uniform(-0.1, 0.1))
    px = back_walk[:, POINT_INDEX["pelvis"], 0]
    near = px <= x_stand + 1.0
    if near.any():
        stop = max(1, int(np.argmax(near)))
        back_walk = np.concatenate([back_walk[:stop], np.repeat(back_walk[stop - 1 : stop], t - stop, axis=0)])
    hold = np.repeat(out_walk[leave : leave + 1], max(0, start_back - leave), axis=0)
    path = np.concatenate([out_walk[:leave], hold, back_walk[: t - start_back]])
    return path[:t]


def _cam_primitives(plan: PeoplePlan, columns) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Kinds (K,) and camera-frame params (T, K, 16): the bodies of ``columns`` in order, then the scene.

    Also each body's primitives alone, camera frame, (T, N_PARTS, 16) per column. Mesh bodies
    have no primitives: then only the scene's are returned (and an empty list), the bodies
    come from :func:`_meshes`.
    """
    bodies_kinds, bodies_params = [], []
    for k in columns:
        person = plan.people[k]
        if person.mesh is not None:
            continue
        kinds, params = body_primitives(person.points_world, person.subject)
        bodies_kinds.append(kinds)
        bodies_params.append(transform_primitives(kinds, params, plan.pose.cam_from_world, plan.pose.translation))
    scene_cam = transform_primitives(plan.scene.kinds, plan.scene.params[None], plan.pose.cam_from_world,
                                     plan.pose.translation)[0]  # fmt: skip
    t = plan.frames
    kinds = np.concatenate(bodies_kinds + [plan.scene.kinds])
    params = np.concatenate(bodies_params + [np.broadcast_to(scene_cam, (t,) + scene_cam.shape)], axis=1)
    return kinds, params, bodies_params


def _meshes(plan: PeoplePlan, columns, t: int) -> list | None:
    """The mesh bodies of ``columns`` at frame ``t`` in the camera frame (:func:`.render.render_view`'s
    ``meshes``), or None for primitive bodies."""
    out = []
    for k in columns:
        m = plan.people[k].mesh
        if m is None:
            return None
        out.append((plan.pose.to_cam(m.vertices[t].astype(np.float64)), m.faces, m.face_part))
    return out


def _feet_cam(plan: PeoplePlan, k: int) -> np.ndarray:
    names = ("left_foot", "right_foot", "left_toe", "right_toe")
    return plan.pose.to_cam(plan.people[k].points_world[:, [POINT_INDEX[n] for n in names]])


def _unoccluded_px(plan: PeoplePlan, column: int) -> np.ndarray:
    """(T,) pixels one body covers with nobody else in the scene (the scene may still hide some)."""
    kinds, params, _ = _cam_primitives(plan, [column])
    m, k = plan.model, plan.model.intrinsics
    out = np.zeros(plan.frames, dtype=np.int32)
    for t in range(plan.frames):
        _, index = render_view(kinds, params[t], k, m.width, m.height, meshes=_meshes(plan, [column], t),
                               parts_per_mesh=N_PARTS)  # fmt: skip
        out[t] = int(np.count_nonzero((index >= 0) & (index < N_PARTS)))
    return out


def _measure(z: np.ndarray, kinds: np.ndarray, params_cam: np.ndarray, model: SensorModel, rng,
             meshes: list | None = None) -> np.ndarray:  # fmt: skip
    """The sensor's depth image (H, W) uint16 of the true z, with Kinect projector shadows."""
    h, w, k = model.height, model.width, model.intrinsics
    if model.has_shadow:
        shadow = np.empty((h, w), dtype=bool)
        bounded = kinds != PLANE
        z_proj, _ = render_view(kinds[bounded], params_cam[bounded], k, w, h, origin=(model.shadow_baseline_m, 0.0, 0.0),
                                meshes=meshes, parts_per_mesh=N_PARTS)  # fmt: skip
        _kernels.projector_shadow(z, z_proj, k.fx, k.cx, model.shadow_baseline_m, 0.01, 0.01, shadow)
        return measure_shadowed(z, shadow, model, rng)
    return tof_measure(z, model, rng)


def render_people(plan: PeoplePlan, progress: bool = False) -> ArraySequence:
    """Render a plan with everyone in the scene.

    Returns
    -------
    ArraySequence
        ``depth_mm`` (T, H, W) uint16 as measured; ``person_ids`` (P,) int32 (0 .. P-1);
        ``people_joints`` (T, P, 15, 3) float64, camera frame, metres, NaN where the person is
        out of view (no pixel even with nobody else there); ``people_mask`` (T, H, W) uint8, the
        exact person per pixel (k + 1 for column k); ``joints`` and ``mask``: person 0's joints
        and realistic, imperfect mask (:func:`.sensors.imperfect_mask`), so single-person tools
        see the first person. ``extras``: ``mask_true`` (T, H, W) uint8 person 0's exact mask,
        ``subject_height`` () person 0's height, ``people_subject_height`` (P,) float64 metres,
        ``people_motion`` (P,) str, ``people_visible_px`` (T, P) int32 pixels of each person in the
        image, ``people_unoccluded_px`` (T, P) int32 pixels each would cover alone (the others
        removed, the scene kept), ``cam_from_world`` (3, 4) float64.
    """
    n, t_count = len(plan.people), plan.frames
    model = plan.model
    h, w, k = model.height, model.width, model.intrinsics
    kinds, params_cam, _ = _cam_primitives(plan, range(n))
    unoccluded = np.stack([_unoccluded_px(plan, j) for j in range(n)], axis=1)
    rng = np.random.default_rng([plan.seed, 19, 1])
    feet0 = _feet_cam(plan, 0)
    floor_index = n * N_PARTS
    depth_mm = np.zeros((t_count, h, w), dtype=np.uint16)
    people_mask = np.zeros((t_count, h, w), dtype=np.uint8)
    mask = np.zeros((t_count, h, w), dtype=bool)
    jitter_px = 1.2 * min(1.0, w / 320.0)
    for t in tqdm(range(t_count), desc=f"render {plan.name}", disable=not progress, leave=False):
        meshes = _meshes(plan, range(n), t)
        z, index = render_view(kinds, params_cam[t], k, w, h, meshes=meshes, parts_per_mesh=N_PARTS)
        labels = np.where((index >= 0) & (index < floor_index), index // N_PARTS + 1, 0).astype(np.uint8)
        measured = _measure(z, kinds, params_cam[t], model, rng, meshes)
        floor_near = _floor_near(z, index == floor_index, feet0[t], k, 0.12)
        depth_mm[t] = measured
        people_mask[t] = labels
        mask[t] = imperfect_mask(labels == 1, measured, floor_near, rng, jitter_px)
    visible = np.stack([(people_mask == j + 1).reshape(t_count, -1).sum(axis=1) for j in range(n)], axis=1)
    joints = np.stack([plan.pose.to_cam(p.points_world[:, :N_JOINTS]) for p in plan.people], axis=1)
    joints[unoccluded == 0] = np.nan
    cam_from_world = np.concatenate([plan.pose.cam_from_world, plan.pose.translation[:, None]], axis=1)
    return ArraySequence(
        depth_mm=depth_mm,
        intrinsics=k,
        mask=mask,
        joints=joints[:, 0].copy(),
        fps=plan.fps,
        timestamps_s=np.arange(t_count) / plan.fps,
        name=plan.name,
        extras={
            "mask_true": (people_mask == 1).astype(np.uint8),
            "subject_height": np.float64(plan.people[0].subject.height),
            "people_subject_height": np.array([p.subject.height for p in plan.people]),
            "people_motion": np.array([p.motion for p in plan.people]),
            "people_visible_px": visible.astype(np.int32),
            "people_unoccluded_px": unoccluded,
            "cam_from_world": cam_from_world,
        },
        person_ids=np.arange(n, dtype=np.int32),
        people_joints=joints,
        people_mask=people_mask,
    )


def render_alone(plan: PeoplePlan, column: int, progress: bool = False) -> ArraySequence:
    """Render person ``column`` of a plan with nobody else: the same camera, scene, subject and motion.

    Returns
    -------
    ArraySequence
        A single-person sequence laid out as :func:`.generate.make_sequence`'s (``mask`` the
        realistic imperfect one, ``extras`` ``mask_true``, ``subject_height``, ``cam_from_world``)
        whose ``joints`` are NaN where the person is out of view, named ``<plan name>_p<id>``.
    """
    person = plan.people[column]
    model = plan.model
    h, w, k = model.height, model.width, model.intrinsics
    kinds, params_cam, _ = _cam_primitives(plan, [column])
    rng = np.random.default_rng([plan.seed, 19, 2, column])
    feet = _feet_cam(plan, column)
    t_count = plan.frames
    depth_mm = np.zeros((t_count, h, w), dtype=np.uint16)
    mask = np.zeros((t_count, h, w), dtype=bool)
    mask_true = np.zeros((t_count, h, w), dtype=np.uint8)
    for t in tqdm(range(t_count), desc=f"render {plan.name}_p{person.person_id}", disable=not progress, leave=False):
        shot = render_frame(kinds, params_cam[t], model, feet[t], rng, meshes=_meshes(plan, [column], t))
        depth_mm[t], mask[t], mask_true[t] = shot.depth_mm, shot.mask, shot.mask_true
    unoccluded = _unoccluded_px(plan, column)
    joints = plan.pose.to_cam(person.points_world[:, :N_JOINTS])
    joints[unoccluded == 0] = np.nan
    cam_from_world = np.concatenate([plan.pose.cam_from_world, plan.pose.translation[:, None]], axis=1)
    return ArraySequence(
        depth_mm=depth_mm,
        intrinsics=k,
        mask=mask,
        joints=joints,
        fps=plan.fps,
        timestamps_s=np.arange(t_count) / plan.fps,
        name=f"{plan.name}_p{person.person_id}",
        extras={"mask_true": mask_true, "subject_height": np.float64(person.subject.height),
                "cam_from_world": cam_from_world},  # fmt: skip
    )


def make_people_sequence(
    scenario: str = "side_by_side",
    n_people: int = 2,
    motions: list[str] | None = None,
    frames: int = 240,
    seed: int = 0,
    sensor: str = "kinect",
    resolution: tuple[int, int] | None = (320, 240),
    fps: float = 30.0,
    progress: bool = False,
    body: str = DEFAULT_BODY,
) -> ArraySequence:
    """Render a synthetic sequence of several people (:func:`plan_people`, then :func:`render_people`).

    >>> seq = make_people_sequence("crossing", n_people=2, frames=120, seed=3)
    >>> seq.n_people, seq.people_joints.shape
    (2, (120, 2, 15, 3))
    """
    plan = plan_people(scenario, n_people, motions, frames, seed, sensor, resolution, fps, body)
    return render_people(plan, progress=progress)


__all__ = ["SCENARIOS", "PeoplePlan", "PersonPlan", "make_people_sequence", "plan_people", "render_alone",
           "render_people"]  # fmt: skip
