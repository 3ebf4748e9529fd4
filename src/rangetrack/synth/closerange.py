"""Close-range scenes: a person 0.6-1.6 m from the camera, partly in view.

The body is cut by the image's lower edge at the hips, the waist or the chest (the camera's
height and pitch are chosen so), legs are hidden under a desk or a coffee table, arms reach
towards the camera, cross in front of the body, come up to the face. This is how a person at a
desk, on a sofa in front of a television or beside a robot is seen.

Settings (:data:`SETTINGS`), in the world frame of :mod:`.render` (y up, floor y = 0, the person
facing +z, the camera on +z looking back):

- ``desk``: seated on a chair (a seat, a back rest, a post) at a desk 0.66-0.78 m high whose
  top hides the legs, with a modesty panel or four legs, clutter on the top (books, boxes, mugs,
  bottles) and often a monitor to one side; the camera sits 0.1-0.55 m above the desk top;
- ``sofa``: leaning back on a sofa (seat, back, arm rests), a coffee table in front; the camera
  at 0.5-1.3 m (a television stand or a shelf);
- ``standing``: standing close to the camera (a robot, a kiosk, a kitchen), half of the time
  behind a counter 0.85-0.95 m high; the camera at 0.9-1.7 m.

Motions (:data:`CLOSE_MOTIONS`) move the upper body only, over the setting's pose (seated,
leaning back, standing): ``reach`` (a hand or both reach towards the camera), ``cross_arms``
(arms crossing in front of the body, a hug), ``face`` (a hand to the chin, both to the eyes, a
phone to the ear), ``desk_work`` (typing, the mouse, leaning in, a drink), ``gesture`` (talking
with the hands, pointing at the camera, a shrug, a wave), ``stretch`` (arms overhead and out to
the sides, leaving the image). Key poses are joined as in :mod:`.motions` (monotone cubic, per
seed speed and amplitude, the idle sway on top); the sequence starts in the setting's rest pose,
not the standing reset pose, as a recording of a seated person does.

Ground truth per joint (:func:`joint_visibility`): ``joint_in_view`` (T, 15) bool, the joint
projects inside the image and lies in front of the camera; ``joint_visible`` (T, 15) bool, in
view and not hidden: enough of the person's measured surface near the joint's pixel lies within
:data:`VISIBLE_DEPTH_M` of the joint's depth (a desk, a monitor or an arm in front hides it).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.interpolate import PchipInterpolator
from tqdm import tqdm

from ..errors import InputError
from ..io import ArraySequence
from ..joints import N_JOINTS
from .body import BOX, N_PARAMS, PLANE, REFERENCE_HEIGHT, ROUND_CONE, Build, Subject, body_primitives
from .generate import BODIES, _turn, pose_subject_mesh, render_frame
from .motions import Key, _sway
from .render import CameraPose, Scene, look_at, scene_primitives
from .sensors import KINECT_RANGE, make_sensor
from .skeleton import PARAM_INDEX, PARAMS, POINT_INDEX, ground_contact, points_from_angles, pose_vector

#: The settings, with a one-line description each.
SETTINGS: dict[str, str] = {
    "desk": "seated at a desk that hides the legs, clutter and a monitor on it, the camera above the desk",
    "sofa": "leaning back on a sofa behind a coffee table, the camera on a television stand",
    "standing": "standing close to the camera, half of the time behind a counter",
}

#: Where the image's lower edge cuts the body.
CUTS: tuple[str, ...] = ("hips", "waist", "chest")

#: A joint is visible if, of the pixels within :data:`VISIBLE_RADIUS_M` of its projection, at
#: least :data:`VISIBLE_FRACTION` show the person's measured surface within this depth of it.
VISIBLE_DEPTH_M = 0.2
VISIBLE_RADIUS_M = 0.04
VISIBLE_FRACTION = 0.2

_P = POINT_INDEX

# The settings' lower bodies (seated on a chair, leaning back on a sofa, standing) and rest poses.
_SEATED = {"l_hip_flex": 88.0, "r_hip_flex": 88.0, "l_knee": 85.0, "r_knee": 85.0, "l_hip_abd": 7.0,
           "r_hip_abd": 7.0, "spine_bend": 6.0}  # fmt: skip
_SOFA = {"pitch": -16.0, "l_hip_flex": 84.0, "r_hip_flex": 84.0, "l_knee": 80.0, "r_knee": 80.0,
         "l_hip_abd": 9.0, "r_hip_abd": 9.0, "spine_bend": 8.0, "head_pitch": 8.0}  # fmt: skip
_BASE = {"desk": _SEATED, "sofa": _SOFA, "standing": {}}
_REST = {
    "desk": {"l_sh_flex": 35.0, "r_sh_flex": 35.0, "l_elbow": 80.0, "r_elbow": 80.0, "l_sh_abd": 12.0,
             "r_sh_abd": 12.0},
    "sofa": {"l_sh_flex": 20.0, "r_sh_flex": 20.0, "l_elbow": 65.0, "r_elbow": 65.0, "l_sh_abd": 14.0,
             "r_sh_abd": 14.0},
    "standing": {"l_sh_abd": 10.0, "r_sh_abd": 10.0, "l_elbow": 15.0, "r_elbow": 15.0},
}  # fmt: skip
#: The upper body's parameters (the motions' and the amplitude variation's).
_UPPER = tuple(p for p in PARAMS if p[:2] in ("l_", "r_") and ("sh_" in p or "elbow" in p)) + (
    "spine_bend", "spine_side", "spine_twist", "head_pitch", "head_yaw")


def _arm(c: str, flex: float = 0.0, abd: float = 0.0, hadd: float = 0.0, twist: float = 0.0, elbow: float = 0.0) -> dict:
    return {f"{c}_sh_flex": flex, f"{c}_sh_abd": abd, f"{c}_sh_hadd": hadd, f"{c}_sh_twist": twist,
            f"{c}_elbow": elbow}  # fmt: skip


def _both(**kw) -> dict:
    return {**_arm("l", **kw), **_arm("r", **kw)}


def _reach() -> tuple:
    r, lft, both = _arm("r", 88.0, 4.0, 12.0, 0.0, 8.0), _arm("l", 82.0, 4.0, 8.0, 0.0, 14.0), _both(flex=85.0, hadd=6.0, elbow=10.0)
    half = _arm("r", 70.0, 6.0, 20.0, -20.0, 45.0)
    return (Key(0.9, r), Key(0.7, r), Key(0.8, {}), Key(0.5, {}), Key(0.9, lft), Key(0.6, lft), Key(0.8, {}),
            Key(0.9, both), Key(0.8, both), Key(0.7, half), Key(0.6, half), Key(0.8, {}), Key(0.4, {}))  # fmt: skip


def _cross_arms() -> tuple:
    cross = _both(flex=78.0, hadd=28.0, twist=-90.0, elbow=100.0)
    hug = _both(flex=55.0, abd=5.0, hadd=55.0, twist=-30.0, elbow=105.0)
    low = _both(flex=40.0, hadd=45.0, twist=-60.0, elbow=95.0)
    return (Key(1.0, cross), Key(1.0, cross), Key(0.8, {}), Key(0.4, {}), Key(0.9, hug), Key(0.8, hug),
            Key(0.7, low), Key(0.8, low), Key(0.8, {}), Key(0.5, {}))  # fmt: skip


def _face() -> tuple:
    chin = _arm("r", 62.0, 8.0, 32.0, -10.0, 138.0)
    cheek = _arm("l", 70.0, 12.0, 25.0, -10.0, 140.0)
    eyes = _both(flex=82.0, abd=6.0, hadd=30.0, twist=-15.0, elbow=140.0)
    phone = {**_arm("r", 28.0, 38.0, 0.0, 35.0, 145.0), "head_yaw": 10.0}
    return (Key(0.8, chin), Key(1.2, chin), Key(0.7, {}), Key(0.8, cheek), Key(1.0, cheek), Key(0.7, {}),
            Key(0.9, eyes), Key(0.9, eyes), Key(0.7, {}), Key(0.9, phone), Key(1.5, phone), Key(0.8, {}),
            Key(0.4, {}))  # fmt: skip


def _desk_work() -> tuple:
    type_a = _both(flex=38.0, abd=10.0, hadd=4.0, elbow=88.0)
    type_b = {**_arm("l", 33.0, 14.0, 0.0, 0.0, 76.0), **_arm("r", 40.0, 9.0, 8.0, 0.0, 90.0)}
    mouse = _arm("r", 42.0, 32.0, -10.0, 10.0, 62.0)
    lean = {**type_a, "spine_bend": 18.0, "head_pitch": 15.0}
    drink = {**_arm("r", 55.0, 10.0, 30.0, -15.0, 135.0), "head_pitch": -8.0}
    return (Key(0.5, type_a), Key(0.4, type_b), Key(0.4, type_a), Key(0.4, type_b), Key(0.8, mouse),
            Key(1.0, mouse), Key(0.8, lean), Key(1.0, lean), Key(0.9, drink), Key(0.8, drink), Key(0.8, {}),
            Key(0.4, {}))  # fmt: skip


def _gesture() -> tuple:
    spread = _both(flex=50.0, abd=35.0, elbow=70.0, twist=20.0)
    point = _arm("r", 82.0, 0.0, 5.0, 0.0, 15.0)
    together = _both(flex=60.0, hadd=35.0, elbow=95.0)
    shrug = {**_both(flex=20.0, abd=30.0, elbow=95.0, twist=45.0), "head_pitch": 5.0}
    wave_up = _arm("l", 10.0, 100.0, 0.0, 90.0, 85.0)
    wave_a, wave_b = {**wave_up, "l_elbow": 60.0}, {**wave_up, "l_elbow": 115.0}
    return (Key(0.7, spread), Key(0.5, together), Key(0.5, spread), Key(0.7, point), Key(0.8, point),
            Key(0.7, shrug), Key(0.6, shrug), Key(0.8, wave_up), Key(0.25, wave_a), Key(0.25, wave_b),
            Key(0.25, wave_a), Key(0.25, wave_b), Key(0.7, {}), Key(0.4, {}))  # fmt: skip


def _stretch() -> tuple:
    up = {**_both(flex=170.0, abd=10.0, elbow=5.0), "spine_bend": -10.0, "head_pitch": -10.0}
    side = _both(abd=88.0, elbow=5.0)
    behind = {**_both(flex=150.0, abd=40.0, twist=60.0, elbow=140.0), "spine_bend": -6.0}
    return (Key(1.2, up), Key(1.0, up), Key(1.0, side), Key(0.8, side), Key(0.9, {}), Key(1.0, behind),
            Key(1.4, behind), Key(0.9, {}), Key(0.5, {}))  # fmt: skip


@dataclass(frozen=True)
class CloseMotion:
    """An upper-body motion over a setting's pose: key poses of the arms, spine and head."""

    name: str
    keys: tuple
    description: str


