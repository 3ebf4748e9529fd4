"""Motions: procedural ones for the paper's hard cases, and motion capture (BVH).

Each procedural motion is a list of key poses (joint angles of :mod:`.skeleton`) with durations.
A sequence starts in the reset pose (standing, facing the camera, arms slightly away from the
body), holds it for about half a second, moves into the motion over about 0.5-1 s, and then
repeats the motion's cycle until the requested length. Key poses are joined by monotone cubic
(PCHIP) interpolation, so angles are smooth and never overshoot the key values; a per-seed speed
and amplitude variation keeps two sequences of the same motion from being identical. Every
frame is then lowered onto the floor at its lowest body point (:func:`.skeleton.ground_contact`),
so feet, knees, hands or the pelvis rest on the floor as the pose calls for.

Motion capture names (``cmu_131_01`` ...) resolve to ``scaled_131_01.bvh``: the clips bundled
with the package (:func:`rangetrack.resources.mocap_files`, CMU subject 131), then the ``*.bvh``
files of ``$RANGETRACK_MOCAP_DIR`` when set (a file there named like a bundled one replaces it).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from importlib.resources import as_file
from importlib.resources.abc import Traversable
from pathlib import Path

import numpy as np
from scipy.interpolate import PchipInterpolator

from ..errors import InputError
from ..resources import mocap_files
from .bvh import points_from_bvh, read_bvh
from .skeleton import PARAM_INDEX, PARAMS, POINT_INDEX, ground_contact, points_from_angles, pose_vector


@dataclass(frozen=True)
class Key:
    """A key pose reached ``dt`` seconds after the previous key.

    ``pose`` maps parameters of :data:`.skeleton.PARAMS` to values (degrees, metres); the others
    keep the reset pose :data:`.skeleton.NEUTRAL`.
    """

    dt: float
    pose: dict


@dataclass(frozen=True)
class ProceduralMotion:
    """A motion built from key poses.

    Attributes
    ----------
    name : str
    difficulty : "easy", "medium" or "hard" (for balancing benchmark splits)
    enter : list of Key, from the reset pose into the motion (played once)
    cycle : list of Key, repeated until the sequence is long enough
    exact : tuple of str, parameters kept out of the amplitude variation (turns, travel)
    description : str
    """

    name: str
    difficulty: str
    enter: tuple
    cycle: tuple
    exact: tuple = ()
    description: str = ""

    def params(self, frames: int, fps: float, rng: np.random.Generator) -> np.ndarray:
        """Joint angles per frame, ndarray (frames, len(PARAMS)) float64."""
        speed = rng.uniform(0.85, 1.15)
        amp = rng.uniform(0.9, 1.1)
        neutral = pose_vector()
        exact = np.array([p in self.exact or p in ("root_x", "root_z", "lift") for p in PARAMS])

        def vec(pose: dict) -> np.ndarray:
            v = pose_vector(**pose)
            dev = (v - neutral) * amp
            return np.where(exact, v, neutral + dev)

        times = [0.0, rng.uniform(0.4, 0.7)]
        poses = [neutral, neutral]
        duration = (frames - 1) / fps
        for k in self.enter:
            times.append(times[-1] + k.dt / speed)
            poses.append(vec(k.pose))
        while times[-1] <= duration + 0.5:
            for k in self.cycle:
                times.append(times[-1] + k.dt / speed)
                poses.append(vec(k.pose))
        t = np.arange(frames) / fps
        params = PchipInterpolator(np.array(times), np.array(poses), axis=0)(t)
        return params + _sway(t, rng)

    def points(self, frames: int, fps: float, rng: np.random.Generator, height: float,
               proportions: dict | None = None) -> np.ndarray:
        """Body points per frame: ndarray (frames, N_POINTS, 3), world frame (y up, floor y=0), metres
        (``proportions``: :func:`.skeleton.points_from_angles`'s)."""
        params = self.params(frames, fps, rng)
        pts = points_from_angles(params, height, proportions)
        return ground_contact(pts, height, lift=params[:, PARAM_INDEX["lift"]])


#: Amplitudes of the idle sway laid over every procedural motion (degrees; metres for root).
SWAY = {"spine_bend": 2.0, "spine_side": 1.5, "spine_twist": 2.0, "head_pitch": 3.0, "head_yaw": 4.0,
        "l_sh_flex": 3.0, "l_sh_abd": 2.0, "l_elbow": 3.0, "r_sh_flex": 3.0, "r_sh_abd": 2.0,
        "r_elbow": 3.0, "root_x": 0.01, "root_z": 0.01}  # fmt: skip


def _sway(t: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Small slow random movement (0.1-0.5 Hz sinusoids), so no pose is ever frozen.

    It fades in over the first 0.3 s: frame 0 is exactly the reset pose.
    """
    out = np.zeros((t.size, len(PARAMS)))
    fade = np.clip(t / 0.3, 0.0, 1.0)
    for name, amp in SWAY.items():
        freq = rng.uniform(0.1, 0.5, 2)
        phase = rng.uniform(0, 2 * np.pi, 2)
        wave = np.sin(2 * np.pi * freq[0] * t + phase[0]) + np.sin(2 * np.pi * freq[1] * t + phase[1])
        out[:, PARAM_INDEX[name]] = 0.5 * amp * fade * wave
    return out


def _waves(side: str, n: int, period: float = 0.5) -> list:
    c = side[0]
    up = {f"{c}_sh_abd": 100.0, f"{c}_sh_twist": 90.0, f"{c}_elbow": 85.0, f"{c}_sh_flex": 10.0}
    keys = [Key(0.8, up)]
    for i in range(n):
        keys.append(Key(period / 2, {**up, f"{c}_elbow": 55.0 if i % 2 == 0 else 115.0}))
    keys += [Key(0.3, up), Key(0.7, {}), Key(0.5, {})]
    return keys


_STANCE_WIDE = {"l_hip_abd": 12.0, "r_hip_abd": 12.0, "l_knee": 18.0, "r_knee": 18.0,
                "pitch": 12.0, "l_hip_flex": 20.0, "r_hip_flex": 20.0}  # fmt: skip
_GUARD = {"l_sh_flex": 45.0, "r_sh_flex": 45.0, "l_elbow": 105.0, "r_elbow": 105.0,
          "l_sh_abd": 20.0, "r_sh_abd": 20.0}  # fmt: skip


def _kick(side: str) -> list:
    c = side[0]
    chamber = {**_GUARD, f"{c}_hip_flex": 80.0, f"{c}_knee": 95.0, "spine_bend": -8.0}
    extend = {**_GUARD, f"{c}_hip_flex": 88.0, f"{c}_knee": 8.0, f"{c}_ankle": 35.0, "spine_bend": -14.0}
    return [Key(0.35, chamber), Key(0.15, extend), Key(0.2, chamber), Key(0.35, _GUARD), Key(0.5, _GUARD)]


def _cartwheel(direction: float) -> list:
    star = {"l_sh_abd": 165.0, "r_sh_abd": 165.0, "l_hip_abd": 28.0, "r_hip_abd": 28.0}
    spread = {**star, "l_hip_abd": 45.0, "r_hip_abd": 45.0, "l_elbow": 0.0, "r_elbow": 0.0}
    travel = -1.1 * direction
    start_roll = 0.0 if direction > 0 else 360.0
    x0 = 0.0 if direction > 0 else -1.1
    keys = [Key(0.8, {**star, "roll": start_roll, "root_x": x0})]
    for q in range(1, 5):
        keys.append(
            Key(0.38, {**spread, "roll": start_roll + direction * 90.0 * q, "root_x": x0 + travel * q / 4})
        )
    end = {"roll": start_roll + direction * 360.0, "root_x": x0 + travel}
    keys += [Key(0.5, {**star, **end}), Key(0.8, end), Key(0.6, end)]
    return keys


def _tip_over(direction: float) -> list:
    """Tipping over sideways (about the camera's view axis) to lie on the floor, and back up."""
    brace = {"l_sh_abd": 70.0, "r_sh_abd": 70.0, "l_elbow": 15.0, "r_elbow": 15.0, "l_hip_abd": 15.0,
             "r_hip_abd": 15.0}  # fmt: skip
    lean = {**brace, "roll": 35.0 * direction, "spine_side": -15.0 * direction}
    down = {**brace, "roll": 85.0 * direction, "head_pitch": -10.0}
    return [Key(0.8, lean), Key(0.7, down), Key(1.0, down), Key(0.9, lean), Key(0.7, {}), Key(0.6, {})]


_SQUAT = {"pitch": 35.0, "l_hip_flex": 135.0, "r_hip_flex": 135.0, "l_knee": 130.0, "r_knee": 130.0,
          "l_ankle": -30.0, "r_ankle": -30.0, "l_sh_flex": 50.0, "r_sh_flex": 50.0, "spine_bend": 10.0,
          "root_z": -0.1}  # fmt: skip
_SIT = {"pitch": -8.0, "l_hip_flex": 80.0, "r_hip_flex": 80.0, "l_knee": 25.0, "r_knee": 25.0,
        "l_ankle": 10.0, "r_ankle": 10.0, "l_sh_flex": -25.0, "r_sh_flex": -25.0, "l_sh_abd": 18.0,
        "r_sh_abd": 18.0, "spine_bend": 12.0, "root_z": -0.35}  # fmt: skip

_ARMS_UP = {"l_sh_flex": 172.0, "r_sh_flex": 172.0, "l_sh_abd": 8.0, "r_sh_abd": 8.0, "l_elbow": 0.0, "r_elbow": 0.0}


def _handstand(lead: str) -> list:
    c, o = lead[0], ("r" if lead[0] == "l" else "l")
    lunge = {**_ARMS_UP, "pitch": 80.0, f"{c}_hip_flex": 95.0, f"{c}_knee": 40.0, f"{o}_hip_flex": -5.0,
             "head_pitch": -30.0}  # fmt: skip
    kick = {**_ARMS_UP, "pitch": 135.0, f"{c}_hip_flex": 70.0, f"{c}_knee": 30.0, f"{o}_hip_flex": -20.0,
            "head_pitch": -35.0}  # fmt: skip
    inverted = {**_ARMS_UP, "pitch": 180.0, "head_pitch": -35.0, "l_ankle": 30.0, "r_ankle": 30.0,
                "l_hip_abd": 6.0, "r_hip_abd": 6.0}  # fmt: skip
    sway = {**inverted, "pitch": 172.0, "l_hip_flex": 10.0, "r_hip_flex": 10.0}
    return [
        Key(0.8, _ARMS_UP), Key(0.9, lunge), Key(0.5, kick), Key(0.5, inverted), Key(0.8, sway),
        Key(0.8, inverted), Key(0.5, kick), Key(0.5, lunge), Key(0.9, _ARMS_UP), Key(0.8, {}), Key(0.6, {}),
    ]  # fmt: skip


def _tennis() -> list:
    ready = {**_STANCE_WIDE, "r_sh_flex": 35.0, "r_elbow": 60.0, "l_sh_flex": 35.0, "l_elbow": 70.0,
             "l_sh_hadd": 25.0, "r_sh_hadd": 15.0}  # fmt: skip
    back = {**_STANCE_WIDE, "spine_twist": -55.0, "yaw": -25.0, "r_sh_abd": 75.0, "r_sh_hadd": -45.0,
            "r_elbow": 35.0, "r_sh_flex": 10.0, "l_sh_flex": 60.0, "l_sh_hadd": 50.0, "l_elbow": 30.0}  # fmt: skip
    contact = {**_STANCE_WIDE, "spine_twist": 10.0, "yaw": 0.0, "r_sh_abd": 70.0, "r_sh_hadd": 20.0,
               "r_elbow": 20.0, "r_sh_flex": 20.0, "l_sh_flex": 30.0, "l_elbow": 60.0}  # fmt: skip
    follow = {**_STANCE_WIDE, "spine_twist": 50.0, "yaw": 25.0, "r_sh_flex": 95.0, "r_sh_hadd": 85.0,
              "r_elbow": 75.0, "r_sh_abd": 20.0, "l_sh_flex": 15.0, "l_elbow": 80.0}  # fmt: skip
    return [Key(0.7, back), Key(0.25, back), Key(0.2, contact), Key(0.22, follow), Key(0.3, follow),
            Key(0.8, ready), Key(0.5, ready)]  # fmt: skip


def _pirouette(direction: float, passe: str) -> list:
    """A full turn on one leg (the other drawn up, its foot at the knee), arms rounded in front,
    in 90-degree keys, held, then turned back the other way."""
    c = passe[0]
    arms = {"l_sh_flex": 70.0, "r_sh_flex": 70.0, "l_sh_hadd": 40.0, "r_sh_hadd": 40.0, "l_elbow": 70.0,
            "r_elbow": 70.0}  # fmt: skip
    turn = {**arms, f"{c}_hip_flex": 55.0, f"{c}_hip_abd": 40.0, f"{c}_hip_twist": 35.0, f"{c}_knee": 120.0}
    keys = [Key(0.6, {**arms, "l_knee": 15.0, "r_knee": 15.0})]
    for q in range(1, 5):
        keys.append(Key(0.3, {**turn, "yaw": direction * 90.0 * q}))
    keys += [Key(0.5, {**arms, "yaw": direction * 360.0}), Key(0.5, {"yaw": direction * 360.0})]
    for q in range(3, -1, -1):
        keys.append(Key(0.3, {**turn, "yaw": direction * 90.0 * q}))
    keys += [Key(0.5, arms), Key(0.5, {})]
    return keys


def _stride(side: str, swing: float = 1.0) -> dict:
    """A walking stride with the ``side`` leg forward (arms swinging against the legs)."""
    c, o = side[0], ("r" if side[0] == "l" else "l")
    return {f"{c}_hip_flex": 25.0 * swing, f"{c}_knee": 10.0, f"{o}_hip_flex": -15.0 * swing, f"{o}_knee": 35.0,
            f"{o}_sh_flex": 20.0 * swing, f"{c}_sh_flex": -15.0 * swing, "l_elbow": 20.0, "r_elbow": 20.0}  # fmt: skip


def _walk_away(direction: float) -> list:
    """Turning round (by ``direction`` x 180 degrees), walking four strides away from the camera,
    turning round again the same way and walking back."""
    keys = [Key(0.5, {**_stride("left", 0.5), "yaw": direction * 90.0}),
            Key(0.5, {**_stride("right", 0.5), "yaw": direction * 180.0})]  # fmt: skip
    for k in range(4):
        keys.append(Key(0.5, {**_stride("left" if k % 2 == 0 else "right"), "yaw": direction * 180.0,
                              "root_z": -0.4 * (k + 1)}))  # fmt: skip
    keys += [Key(0.5, {**_stride("left", 0.5), "yaw": direction * 270.0, "root_z": -1.7}),
             Key(0.5, {**_stride("right", 0.5), "yaw": direction * 360.0, "root_z": -1.8})]  # fmt: skip
    for k in range(4):
        keys.append(Key(0.5, {**_stride("left" if k % 2 == 0 else "right"), "yaw": direction * 360.0,
                              "root_z": -1.8 + 0.45 * (k + 1)}))  # fmt: skip
    return keys + [Key(0.5, {"yaw": direction * 360.0}), Key(0.4, {"yaw": direction * 360.0})]


def _turn_around(direction: float) -> list:
    """Turning round in place (``direction`` x 180 degrees, stepping), reaching up and down with
    the back to the camera, and turning back."""
    reach = {"r_sh_flex": 150.0, "r_elbow": 20.0, "l_sh_abd": 45.0, "l_elbow": 30.0}
    low = {"spine_bend": 40.0, "pitch": 25.0, "l_hip_flex": 25.0, "r_hip_flex": 25.0, "l_sh_flex": 60.0,
           "r_sh_flex": 60.0, "l_knee": 20.0, "r_knee": 20.0}  # fmt: skip
    half = direction * 180.0
    return [Key(0.45, {**_stride("left", 0.4), "yaw": half / 2}), Key(0.45, {"yaw": half}),
            Key(0.8, {**reach, "yaw": half}), Key(0.6, {**reach, "yaw": half}), Key(0.9, {**low, "yaw": half}),
            Key(0.6, {**low, "yaw": half}), Key(0.8, {"yaw": half}),
            Key(0.45, {**_stride("right", 0.4), "yaw": half / 2}), Key(0.45, {}), Key(0.6, {})]  # fmt: skip


def _roll(direction: float) -> list:
    """A tucked roll about the body's left-right axis (``direction`` -1: backwards, over the
    shoulders; +1 forwards), on the floor at the body's lowest point, from a squat to a squat."""
    tuck = {"l_hip_flex": 125.0, "r_hip_flex": 125.0, "l_knee": 130.0, "r_knee": 130.0, "spine_bend": 35.0,
            "head_pitch": 35.0, "l_sh_flex": 60.0, "r_sh_flex": 60.0, "l_elbow": 100.0, "r_elbow": 100.0,
            "l_ankle": 30.0, "r_ankle": 30.0}  # fmt: skip
    start = 0.0 if direction < 0 else -360.0
    squat = {**_SQUAT, "pitch": start + 35.0}
    keys = [Key(0.7, squat), Key(0.4, {**tuck, "pitch": start})]
    for q in range(1, 5):
        keys.append(Key(0.3, {**tuck, "pitch": start + direction * 90.0 * q}))
    end = start + direction * 360.0
    return keys + [Key(0.4, {**_SQUAT, "pitch": end + 35.0}), Key(0.7, {"pitch": end}), Key(0.5, {"pitch": end})]


_CROSS = {"l_sh_flex": 80.0, "r_sh_flex": 80.0, "l_sh_hadd": 25.0, "r_sh_hadd": 25.0, "l_sh_twist": -90.0,
          "r_sh_twist": -90.0, "l_elbow": 100.0, "r_elbow": 100.0, "l_sh_abd": 0.0, "r_sh_abd": 0.0}  # fmt: skip
_OPEN = {"l_sh_abd": 80.0, "r_sh_abd": 80.0, "l_elbow": 20.0, "r_elbow": 20.0}
_BEND = {"pitch": 55.0, "l_hip_flex": 55.0, "r_hip_flex": 55.0, "spine_bend": 35.0, "l_sh_flex": 80.0,
         "r_sh_flex": 80.0, "l_knee": 8.0, "r_knee": 8.0, "root_z": -0.08, "head_pitch": -20.0}  # fmt: skip

PROCEDURAL: dict[str, ProceduralMotion] = {
    m.name: m
    for m in (
        ProceduralMotion("wave", "easy", (), tuple(_waves("right", 6) + _waves("left", 6)),
                         description="waving with one hand, then the other"),
        ProceduralMotion("arms_cross", "medium", (),
                         (Key(1.0, _CROSS), Key(0.8, _CROSS), Key(0.9, _OPEN), Key(0.5, _OPEN), Key(0.8, {}),
                          Key(0.5, {})), description="arms crossing in front of the body"),
        ProceduralMotion("bend_forward", "medium", (),
                         (Key(1.2, _BEND), Key(0.8, _BEND), Key(1.2, {}), Key(0.6, {})),
                         description="bending forward at the hips, arms hanging"),
        ProceduralMotion("turn_sideways", "hard", (),
                         (Key(1.2, {"yaw": 90.0}), Key(0.8, {"yaw": 90.0}), Key(1.2, {}), Key(0.5, {}),
                          Key(1.2, {"yaw": -90.0}), Key(0.8, {"yaw": -90.0}), Key(1.2, {}), Key(0.5, {})),
                         exact=("yaw",), description="turning sideways to the camera and back (self-occlusion)"),
        ProceduralMotion("kick", "hard", (Key(0.6, _GUARD),), tuple(_kick("right") + _kick("left")),
                         description="front kicks, alternating legs, arms in guard"),
        ProceduralMotion("tennis_swing", "hard", (Key(0.8, {**_STANCE_WIDE, "r_sh_flex": 35.0, "r_elbow": 60.0,
                         "l_sh_flex": 35.0, "l_elbow": 70.0}),), tuple(_tennis()), exact=("yaw",),
                         description="fast forehand swings with torso twist"),
        ProceduralMotion("sit_floor", "hard", (),
                         (Key(1.3, _SQUAT), Key(1.0, _SIT), Key(2.0, _SIT), Key(1.0, _SQUAT), Key(1.2, {}),
                          Key(0.8, {})), description="sitting down on the floor and standing up"),
        ProceduralMotion("hand_stand", "hard", (), tuple(_handstand("left") + _handstand("right")),
                         exact=("pitch",), description="kicking up into a hand stand and back down"),
        ProceduralMotion("cartwheel", "hard", (), tuple(_cartwheel(1.0) + _cartwheel(-1.0)),
                         exact=("roll",), description="cart-wheels to the side and back"),
        ProceduralMotion("pirouette", "hard", (), tuple(_pirouette(1.0, "left") + _pirouette(-1.0, "right")),
                         exact=("yaw",), description="full turns on one leg, to the left and back, then to "
                         "the right and back (the facing changes all the way round)"),
        ProceduralMotion("walk_away", "hard", (), tuple(_walk_away(1.0) + _walk_away(-1.0)), exact=("yaw",),
                         description="turning round, walking away from the camera, turning round again and "
                         "walking back"),
        ProceduralMotion("turn_around", "hard", (), tuple(_turn_around(1.0) + _turn_around(-1.0)),
                         exact=("yaw",), description="turning round in place, reaching up and bending down "
                         "with the back to the camera, and turning back, to either side"),
        ProceduralMotion("back_roll", "hard", (), tuple(_roll(-1.0) + _roll(1.0)), exact=("pitch",),
                         description="a tucked backward roll from a squat to a squat, then a forward roll back "
                         "(upside down and facing every way on the way)"),
        ProceduralMotion("tip_over", "hard", (), tuple(_tip_over(1.0) + _tip_over(-1.0)),
                         exact=("roll",), description="tipping over sideways to lie on the floor, and "
                         "back up, to either side (for tuning: the body rotates in the image plane)"),
    )
}  # fmt: skip


def _motion_name(stem: str) -> str:
    """``scaled_131_01`` (a BVH file's stem) -> ``cmu_131_01``."""
    return "cmu_" + (stem[len("scaled_") :] if stem.startswith("scaled_") else stem)


def mocap_motions() -> dict[str, Traversable]:
    """Motion capture motions found: name (``cmu_131_01``) -> BVH file.

    The bundled clips, then those of ``$RANGETRACK_MOCAP_DIR`` (a folder of ``*.bvh`` files).
    The user's files are ``Path`` objects, the bundled ones package resources (``Traversable``,
    a real path in an installed package; :func:`importlib.resources.as_file` gives one always).
    """
    out: dict[str, Traversable] = {_motion_name(stem): f for stem, f in mocap_files().items()}
    env = os.environ.get("RANGETRACK_MOCAP_DIR")
    if env:
        if not Path(env).is_dir():
            raise InputError("$RANGETRACK_MOCAP_DIR", f"'{env}' is not a folder, expected a folder of .bvh files")
        for f in sorted(Path(env).glob("*.bvh")):
            out[_motion_name(f.stem)] = f
    return out


def list_motions() -> list[str]:
    """Names of every available motion: the procedural ones, then the motion capture ones."""
    return list(PROCEDURAL) + list(mocap_motions())


def bvh_points(path: str | os.PathLike, fps: float = 30.0) -> np.ndarray:
    """Body points of a BVH file resampled to ``fps``, standing on the floor y = 0.

    The floor is put under the body's own feet: a standing ankle is at the skeleton's ankle
    height (:data:`.skeleton.PROPORTIONS`) above it. The standing ankle height is the 5th
    percentile over the clip of the lower ankle (toe end sites are too noisy in mocap data).

    Returns
    -------
    points_world : ndarray (T, N_POINTS, 3) float64, y up, metres, the file's scale
    """
    from .skeleton import PROPORTIONS

    pts = points_from_bvh(read_bvh(path), fps=fps)
    if not np.isfinite(pts).all():
        raise InputError(path, "BVH motion gives non-finite joint positions")
    P = POINT_INDEX
    ankle = np.percentile(np.minimum(pts[:, P["left_foot"], 1], pts[:, P["right_foot"], 1]), 5)
    k = PROPORTIONS["ankle_height"]
    stature = (pts[0, P["head_top"], 1] - ankle) / (1.0 - k)  # the subject starts standing
    pts[:, :, 1] -= ankle - k * stature
    return pts


def motion_points(
    name: str | None, bvh: str | os.PathLike | None, frames: int | None, fps: float, rng: np.random.Generator,
    height: float, build=None,
) -> np.ndarray:
    """Body points of a named motion or a BVH file, scaled to ``height``.

    ``frames`` None (motion capture only) keeps the whole clip.  ``build``
    (:class:`rangetrack.synth.body.Build`, None: the motion's own proportions) gives a procedural
    skeleton its proportions and retargets a motion capture clip (:func:`.body.retarget`).

    Returns
    -------
    points_world : ndarray (T, N_POINTS, 3) float64, world frame (y up, floor y = 0), metres;
        T = ``frames``, or fewer for a motion capture clip that is shorter.
    """
    if bvh is None:
        if name in PROCEDURAL:
            return PROCEDURAL[name].points(frames, fps, rng, height, None if build is None else build.proportions())
        mocap = mocap_motions()
        if name not in mocap:
            raise InputError("--motion", f"unknown motion '{name}', expected one of {', '.join(list_motions())}")
        with as_file(mocap[name]) as path:
            pts = bvh_points(path, fps)[:frames]
    else:
        pts = bvh_points(bvh, fps)[:frames]
    P = POINT_INDEX
    stature = pts[0, P["head_top"], 1]
    pts = pts * (height / stature)
    if build is not None:
        from .body import retarget  # noqa: PLC0415 - body imports skeleton, as this module does

        pts = retarget(pts, build)
    return pts


__all__ = ["PROCEDURAL", "ProceduralMotion", "list_motions", "mocap_motions", "motion_points"]