CLOSE_MOTIONS: dict[str, CloseMotion] = {
    m.name: m
    for m in (
        CloseMotion("reach", _reach(), "a hand, the other, both reaching towards the camera"),
        CloseMotion("cross_arms", _cross_arms(), "arms crossing in front of the body, a hug, arms folded low"),
        CloseMotion("face", _face(), "a hand to the chin, to the cheek, both to the eyes, a phone to the ear"),
        CloseMotion("desk_work", _desk_work(), "typing, the mouse, leaning in, a drink"),
        CloseMotion("gesture", _gesture(), "talking with the hands, pointing at the camera, a shrug, a wave"),
        CloseMotion("stretch", _stretch(), "arms overhead and out to the sides (out of the image), hands behind the head"),
    )
}  # fmt: skip


def close_params(motion: str, setting: str, frames: int, fps: float, rng: np.random.Generator) -> np.ndarray:
    """Joint angles per frame of a close-range motion in a setting, (frames, len(PARAMS)) float64.

    The sequence starts in the setting's rest pose and holds it for 0.3-0.6 s; each key pose is
    the setting's pose and rest pose updated by the key; the upper body's deviation from the
    rest pose is scaled by a per-seed amplitude (0.9-1.1), the timing by a speed (0.85-1.15).
    """
    m = CLOSE_MOTIONS[motion]
    base, rest = _BASE[setting], _REST[setting]
    speed = rng.uniform(0.85, 1.15)
    amp = rng.uniform(0.9, 1.1)
    # the person's own way of sitting or standing: a lean, a slump, legs a little apart
    own = {"spine_bend": base.get("spine_bend", 0.0) + rng.uniform(-4.0, 6.0),
           "head_pitch": base.get("head_pitch", 0.0) + rng.uniform(-5.0, 8.0)}  # fmt: skip
    if setting != "standing":
        for c in "lr":
            own[f"{c}_hip_abd"] = base[f"{c}_hip_abd"] + rng.uniform(-4.0, 8.0)
            own[f"{c}_knee"] = base[f"{c}_knee"] + rng.uniform(-10.0, 10.0)
    start = pose_vector(**{**base, **rest, **own})
    upper = np.array([p in _UPPER for p in PARAMS])
    times, poses = [0.0, rng.uniform(0.3, 0.6)], [start, start]
    duration = (frames - 1) / fps
    while times[-1] <= duration + 0.5:
        for k in m.keys:
            target = pose_vector(**{**base, **rest, **own, **k.pose})
            times.append(times[-1] + k.dt / speed)
            poses.append(np.where(upper, start + amp * (target - start), target))
    t = np.arange(frames) / fps
    params = PchipInterpolator(np.array(times), np.array(poses), axis=0)(t)
    return params + _sway(t, rng)


def close_points(motion: str, setting: str, frames: int, fps: float, rng: np.random.Generator,
                 subject: Subject) -> np.ndarray:  # fmt: skip
    """Body points per frame, (frames, N_POINTS, 3) float64, world frame (y up, floor y = 0), metres:
    the motion on the floor, turned by up to 20 degrees from facing the camera."""
    params = close_params(motion, setting, frames, fps, rng)
    proportions = subject.build.proportions()
    pts = ground_contact(points_from_angles(params, subject.height, proportions), subject.height,
                         lift=params[:, PARAM_INDEX["lift"]])  # fmt: skip
    return _turn(pts, rng.uniform(-20.0, 20.0))


def _box(centre, half, yaw: float = 0.0) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    row = np.zeros(N_PARAMS)
    row[0:3] = centre
    row[3:12] = np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]]).reshape(9)
    row[12:15] = half
    return row


def _cone(a, b, ra: float, rb: float) -> np.ndarray:
    row = np.zeros(N_PARAMS)
    row[0:3], row[3:6], row[6], row[7] = a, b, ra, rb
    return row


def _plane(normal, offset: float) -> np.ndarray:
    row = np.zeros(N_PARAMS)
    row[0:3], row[3] = normal, offset
    return row


class _Builder:
    """Scene rows collected in order: the floor first (the renderer's floor-near-feet test reads it so)."""

    def __init__(self):
        self.kinds, self.rows = [], []

    def add(self, kind: int, row: np.ndarray) -> None:
        self.kinds.append(kind)
        self.rows.append(row)

    def scene(self) -> Scene:
        return Scene(np.array(self.kinds, dtype=np.int64), np.array(self.rows))


def _seat_top(points: np.ndarray, subject: Subject) -> float:
    """The seat's height under a seated body: the lowest pelvis over the sequence, less the flesh under it."""
    return float(points[:, _P["pelvis"], 1].min()) - 0.08 * subject.girth * subject.height / REFERENCE_HEIGHT


def _clutter(b: _Builder, rng, x0: float, x1: float, z0: float, z1: float, top: float, n: int) -> None:
    """``n`` objects standing on a surface at height ``top`` over x0..x1, z0..z1: books, boxes, mugs, bottles."""
    for _ in range(n):
        x, z = rng.uniform(x0, x1), rng.uniform(z0, z1)
        kind = rng.integers(0, 4)
        if kind == 0:  # a book or a pile of them
            half = rng.uniform([0.08, 0.01, 0.06], [0.15, 0.05, 0.11])
            b.add(BOX, _box([x, top + half[1], z], half, rng.uniform(-0.5, 0.5)))
        elif kind == 1:  # a box: a speaker, a router, a tissue box
            half = rng.uniform([0.04, 0.04, 0.04], [0.12, 0.12, 0.1])
            b.add(BOX, _box([x, top + half[1], z], half, rng.uniform(-0.8, 0.8)))
        elif kind == 2:  # a mug or a glass
            r, hgt = rng.uniform(0.03, 0.045), rng.uniform(0.08, 0.12)
            b.add(ROUND_CONE, _cone([x, top + r * 0.5, z], [x, top + hgt - r * 0.5, z], r * 0.9, r))
        else:  # a bottle or a lamp's stem
            r, hgt = rng.uniform(0.02, 0.04), rng.uniform(0.18, 0.35)
            b.add(ROUND_CONE, _cone([x, top + r, z], [x, top + hgt - r, z], r, r * 0.6))


def _desk_scene(b: _Builder, points, subject, rng, camera_z: float) -> float:
    """Chair, desk, clutter, maybe a monitor; returns the desk top's height (m)."""
    pelvis = points[0, _P["pelvis"]]
    seat = _seat_top(points, subject)
    b.add(BOX, _box([pelvis[0], seat - 0.03, pelvis[2] - 0.03], [0.24, 0.03, 0.23], rng.uniform(-0.3, 0.3)))
    b.add(BOX, _box([pelvis[0], seat + 0.3, pelvis[2] - 0.25], [0.22, rng.uniform(0.18, 0.3), 0.03]))
    b.add(ROUND_CONE, _cone([pelvis[0], 0.05, pelvis[2] - 0.03], [pelvis[0], seat - 0.06, pelvis[2] - 0.03], 0.03, 0.03))
    hands = np.minimum(points[:, _P["left_hand"], 1], points[:, _P["right_hand"], 1])
    # above the thighs, and low enough that the resting hands are over the top, not in it
    thighs = float(np.max(points[:, [_P["left_knee"], _P["right_knee"]], 1])) + 0.06 * subject.girth
    top = float(np.clip(rng.uniform(0.66, 0.78), thighs + 0.05, max(thighs + 0.05, np.percentile(hands, 10) - 0.01)))
    chest_z = float(points[:, _P["torso"], 2].max()) + 0.1
    near = chest_z + rng.uniform(0.05, 0.22)
    depth = rng.uniform(0.55, 0.85)
    far = near + depth
    width = rng.uniform(1.0, 1.7)
    cx = pelvis[0] + rng.uniform(-0.25, 0.25)
    b.add(BOX, _box([cx, top - 0.015, 0.5 * (near + far)], [0.5 * width, 0.015, 0.5 * depth]))
    if rng.random() < 0.5 or far < camera_z - 0.1:  # a modesty panel (or drawers) on the far side
        b.add(BOX, _box([cx, 0.5 * (top - 0.03), far - 0.02], [0.5 * width, 0.5 * (top - 0.03), 0.012]))
    else:
        for sx in (-1.0, 1.0):
            for zz in (near + 0.04, far - 0.04):
                b.add(BOX, _box([cx + sx * (0.5 * width - 0.04), 0.5 * (top - 0.03), zz], [0.025, 0.5 * (top - 0.03), 0.025]))
    if rng.random() < 0.65:  # a monitor to one side, facing the person
        side = rng.choice([-1.0, 1.0])
        mx = pelvis[0] + side * rng.uniform(0.4, 0.7)
        mz = rng.uniform(near + 0.15, max(near + 0.2, min(far - 0.1, camera_z - 0.3)))
        half = [rng.uniform(0.22, 0.32), rng.uniform(0.15, 0.21), 0.015]
        b.add(BOX, _box([mx, top + 0.12 + half[1], mz], half, side * rng.uniform(0.2, 0.7)))
        b.add(BOX, _box([mx, top + 0.06, mz], [0.02, 0.06, 0.02]))
    _clutter(b, rng, cx - 0.45 * width, cx + 0.45 * width, near + 0.05, far - 0.05, top, int(rng.integers(0, 6)))
    return top


def _sofa_scene(b: _Builder, points, subject, rng, camera_z: float) -> None:
    pelvis = points[0, _P["pelvis"]]
    seat = _seat_top(points, subject)
    half_w = rng.uniform(0.8, 1.1)
    cx = pelvis[0] + rng.uniform(-0.4, 0.4)
    b.add(BOX, _box([cx, 0.5 * seat, pelvis[2] - 0.05], [half_w, 0.5 * seat, 0.42]))
    back_h = seat + rng.uniform(0.4, 0.55)
    back_z = float(points[:, _P["neck"], 2].min()) - 0.12 - 0.14
    b.add(BOX, _box([cx, 0.5 * back_h, back_z], [half_w, 0.5 * back_h, 0.14]))
    for sx in (-1.0, 1.0):
        b.add(BOX, _box([cx + sx * (half_w - 0.1), 0.5 * (seat + 0.2), pelvis[2] - 0.05], [0.1, 0.5 * (seat + 0.2), 0.42]))
    knees_z = float(points[:, [_P["left_knee"], _P["right_knee"]], 2].max())
    near = knees_z + rng.uniform(0.2, 0.45)
    depth = rng.uniform(0.4, 0.7)
    if near + depth < camera_z - 0.25:
        top = rng.uniform(0.35, 0.5)
        b.add(BOX, _box([pelvis[0] + rng.uniform(-0.2, 0.2), 0.5 * top, near + 0.5 * depth],
                        [rng.uniform(0.35, 0.6), 0.5 * top, 0.5 * depth]))  # fmt: skip
        _clutter(b, rng, pelvis[0] - 0.35, pelvis[0] + 0.35, near + 0.05, near + depth - 0.05, top, int(rng.integers(0, 4)))


def _standing_scene(b: _Builder, points, rng, camera_z: float) -> None:
    if rng.random() < 0.5:
        return
    top = rng.uniform(0.85, 0.95)
    near = float(points[:, _P["torso"], 2].max()) + 0.1 + rng.uniform(0.15, 0.35)
    depth = min(rng.uniform(0.5, 0.8), camera_z - 0.15 - near)
    if depth > 0.2:
        x = points[0, _P["pelvis"], 0] + rng.uniform(-0.3, 0.3)
        b.add(BOX, _box([x, 0.5 * top, near + 0.5 * depth], [rng.uniform(0.5, 0.9), 0.5 * top, 0.5 * depth]))
        _clutter(b, rng, x - 0.4, x + 0.4, near + 0.05, near + depth - 0.05, top, int(rng.integers(0, 4)))


def _near_clutter(b: _Builder, points, rng, n: int) -> None:
    """``n`` things standing beside the person, 0.1-0.45 m to a side of the shoulders and within
    0.3 m of the chest's depth (a floor lamp, a plant, a shelf's side, a coat on a stand, a door
    frame): depth edges next to the body at the body's own depth, as in a real room."""
    f = points[0]
    chest = f[_P["torso"]]
    half_width = 0.5 * abs(f[_P["left_shoulder"], 0] - f[_P["right_shoulder"], 0]) + 0.1
    for _ in range(n):
        side = 1.0 if rng.random() < 0.5 else -1.0
        x = chest[0] + side * (half_width + rng.uniform(0.1, 0.45))
        z = chest[2] + rng.uniform(-0.3, 0.3)
        kind = rng.integers(0, 3)
        if kind == 0:  # a floor lamp or a coat stand: a pole, a shade on top
            top = rng.uniform(1.3, 1.8)
            b.add(ROUND_CONE, _cone([x, 0.05, z], [x, top, z], 0.015, 0.015))
            b.add(ROUND_CONE, _cone([x, top, z], [x, top + 0.2, z], rng.uniform(0.1, 0.18), 0.06))
        elif kind == 1:  # a plant or a bin: a round body standing on the floor
            r, top = rng.uniform(0.12, 0.25), rng.uniform(0.5, 1.2)
            b.add(ROUND_CONE, _cone([x, r * 0.5, z], [x, top, z], r * 0.8, r))
        else:  # a shelf's side, a cupboard, a door frame: a tall box
            half = rng.uniform([0.02, 0.6, 0.15], [0.2, 1.0, 0.3])
            b.add(BOX, _box([x + side * half[0], half[1], z], half, rng.uniform(-0.3, 0.3)))


def _cut_height(points: np.ndarray, cut: str, rng) -> float:
    """The body height (world y, m) the image's lower edge passes through, at the first frame."""
    f = points[0]
    pelvis, torso, neck = f[_P["pelvis"], 1], f[_P["torso"], 1], f[_P["neck"], 1]
    if cut == "hips":
        return float(pelvis + rng.uniform(-0.03, 0.05))
    if cut == "waist":
        return float(pelvis + rng.uniform(0.4, 0.6) * (torso - pelvis))
    return float(torso + rng.uniform(0.15, 0.45) * (neck - torso))


def place_close_camera(points_world: np.ndarray, cut_y: float, distance: float, height: float, model,
                       rng: np.random.Generator, side: str | None = None) -> CameraPose:  # fmt: skip
    """A camera ``distance`` metres (horizontally) in front of the chest at ``height``, pitched so
    the image's lower edge passes through the body at height ``cut_y``; with ``side`` ("left",
    "right": of the image) aimed beside the person, so that the chest sees 70-85 % of the way
    from the image's centre to that side and the image's side edge cuts a shoulder and an arm.

    The distance then grows in 5 cm steps until the head stays in the image over the whole
    motion and every hand and elbow is beyond the sensor's near range (plus 8 cm), so the
    arms reaching towards the camera are measured.

    Parameters
    ----------
    points_world : ndarray (T, N_POINTS, 3) float64, world frame (y up), metres
    """
    k = model.intrinsics
    below = np.arctan((model.height - 1 - k.cy) / k.fy)  # the lower edge's angle under the axis
    above = np.arctan(k.cy / k.fy)
    near_range = (KINECT_RANGE if model.name == "kinect" else model.depth_range)[0] + 0.08
    chest = points_world[0, _P["torso"]]
    front_z = float(points_world[:, _P["torso"], 2].max()) + 0.1
    head_top = float(points_world[:, _P["head_top"], 1].max()) + 0.04
    arms = points_world[:, [_P[n] for n in ("left_hand", "right_hand", "left_elbow", "right_elbow",
                                             "left_hand_tip", "right_hand_tip")]].reshape(-1, 3)  # fmt: skip
    yaw = np.deg2rad(rng.uniform(-10.0, 10.0))
    roll = float(rng.uniform(-2.5, 2.5))
    aim_x = float(rng.uniform(-0.12, 0.12))
    # (the person faces +z, the camera looks back at it: a camera moved to +x sees the person to the image's left)
    off = 0.0 if side is None else (1.0 if side == "left" else -1.0) * rng.uniform(0.7, 0.85) * (k.cx / k.fx)
    for _ in range(60):
        if side is not None:
            aim_x = off * distance
        centre = np.array([chest[0] + aim_x + np.sin(yaw) * distance, height, chest[2] + np.cos(yaw) * distance])
        along = max(0.2, centre[2] - front_z)
        pitch = float(np.arctan2(height - cut_y, along) - below)  # down is positive
        forward = np.array([-np.sin(yaw) * np.cos(pitch), -np.sin(pitch), -np.cos(yaw) * np.cos(pitch)])
        rot = look_at(centre, centre + forward, roll)
        pose = CameraPose(rot, centre, distance, height, float(np.rad2deg(pitch)))
        top_y = height - along * np.tan(pitch - above)
        if top_y >= head_top and pose.to_cam(arms)[:, 2].min() >= near_range:
            return pose
        distance += 0.05
    return pose


def joint_visibility(joints_cam: np.ndarray, mask_true: np.ndarray, depth_z: np.ndarray, depth_mm: np.ndarray,
                     intrinsics) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Which joints are in view, and which are visible, in one rendered image.

    Parameters
    ----------
    joints_cam : ndarray (15, 3) float64, camera frame, metres
    mask_true : ndarray (H, W) bool, the person's exact pixels
    depth_z : ndarray (H, W) float64, the true surface's z, metres (inf where none)
    depth_mm : ndarray (H, W) uint16, the measured depth (0: none)
    intrinsics : Intrinsics

    Returns
    -------
    in_view : ndarray (15,) bool, in front of the camera and projecting inside the image
    visible : ndarray (15,) bool, in view, and at least :data:`VISIBLE_FRACTION` of the pixels
        within :data:`VISIBLE_RADIUS_M` of the projection (at the joint's depth; at least 1.5
        px) show the person's measured surface within :data:`VISIBLE_DEPTH_M` of the joint's depth
    """
    h, w = mask_true.shape
    k = intrinsics
    z = joints_cam[:, 2]
    front = z > 0.05
    zs = np.where(front, z, 1.0)
    u = k.fx * joints_cam[:, 0] / zs + k.cx
    v = k.fy * joints_cam[:, 1] / zs + k.cy
    ui, vi = np.floor(u + 0.5), np.floor(v + 0.5)
    in_view = front & (ui >= 0) & (ui < w) & (vi >= 0) & (vi < h)
    visible = np.zeros(len(z), dtype=bool)
    seen = mask_true & (depth_mm > 0)
    for j in np.flatnonzero(in_view):
        r = max(1.5, k.fx * VISIBLE_RADIUS_M / z[j])
        u0, u1 = int(max(0, np.floor(u[j] - r))), int(min(w, np.ceil(u[j] + r) + 1))
        v0, v1 = int(max(0, np.floor(v[j] - r))), int(min(h, np.ceil(v[j] + r) + 1))
        vv, uu = np.mgrid[v0:v1, u0:u1]
        disc = (uu - u[j]) ** 2 + (vv - v[j]) ** 2 <= r * r
        near = seen[v0:v1, u0:u1] & (np.abs(depth_z[v0:v1, u0:u1] - z[j]) <= VISIBLE_DEPTH_M)
        visible[j] = np.count_nonzero(disc & near) >= max(1.0, VISIBLE_FRACTION * np.pi * r * r)
    return in_view, visible


_CAMERA_HEIGHT = {"sofa": (0.5, 1.3), "standing": (0.9, 1.7)}


def make_close_sequence(
    motion: str = "reach",
    setting: str = "desk",
    cut: str = "waist",
    frames: int = 240,
    seed: int = 0,
    sensor: str = "kinect",
    resolution: tuple[int, int] | None = (320, 240),
    distance_range: tuple[float, float] = (0.6, 1.6),
    fps: float = 30.0,
    progress: bool = False,
    side: str | None = None,
    near_clutter: int = 0,
    body: str = "primitives",
    shape=None,
) -> ArraySequence:
    """Render a close-range sequence with per-joint visibility.

    Parameters
    ----------
    motion : a key of :data:`CLOSE_MOTIONS`
    setting : a key of :data:`SETTINGS`
    cut : where the image's lower edge cuts the body: one of :data:`CUTS`
    frames : int
    seed : int, seeds the subject, the motion's variation, the scene, the camera and the noise
    sensor : "kinect", "tof", "kinect-v2" (:func:`.sensors.make_sensor`)
    resolution : (width, height), or None for the sensor's native size
    distance_range : (min, max) metres: the camera's horizontal distance to the chest, chosen
        within it so that the body from the cut up to the head fills 55-95 % of the image's
        height, then grown if the head or a reaching hand would leave the sensor's view or range
    side : None, "left" or "right": the image's side edge cuts the body there too
        (:func:`place_close_camera`)
    near_clutter : int, things standing beside the person at its depth (:func:`_near_clutter`)
    body : "primitives" (default) or "mesh": the person's surface, the ellipsoids and cones of
        :mod:`.body` or the MakeHuman mesh posed by skinning into the motion's points
        (:func:`.generate.pose_subject_mesh`, its shape drawn from a stream of its own seeded by
        ``[seed, 26]``). The scene (chair, desk, sofa, counter), the cut and the camera are laid
        out around the posed rig's points, and the ground-truth joints are the rig's; the main
        random stream draws the same numbers either way, so a primitive sequence is the same
        with or without this argument
    shape : rangetrack.synth.mesh.MeshShape, the mesh body's shape (default: drawn)

    Returns
    -------
    ArraySequence
        As :func:`.generate.make_sequence`'s, with ``extras`` also holding ``joint_in_view`` and
        ``joint_visible`` (T, 15) bool (:func:`joint_visibility`), ``camera_distance`` ()
        float64 metres (horizontal, camera to chest, as placed) and ``body`` () str.

    Raises
    ------
    InputError
        Unknown motion, setting, cut or sensor, bad resolution or frame count.
    """
    if motion not in CLOSE_MOTIONS:
        raise InputError("--motion", f"unknown close-range motion '{motion}', expected one of {', '.join(CLOSE_MOTIONS)}")
    if setting not in SETTINGS:
        raise InputError("--setting", f"unknown setting '{setting}', expected one of {', '.join(SETTINGS)}")
    if cut not in CUTS:
        raise InputError("--cut", f"unknown cut '{cut}', expected one of {', '.join(CUTS)}")
    if int(frames) < 1:
        raise InputError("--frames", f"{frames}, expected a positive number of frames")
    if side not in (None, "left", "right"):
        raise InputError("--side", f"{side!r}, expected left or right (or none)")
    if body not in BODIES:
        raise InputError("--body", f"'{body}', expected one of {', '.join(BODIES)}")
    model = make_sensor(sensor, resolution)
    rng = np.random.default_rng([seed, 26])
    subject = replace(Subject.random(rng), build=Build.random(rng))
    points = close_points(motion, setting, int(frames), fps, rng, subject)
    posed = None
    if body == "mesh":
        posed = pose_subject_mesh(points, subject, [seed, 26], shape)
        points = posed.points
    b = _Builder()
    b.add(PLANE, _plane([0.0, 1.0, 0.0], 0.0))
    back = float(points[..., 2].min())
    # the camera's height: above the desk top (on it or on a monitor), a stand, a robot
    if setting == "desk":
        # the desk is laid out before the camera is placed: for a panel or legs, and the
        # monitor's place, a camera near the middle of the distances will do
        camera_z_guess = float(points[0, _P["torso"], 2]) + float(np.mean(distance_range))
        desk_top = _desk_scene(b, points, subject, rng, camera_z_guess)
        height = desk_top + rng.uniform(0.1, 0.55)
    else:
        height = rng.uniform(*_CAMERA_HEIGHT[setting])
    cut_y = _cut_height(points, cut, rng)
    # near enough that the body from the cut to the head fills 55-95 % of the image's height
    k = model.intrinsics
    span = (model.height - 1 - k.cy) / k.fy + k.cy / k.fy  # image height per metre of distance
    extent = float(points[:, _P["head_top"], 1].max()) + 0.04 - cut_y
    distance = float(np.clip(extent / (rng.uniform(0.55, 0.95) * span) + 0.1, *distance_range))
    pose = place_close_camera(points, cut_y, distance, height, model, rng, side)
    camera_z = float(pose.centre_world[2])
    if setting == "sofa":
        _sofa_scene(b, points, subject, rng, camera_z)
    elif setting == "standing":
        _standing_scene(b, points, rng, camera_z)
    if near_clutter:
        _near_clutter(b, points, np.random.default_rng([seed, 26, 1]), int(near_clutter))
    b.add(PLANE, _plane([0.0, 0.0, 1.0], back - rng.uniform(0.5, 2.0)))
    scene = b.scene()
    if posed is None:
        body_kinds, body_params = body_primitives(points, subject)
    else:
        body_kinds, body_params = np.zeros(0, dtype=np.int64), np.zeros((points.shape[0], 0, N_PARAMS))
    kinds, params_cam = scene_primitives(body_kinds, body_params, scene, pose)
    feet_cam = pose.to_cam(points[:, [_P[n] for n in ("left_foot", "right_foot", "left_toe", "right_toe")]])
    joints = pose.to_cam(points[:, :N_JOINTS])
    t_count, h, w = points.shape[0], model.height, model.width
    depth_mm = np.zeros((t_count, h, w), dtype=np.uint16)
    mask = np.zeros((t_count, h, w), dtype=bool)
    mask_true = np.zeros((t_count, h, w), dtype=np.uint8)
    in_view = np.zeros((t_count, N_JOINTS), dtype=bool)
    visible = np.zeros((t_count, N_JOINTS), dtype=bool)
    name = f"close_{setting}_{motion}_{cut}{'' if side is None else '_' + side}_s{seed}_{model.name}"
    for t in tqdm(range(t_count), desc=f"render {name}", disable=not progress, leave=False):
        meshes = None if posed is None else [(pose.to_cam(posed.vertices[t].astype(np.float64)), posed.faces, posed.face_part)]
        shot = render_frame(kinds, params_cam[t], model, feet_cam[t], rng, meshes=meshes)
        depth_mm[t], mask[t], mask_true[t] = shot.depth_mm, shot.mask, shot.mask_true
        in_view[t], visible[t] = joint_visibility(joints[t], shot.mask_true, shot.depth_z, shot.depth_mm,
                                                  model.intrinsics)  # fmt: skip
    cam_from_world = np.concatenate([pose.cam_from_world, pose.translation[:, None]], axis=1)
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
            "joint_in_view": in_view,
            "joint_visible": visible,
            "camera_distance": np.float64(pose.distance),
            "body": np.array(body),
        },
    )


__all__ = ["CLOSE_MOTIONS", "CUTS", "SETTINGS", "close_params", "joint_visibility", "make_close_sequence",
           "place_close_camera"]  # fmt: skip
