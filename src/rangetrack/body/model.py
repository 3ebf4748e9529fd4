"""The prototypical capsule human: joints, capsules, links, the reset pose and the arm library.

Where the numbers come from
---------------------------
Everything is read from the MuJoCo CMU humanoid ``dm_control_humanoid_CMU_V2020.xml`` (package
data, :func:`rangetrack.resources.body_xml`; ``$RANGETRACK_BODY_XML`` names another) by forward
kinematics of its rest pose (body ``pos``/``quat`` chained from the root; the rest pose is a
T-pose with the legs spread 20 degrees):

- joint centres (metres, XML frame x = subject's left, y = up, z = forward): hips = ``lfemur`` /
  ``rfemur`` bodies, knees = ``ltibia``, ankles = ``lfoot``, shoulders = ``lhumerus``, elbows =
  ``lradius``, wrists = ``lhand`` (the rig's ``lwrist`` bone is the distal forearm); neck = midpoint of the shoulders (it coincides with the
  ``upperneck`` body); head = centre of the ``head`` geom; torso = midway between the neck and
  the centre of the hips (the canonical convention of the project).
- bone lengths: the distances between those centres, so lengths do not depend on the pose;
  except that the elbow is placed on the shoulder-wrist line at Winter's ratio (upper arm
  0.186 : forearm 0.146 of the body height), since the rig's split of the arm is not anatomical.
- radii: the capsule ``size[0]`` of the geoms: head 0.095, upperneck 0.05, thorax 0.095,
  upperback 0.09, root 0.1, femur 0.07 (0.085 at the top), tibia 0.04, humerus 0.042, radius
  0.03, hand ellipsoid 0.035-0.045.  Torso capsules are placed at the XML geoms' heights.

The XML's humanoid is a simulation body, not a measured one: its trunk is thinner than people's
(a capsule model fitted to a real trunk's front puts the joints in front of the real ones: 5-6
cm on MakeHuman's mesh bodies, 2-3 cm on the primitive ones, ``benchmarks/bench_joint_bias.py``),
its shoulders sit level with the base of the neck.  :data:`PROTOTYPE_GEOMETRY` (a
:class:`BodyGeometry`) moves those towards people's; ``BodyGeometry.xml()`` is the XML's body
as it is, the prototype of earlier versions.

The model's state is the 15 canonical joints in camera coordinates.  A capsule's two end points
are fixed affine combinations of up to three joints (weights found once from the reference
pose), so the torso can have volume and the hands can extend beyond the wrists without extra
state.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ._kernels import body_axes, capsule_capsule_distance, rigid_trunk_into, toe_facing_cues, trunk_twist_cos
from ..joints import JOINT_NAMES
from ..resources import BODY_XML, data_path

#: The model's joints: the 15 canonical ones, then the toe tips (the feet point forward, which no
#: affine combination of the canonical joints can express).
MODEL_JOINT_NAMES: tuple[str, ...] = JOINT_NAMES + ("left_toe", "right_toe")
JI: dict[str, int] = {n: i for i, n in enumerate(MODEL_JOINT_NAMES)}
N_MODEL_JOINTS = len(MODEL_JOINT_NAMES)
#: How far below the ankle centre the foot capsule starts, along the shank (metres), in the
#: XML's body (:attr:`BodyGeometry.heel_drop` is the prototype's).
HEEL_DROP = 0.03
UPPER_ARM_FRACTION = 0.186 / (0.186 + 0.146)
TRUNK = {"neck", "torso", "left_shoulder", "right_shoulder", "left_hip", "right_hip"}

#: MuJoCo XML frame (x left, y up, z forward) -> camera frame of a subject facing the camera
#: (x right = subject's left, y down, z away from the camera).
CAM_FROM_XML = np.diag([1.0, -1.0, -1.0])

#: Number of joints an end point of a capsule may combine.
ANCHORS = 3


@dataclass(frozen=True)
class BodyGeometry:
    """Where the prototype departs from the humanoid XML: its trunk's proportions and girth, the
    upper arm and the heel (metres at scale h = 1, the XML body's size, 1.70 m tall).

    The XML's capsule humanoid is a simulation body, not a measured one; these bring its joints
    and surfaces to where people's are (every default is a measured figure: see each field).
    ``BodyGeometry.xml()`` is the XML's own body (the prototype of earlier versions).

    Attributes
    ----------
    shoulder_drop : float
        The shoulder joints lie this far below the XML's (which sit level with the base of the
        neck), the arms moving with them.
    neck_rise : float
        The neck joint lies this far above the shoulders' midpoint (the XML: level with them).
    head_rise : float
        The head's centre (and its capsule) this far above the XML's.
    hip_rise : float
        The hip joints this far above the XML's, the legs moving with them.
    hip_half_width : float or None
        Lateral distance of each hip joint from the midline (None: the XML's).
    upper_arm : float or None
        Shoulder-to-elbow length, the forearm keeping its own (None: Winter's ratio of the XML's
        shoulder-to-wrist line, :data:`UPPER_ARM_FRACTION`).
    trunk_radii : tuple of 3 floats or None
        Radii of the chest, belly and pelvis capsules (None: the XML geoms').
    trunk_half : tuple of 3 floats
        Half-lengths of the chest, belly and pelvis capsules (they lie across the body).
    heel_drop : float
        How far below the ankle centre the foot capsule starts, along the shank.
    """

    shoulder_drop: float = 0.0
    neck_rise: float = 0.0
    head_rise: float = 0.0
    hip_rise: float = 0.0
    hip_half_width: float | None = None
    upper_arm: float | None = None
    trunk_radii: tuple | None = None
    trunk_half: tuple = (0.06, 0.06, 0.07)
    heel_drop: float = 0.03

    @classmethod
    def xml(cls) -> "BodyGeometry":
        """The humanoid XML's body as it is (the prototype of versions before the mesh bodies)."""
        return cls()


#: The prototype's departures from the XML (:class:`BodyGeometry`).  Measured, not tuned: the
#: trunk capsules as deep and as wide as the two synthetic bodies' trunks at the capsules'
#: heights (MakeHuman's mesh, mean of 10 shapes, and the primitive body at girth 1, 1.75 m tall:
#: half-depths 9.7 / 10.8 cm at the chest, 9.5 / 10.2 at the belly, 10.5 / 11.2 at the pelvis,
#: against the XML's 8.3, 7.9, 8.8 after ``optimiser.radius_scale``; half-widths 15.7 / 15.8,
#: 13.9 / 13.8, about 16 / 16.8), so radii (0.116, 0.112, 0.12) and half-lengths (0.054,
#: 0.039, 0.057) at h = 1; the joints halfway from the XML's towards where both bodies put them
#: (fractions of the height: shoulders 0.131-0.133 above the torso joint, the XML 0.154; neck
#: 0.012 above the shoulders, the XML level with them; head centre 0.26-0.273, the XML 0.259;
#: hips 0.143-0.145 below it, the XML 0.154, and 0.05-0.061 from the midline, the XML 0.060;
#: upper arm 0.146 (the mesh rig) and 0.186 (Winter's, the primitive skeleton), the XML 0.181:
#: 0.173 keeps both within the link tolerance), the hips all the way.  Tune splits (pooled
#: fraction of joints within 10 cm, mesh bodies / primitive bodies; ``python
#: benchmarks/tune_tracker.py SET --body ...``): the XML's body 0.835 / 0.930; the trunk alone
#: 0.848 / 0.930; the joints all the way (shoulders 0.036 lower, neck 0.02 above them, head 0.012
#: up, upper arm 0.282) 0.879 / 0.917; these 0.874 / 0.924; these with the XML's upper arm 0.879 /
#: 0.920; the heel 0.05 below the ankle (with the joints all the way) 0.880 on mesh bodies, not
#: kept.  The mean joint error on the mesh tune split 7.1 -> 6.3 cm.  Test splits (checked once):
#: mesh bodies 0.773 -> 0.841, primitive bodies 0.877 -> 0.874; the close split (``rangetrack
#: synth --benchmark DIR --only close``) swings either way: close/tune 0.552 -> 0.496, close/test
#: 0.438 -> 0.473.
PROTOTYPE_GEOMETRY = BodyGeometry(shoulder_drop=0.018, neck_rise=0.01, head_rise=0.006, hip_rise=0.017,
                                  hip_half_width=0.094, upper_arm=0.294, trunk_radii=(0.116, 0.112, 0.12),
                                  trunk_half=(0.054, 0.039, 0.057))


def read_default_rest_pose() -> tuple[dict[str, np.ndarray], dict[str, tuple[np.ndarray, float]]]:
    """:func:`read_mujoco_rest_pose` of ``$RANGETRACK_BODY_XML`` when set, else of the bundled humanoid."""
    env = os.environ.get("RANGETRACK_BODY_XML")
    if env:
        return read_mujoco_rest_pose(env)
    with data_path(BODY_XML) as path:
        return read_mujoco_rest_pose(path)


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _vec(text: str | None, default: str) -> np.ndarray:
    return np.array([float(v) for v in (text or default).split()], dtype=np.float64)


def read_mujoco_rest_pose(path: str | os.PathLike) -> tuple[dict[str, np.ndarray], dict[str, tuple[np.ndarray, float]]]:
    """Forward kinematics of a MuJoCo body tree in its rest pose.

    Returns
    -------
    bodies : dict name -> ndarray (3,), body origin in the root frame, metres
    geoms : dict name -> (centre (3,), radius), geom centre in the root frame and ``size[0]``
    """
    path = os.fspath(path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise InputError(path, f"cannot read the body XML ({exc})") from None
    world = root.find("worldbody")
    top = None if world is None else world.find("body")
    if top is None:
        raise InputError(path, "worldbody has no body, expected a MuJoCo humanoid")
    bodies: dict[str, np.ndarray] = {}
    geoms: dict[str, tuple[np.ndarray, float]] = {}

    def walk(body, rot, pos):
        p = pos + rot @ _vec(body.get("pos"), "0 0 0")
        r = rot @ _quat_matrix(_vec(body.get("quat"), "1 0 0 0"))
        bodies[body.get("name")] = p
        for g in body.findall("geom"):
            size = _vec(g.get("size"), "0")
            geoms[g.get("name")] = (p + r @ _vec(g.get("pos"), "0 0 0"), float(size[0]))
        for child in body.findall("body"):
            walk(child, r, p)

    walk(top, np.eye(3), np.zeros(3))
    return bodies, geoms


@dataclass(frozen=True)
class BodyModel:
    """The prototypical capsule body at scale h = 1, in the camera frame of a subject facing it.

    Attributes
    ----------
    ref_joints : ndarray (17, 3) float64
        Reference model joints (:data:`MODEL_JOINT_NAMES`) in the reset pose (standing, arms slightly spread), camera frame,
        metres, the torso joint at the origin.
    cap_idx : ndarray (C, 6) int64
        Joint indices of the capsules' end points: columns 0-2 make end A, 3-5 end B.
    cap_w : ndarray (C, 6) float64
        Affine weights of those joints (each end's three weights sum to 1).
    cap_r : ndarray (C,) float64
        Capsule radii at scale 1, metres.
    cap_names : tuple of str
    links : ndarray (L, 2) int64
        Joint pairs whose distance is held within (1 +/- epsilon) h length.
    link_len : ndarray (L,) float64
        Reference lengths, metres.
    link_tol : ndarray (L,) float64
        Factor on the tolerance epsilon per link.
    scale_links : ndarray (K,) int64
        Links whose fitted lengths estimate the scale h (the trunk's).
    collision_pairs : ndarray (P, 2) int64
        Capsule pairs sharing no joint, which must not intersect.
    samples_cap, samples_t : ndarray (S,) int64 / float64
        Points on the capsule centre lines used by the silhouette and Z-surface constraints:
        capsule index and parameter t along A->B.
    height : float
        Standing height (sole to top of head) of the reference at scale 1, metres.
    link_lengths : dict (i, j) -> float
        ``link_len`` keyed by joint pair (i < j).
    """

    ref_joints: np.ndarray
    cap_idx: np.ndarray
    cap_w: np.ndarray
    cap_r: np.ndarray
    cap_names: tuple
    links: np.ndarray
    link_len: np.ndarray
    link_tol: np.ndarray
    scale_links: np.ndarray
    collision_pairs: np.ndarray
    samples_cap: np.ndarray
    samples_t: np.ndarray
    height: float
    link_lengths: dict

    @property
    def n_joints(self) -> int:
        return int(self.ref_joints.shape[0])

    def link_length(self, i: int, j: int) -> float:
        """Reference length of the link between joints i and j (either order), metres."""
        return self.link_lengths[(min(i, j), max(i, j))]

    def endpoints(self, joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Capsule end points of a pose: ``A, B`` each (C, 3), camera frame, metres."""
        pa = np.einsum("ck,ckd->cd", self.cap_w[:, :3], joints[self.cap_idx[:, :3]])
        pb = np.einsum("ck,ckd->cd", self.cap_w[:, 3:], joints[self.cap_idx[:, 3:]])
        return pa, pb


def _affine_weights(point: np.ndarray, anchors: np.ndarray) -> np.ndarray:
    """Weights w (k,), sum 1, with sum w_i anchors_i closest to point (least squares, min norm)."""
    k = anchors.shape[0]
    # the sum-to-one row is weighted heavily so that it holds (to 1e-9) while the position is
    # matched in the least-squares sense
    a = np.vstack([anchors.T, np.full((1, k), 1e6)])
    b = np.concatenate([point, [1e6]])
    w, *_ = np.linalg.lstsq(a, b, rcond=None)
    return w


def _reference_joints_xml(bodies, geoms, geometry: BodyGeometry | None = None) -> np.ndarray:
    g = geometry or BodyGeometry.xml()
    j = np.zeros((N_MODEL_JOINTS, 3))
    for side, s in (("left", "l"), ("right", "r")):
        j[JI[f"{side}_shoulder"]] = bodies[f"{s}humerus"]
        j[JI[f"{side}_elbow"]] = bodies[f"{s}radius"]
        # The CMU rig splits the forearm into ``radius`` and ``wrist`` bones (for forearm twist);
        # the anatomical wrist, where the hand starts, is the ``hand`` body.
        j[JI[f"{side}_hand"]] = bodies[f"{s}hand"]
        j[JI[f"{side}_hip"]] = bodies[f"{s}femur"]
        j[JI[f"{side}_knee"]] = bodies[f"{s}tibia"]
        j[JI[f"{side}_foot"]] = bodies[f"{s}foot"]
        j[JI[f"{side}_toe"]] = bodies[f"{s}toes"]
        # The rig places its elbow where upper arm and forearm are about equally long; keep its
        # arm length but put the elbow where Winter's anthropometric table has it (upper arm
        # 0.186 H, forearm 0.146 H): otherwise a straight arm's elbow sits ~5 cm off.
        sh, ha = j[JI[f"{side}_shoulder"]], j[JI[f"{side}_hand"]]
        j[JI[f"{side}_elbow"]] = sh + UPPER_ARM_FRACTION * (ha - sh)
        if g.upper_arm is not None:
            fore = float(np.linalg.norm(ha - j[JI[f"{side}_elbow"]]))
            d = (ha - sh) / np.linalg.norm(ha - sh)
            j[JI[f"{side}_elbow"]] = sh + g.upper_arm * d
            j[JI[f"{side}_hand"]] = j[JI[f"{side}_elbow"]] + fore * d
        for p in ("shoulder", "elbow", "hand"):
            j[JI[f"{side}_{p}"], 1] -= g.shoulder_drop
        for p in ("hip", "knee", "foot", "toe"):
            j[JI[f"{side}_{p}"], 1] += g.hip_rise
        if g.hip_half_width is not None:
            sx = 1.0 if side == "left" else -1.0
            shift = sx * g.hip_half_width - j[JI[f"{side}_hip"], 0]
            for p in ("hip", "knee", "foot", "toe"):
                j[JI[f"{side}_{p}"], 0] += shift
    j[JI["neck"]] = 0.5 * (j[JI["left_shoulder"]] + j[JI["right_shoulder"]]) + np.array([0.0, g.neck_rise, 0.0])
    j[JI["head"]] = geoms["head"][0] + np.array([0.0, g.head_rise, 0.0])
    pelvis = 0.5 * (j[JI["left_hip"]] + j[JI["right_hip"]])
    j[JI["torso"]] = 0.5 * (j[JI["neck"]] + pelvis)
    return j


def _rest_pose(j_xml: np.ndarray) -> np.ndarray:
    """Reset pose from the T-pose lengths: upright, legs straight, arms 20 degrees from the body."""
    lengths = lambda a, b: float(np.linalg.norm(j_xml[JI[a]] - j_xml[JI[b]]))  # noqa: E731
    up = np.array([0.0, 1.0, 0.0])
    j = j_xml.copy()
    for side, sx in (("left", 1.0), ("right", -1.0)):
        hip = j[JI[f"{side}_hip"]]
        thigh = lengths(f"{side}_hip", f"{side}_knee")
        shank = lengths(f"{side}_knee", f"{side}_foot")
        j[JI[f"{side}_knee"]] = hip - thigh * up
        j[JI[f"{side}_foot"]] = hip - (thigh + shank) * up
        foot = lengths(f"{side}_foot", f"{side}_toe")
        toe_dir = np.array([0.0, -0.35, 1.0]) / np.hypot(0.35, 1.0)
        j[JI[f"{side}_toe"]] = j[JI[f"{side}_foot"]] + foot * toe_dir
        sh = j[JI[f"{side}_shoulder"]]
        upper = lengths(f"{side}_shoulder", f"{side}_elbow")
        fore = lengths(f"{side}_elbow", f"{side}_hand")
        ang = np.deg2rad(20.0)
        d = np.array([sx * np.sin(ang), -np.cos(ang), 0.0])
        j[JI[f"{side}_elbow"]] = sh + upper * d
        d2 = np.array([sx * np.sin(ang * 0.7), -np.cos(ang * 0.7), 0.15])
        d2 /= np.linalg.norm(d2)
        j[JI[f"{side}_hand"]] = j[JI[f"{side}_elbow"]] + fore * d2
    return j


def build_body_model(xml_path: str | os.PathLike | None = None, geometry: BodyGeometry | None = None) -> BodyModel:
    """Build the prototypical body from a humanoid XML (see the module docstring).

    ``xml_path`` None reads ``$RANGETRACK_BODY_XML`` when set, else the bundled humanoid;
    ``geometry`` None is :data:`PROTOTYPE_GEOMETRY` (``BodyGeometry.xml()``: the XML's body as
    it is).
    """
    geometry = PROTOTYPE_GEOMETRY if geometry is None else geometry
    bodies, geoms = read_mujoco_rest_pose(xml_path) if xml_path else read_default_rest_pose()
    j_xml = _reference_joints_xml(bodies, geoms, geometry)
    rest_xml = _rest_pose(j_xml)
    r = {name: geoms[name][1] for name in geoms}
    if geometry.trunk_radii is not None:
        r["thorax"], r["upperback"], r["root_geom"] = (float(v) for v in geometry.trunk_radii)
    y_of = lambda name: float(geoms[name][0][1])  # noqa: E731
    y_shift = {"upperneck": geometry.head_rise}
    neck, torso = rest_xml[JI["neck"]], rest_xml[JI["torso"]]
    lsh, rsh = rest_xml[JI["left_shoulder"]], rest_xml[JI["right_shoulder"]]
    lhip, rhip = rest_xml[JI["left_hip"]], rest_xml[JI["right_hip"]]
    head = rest_xml[JI["head"]]

    def at(y, x, z=None, base=torso):
        return np.array([x, y, base[2] if z is None else z])

    caps = []  # (name, pointA, anchorsA, pointB, anchorsB, radius)
    caps.append(("head", head, ["head"], head, ["head"], r["head"] + 0.005))
    neck_top = at(y_of("upperneck") + y_shift["upperneck"], 0.0)
    neck_low = at(0.5 * (y_of("lowerneck") + neck[1]), 0.0)
    caps.append(("neck", neck_top, ["head", "neck"], neck_low, ["neck", "torso"], r["upperneck"] + 0.01))
    # The chest, upper back and pelvis are lateral capsules at the XML geoms' heights, spanning the
    # geoms' half-lengths; their ends follow the shoulders (chest) or the hips (pelvis).
    for (name, geom, a_left, a_right), half in zip((
        ("chest", "thorax", ["neck", "torso", "left_shoulder"], ["neck", "torso", "right_shoulder"]),
        ("belly", "upperback", ["torso", "left_hip", "neck"], ["torso", "right_hip", "neck"]),
        ("pelvis", "root_geom", ["torso", "left_hip", "right_hip"], ["torso", "right_hip", "left_hip"]),
    ), geometry.trunk_half):
        y = y_of(geom) + y_shift.get(geom, 0.0)
        caps.append((name, at(y, half), a_left, at(y, -half), a_right, r[geom]))
    caps.append(("shoulders", lsh, ["left_shoulder"], rsh, ["right_shoulder"], r["lhumerus"] + 0.01))
    for side, s in (("left", "l"), ("right", "r")):
        sh, el, wr = (rest_xml[JI[f"{side}_{n}"]] for n in ("shoulder", "elbow", "hand"))
        hp, kn, an = (rest_xml[JI[f"{side}_{n}"]] for n in ("hip", "knee", "foot"))
        caps.append((f"{side}_upper_arm", sh, [f"{side}_shoulder"], el, [f"{side}_elbow"], r[f"{s}humerus"]))
        caps.append((f"{side}_forearm", el, [f"{side}_elbow"], wr, [f"{side}_hand"], r[f"{s}radius"] + 0.005))
        # The hand reaches ~0.15 m past the wrist along the forearm: an extrapolated end point.
        fore = (wr - el) / np.linalg.norm(wr - el)
        caps.append((f"{side}_palm", wr, [f"{side}_hand"], wr + 0.13 * fore, [f"{side}_elbow", f"{side}_hand"], 0.04))
        caps.append((f"{side}_thigh", hp, [f"{side}_hip"], kn, [f"{side}_knee"], 0.5 * (r[f"{s}femur"] + r[f"{s}femur_upper"])))
        caps.append((f"{side}_shank", kn, [f"{side}_knee"], an, [f"{side}_foot"], r[f"{s}tibia"] + 0.01))
        # the foot: from under the ankle (the heel and sole lie ~5 cm below the ankle's centre,
        # an end point extrapolated along the shank) to the toes
        toe = rest_xml[JI[f"{side}_toe"]]
        shank_dir = (an - kn) / np.linalg.norm(an - kn)
        caps.append((f"{side}_foot", an + geometry.heel_drop * shank_dir, [f"{side}_knee", f"{side}_foot"], toe,
                     [f"{side}_toe"], 0.04))

    c = len(caps)
    cap_idx = np.zeros((c, 6), np.int64)
    cap_w = np.zeros((c, 6), np.float64)
    radii = np.zeros(c)
    names = []
    for ci, (name, pa, aa, pb, ab, rad) in enumerate(caps):
        for off, p, anchors in ((0, pa, aa), (3, pb, ab)):
            idx = [JI[a] for a in anchors]
            w = _affine_weights(p, rest_xml[idx])
            cap_idx[ci, off : off + len(idx)] = idx
            cap_w[ci, off : off + len(idx)] = w
            cap_idx[ci, off + len(idx) : off + 3] = idx[0]
        radii[ci] = rad
        names.append(name)

    link_names = [
        ("head", "neck"), ("neck", "torso"), ("neck", "left_shoulder"), ("neck", "right_shoulder"),
        ("left_shoulder", "right_shoulder"), ("left_shoulder", "torso"), ("right_shoulder", "torso"),
        ("torso", "left_hip"), ("torso", "right_hip"), ("left_hip", "right_hip"),
        ("left_shoulder", "left_elbow"), ("left_elbow", "left_hand"),
        ("right_shoulder", "right_elbow"), ("right_elbow", "right_hand"),
        ("left_hip", "left_knee"), ("left_knee", "left_foot"),
        ("right_hip", "right_knee"), ("right_knee", "right_foot"),
        ("left_foot", "left_toe"), ("right_foot", "right_toe"),
        ("left_knee", "left_toe"), ("right_knee", "right_toe"),
    ]
    links = np.array([(JI[a], JI[b]) for a, b in link_names], np.int64)
    # Lengths from the T-pose, except knee-toe, which only exists in the reset pose (foot at a
    # right angle to the shank); that link gets a wider tolerance (the ankle flexes).
    link_len = np.linalg.norm(j_xml[links[:, 0]] - j_xml[links[:, 1]], axis=1)
    link_tol = np.ones(len(link_names))
    for i, (a, b) in enumerate(link_names):
        if b.endswith("_toe") and a.endswith("_knee"):
            link_len[i] = np.linalg.norm(rest_xml[JI[a]] - rest_xml[JI[b]])
            link_tol[i] = 2.0

    pa = np.einsum("ck,ckd->cd", cap_w[:, :3], rest_xml[cap_idx[:, :3]])
    pb = np.einsum("ck,ckd->cd", cap_w[:, 3:], rest_xml[cap_idx[:, 3:]])
    # Capsules that share no joint must not intersect; pairs that already touch in the reference
    # pose (the trunk's overlapping pieces) are parts of one rigid volume and are left out.
    joint_sets = [set(cap_idx[ci][np.abs(cap_w[ci]) > 1e-9].tolist()) for ci in range(c)]
    pairs = [
        (a, b)
        for a in range(c)
        for b in range(a + 1, c)
        if not (joint_sets[a] & joint_sets[b])
        and capsule_capsule_distance(pa[a], pb[a], radii[a], pa[b], pb[b], radii[b])[0] > 0.0
    ]
    # Constraint samples every ~8 cm along the centre lines.  Left out: the line between the
    # shoulders (the joint centres sit at the outline when the arms are raised) and the far half
    # of the palm (the hand bends at the wrist): there the centre line of a correct pose often
    # projects outside the silhouette.
    s_cap, s_t = [], []
    for ci in range(c):
        if names[ci] == "shoulders":
            continue
        t_max = 0.5 if names[ci].endswith("_palm") else 1.0
        length = float(np.linalg.norm(pb[ci] - pa[ci])) * t_max
        n = max(1, int(np.ceil(length / 0.08))) + 1 if length > 1e-6 else 1
        for t in np.linspace(0.0, t_max, n) if n > 1 else [0.0]:
            s_cap.append(ci)
            s_t.append(float(t))

    top = head[1] + r["head"]
    sole = rest_xml[JI["left_foot"]][1] - 0.08  # the ankle's height above the sole
    ref_cam = (rest_xml - rest_xml[JI["torso"]]) @ CAM_FROM_XML.T
    return BodyModel(
        ref_joints=ref_cam,
        cap_idx=cap_idx,
        cap_w=cap_w,
        cap_r=radii,
        cap_names=tuple(names),
        links=links,
        link_len=link_len,
        link_tol=link_tol,
        scale_links=np.array([i for i, (a, b) in enumerate(link_names) if not (set((a, b)) - TRUNK)], np.int64),
        collision_pairs=np.array(pairs, np.int64).reshape(-1, 2),
        samples_cap=np.array(s_cap, np.int64),
        samples_t=np.array(s_t, np.float64),
        height=float(top - sole),
        link_lengths={(int(min(a, b)), int(max(a, b))): float(l) for (a, b), l in zip(links, link_len)},
    )


def body_frame(joints: np.ndarray) -> np.ndarray:
    """Orthonormal body axes of a pose, rows (subject's left, subject's up, subject's forward).

    Parameters
    ----------
    joints : ndarray (15, 3) or (J, 3), camera frame, metres
    """
    out = np.empty((3, 3))
    body_axes(np.ascontiguousarray(joints, dtype=np.float64), JI["left_shoulder"], JI["right_shoulder"],
              JI["left_hip"], JI["right_hip"], JI["neck"], out)
    return out


def trunk_twist(joints: np.ndarray) -> float:
    """Cosine of the angle between the shoulders' and the hips' left-right directions about the
    spine: 1 untwisted, below 0 the pelvis turned more than 90 degrees from the chest (beyond
    any person's reach; a track whose legs, or arms, have exchanged sides).

    Parameters
    ----------
    joints : ndarray (15, 3) or (J, 3), camera frame, metres
    """
    return float(trunk_twist_cos(np.ascontiguousarray(joints, dtype=np.float64), JI["left_shoulder"],
                                 JI["right_shoulder"], JI["left_hip"], JI["right_hip"], JI["neck"]))


def toe_facing(joints: np.ndarray) -> tuple[float, float]:
    """How well the feet point where the hips, and where the shoulders, face: the mean over both
    feet of the cosine between the foot's direction (ankle to toe tip, perpendicular to the
    spine) and the hips' (shoulders') forward direction.  Feet point forward: a cue near -1 says
    the hips' (shoulders') left and right are exchanged, which a front-back symmetric body fits
    as well as the right labels.

    Parameters
    ----------
    joints : ndarray (J, 3), model joints (with the toe tips), camera frame, metres

    Returns
    -------
    (cue_hips, cue_shoulders) : floats in [-1, 1]
    """
    c = facing_cues(joints)
    return float(c[0]), float(c[1])


def facing_cues(joints: np.ndarray) -> np.ndarray:
    """:func:`toe_facing` and how upright the body is, in one pass.

    Returns
    -------
    ndarray (3,): cue_hips, cue_shoulders, and the cosine between the spine (neck minus mid-hip)
    and the image's up direction (camera -y)
    """
    return toe_facing_cues(np.ascontiguousarray(joints, dtype=np.float64), JI["left_hip"], JI["right_hip"],
                           JI["left_shoulder"], JI["right_shoulder"], JI["neck"], JI["left_foot"], JI["right_foot"],
                           JI["left_toe"], JI["right_toe"])


#: Model joints exchanged between the sides by a relabelling proposal: the legs, the arms.
SIDE_SWAPS = {
    "legs": tuple((JI[f"left_{p}"], JI[f"right_{p}"]) for p in ("hip", "knee", "foot", "toe")),
    "arms": tuple((JI[f"left_{p}"], JI[f"right_{p}"]) for p in ("shoulder", "elbow", "hand")),
}


def swap_sides(joints: np.ndarray, part: str) -> np.ndarray:
    """A copy of ``joints`` (J, 3) with the left and right joints of ``part`` ("legs" or "arms",
    :data:`SIDE_SWAPS`) exchanged: the same capsules in space, the other labels."""
    out = joints.copy()
    for i, j in SIDE_SWAPS[part]:
        out[[i, j]] = joints[[j, i]]
    return out


def knee_flexion(joints: np.ndarray) -> float:
    """How the knees bend, as the mean over both legs of the sine of the angle from the thigh
    (hip to knee) to the shank (knee to ankle) about the body's left axis: positive where the
    shank folds behind the thigh, as a knee bends, negative for a knee bent the other way, which
    no person's can (a pose facing the wrong way: :func:`turn_round` changes the sign).

    Parameters
    ----------
    joints : ndarray (15, 3) or (J, 3), camera frame, metres

    Returns
    -------
    float in [-1, 1]
    """
    left = body_frame(joints)[0]
    out = 0.0
    for side in ("left", "right"):
        thigh = joints[JI[f"{side}_knee"]] - joints[JI[f"{side}_hip"]]
        shank = joints[JI[f"{side}_foot"]] - joints[JI[f"{side}_knee"]]
        n = np.linalg.norm(thigh) * np.linalg.norm(shank)
        out += float(np.cross(thigh, shank) @ left) / n if n > 1e-12 else 0.0
    return out / 2.0


def hip_extension(joints: np.ndarray) -> float:
    """How far a thigh points behind the trunk: the larger over both legs of the angle (degrees)
    from the trunk's downward axis to the thigh (hip to knee) about the body's left axis, where
    the thigh swings backwards; 0 for thighs straight down, forward or out to the side.

    A person's hip extends 20-30 degrees at most; a pose whose thighs point up behind the trunk
    (legs folded away behind the visible body) is none a person can take.  Thighs within 60
    degrees of the body's left axis (spread sideways, as in a cart-wheel) count as 0: their
    forward-backward angle is undefined there.

    Parameters
    ----------
    joints : ndarray (15, 3) or (J, 3), camera frame, metres
    """
    left, up, forward = body_frame(joints)
    worst = 0.0
    for side in ("left", "right"):
        thigh = joints[JI[f"{side}_knee"]] - joints[JI[f"{side}_hip"]]
        f, d = float(thigh @ forward), float(-(thigh @ up))
        if f * f + d * d < 0.25 * float(thigh @ thigh):
            continue
        worst = max(worst, -np.degrees(np.arctan2(f, d)))
    return worst


def turn_round(joints: np.ndarray) -> np.ndarray:
    """A copy of ``joints`` (J, 3) turned round: the left and right of the legs and of the
    arms exchanged (:func:`swap_sides`), so the body faces the other way with its capsules where
    they were, and each foot's toe turned half a turn about its shank (knee to ankle) to point
    where the body now faces."""
    out = swap_sides(swap_sides(joints, "legs"), "arms")
    for side in ("left", "right"):
        knee, foot, toe = (JI[f"{side}_{p}"] for p in ("knee", "foot", "toe"))
        axis = out[foot] - out[knee]
        n = np.linalg.norm(axis)
        if n < 1e-9:
            continue
        axis = axis / n
        v = out[toe] - out[foot]
        out[toe] = out[foot] + 2.0 * (v @ axis) * axis - v
    return out


#: Children of each joint along the limbs' kinematic chains, model joints by name: a joint moved
#: on its own carries these along (a body-part detection, the trunk proposal).
LIMB_CHILDREN: dict[str, tuple[str, ...]] = {
    "left_shoulder": ("left_elbow", "left_hand"),
    "left_elbow": ("left_hand",),
    "right_shoulder": ("right_elbow", "right_hand"),
    "right_elbow": ("right_hand",),
    "left_hip": ("left_knee", "left_foot", "left_toe"),
    "left_knee": ("left_foot", "left_toe"),
    "left_foot": ("left_toe",),
    "right_hip": ("right_knee", "right_foot", "right_toe"),
    "right_knee": ("right_foot", "right_toe"),
    "right_foot": ("right_toe",),
}

#: The trunk's model joints (:func:`rigid_trunk`), and the joints that follow each of them: the
#: limbs of :data:`LIMB_CHILDREN`, and the head its neck.
_TRUNK_NAMES = ("neck", "torso", "left_shoulder", "right_shoulder", "left_hip", "right_hip")
TRUNK_JOINTS: tuple[int, ...] = tuple(JI[n] for n in _TRUNK_NAMES)
_TRUNK_FOLLOWERS = {JI[n]: tuple(JI[c] for c in LIMB_CHILDREN.get(n, ())) for n in _TRUNK_NAMES}
_TRUNK_FOLLOWERS[JI["neck"]] = (JI["head"],)
# the same, flattened for the kernel (trunk joint k's followers: index[start[k]:start[k + 1]])
_TRUNK_INDEX = np.array(TRUNK_JOINTS, dtype=np.int64)
_TRUNK_FOLLOWER_START = np.cumsum([0] + [len(_TRUNK_FOLLOWERS.get(j, ())) for j in TRUNK_JOINTS]).astype(np.int64)
_TRUNK_FOLLOWER_INDEX = np.array([f for j in TRUNK_JOINTS for f in _TRUNK_FOLLOWERS.get(j, ())], dtype=np.int64)


def rigid_trunk(joints: np.ndarray, reference: np.ndarray) -> tuple[np.ndarray, float]:
    """The trunk of ``joints`` replaced by the reference trunk, rigidly fitted to it.

    The reference's trunk joints (:data:`TRUNK_JOINTS`) are placed by the rotation and translation
    that fit them best to the pose's in the least-squares sense (Kabsch); each limb, and the
    head, moves with its root by the root's displacement.

    Parameters
    ----------
    joints : ndarray (J, 3), model joints, camera frame, metres
    reference : ndarray (J, 3), the reference body at the pose's scale (any position or rotation)

    Returns
    -------
    pose : ndarray (J, 3), the pose with the reference trunk
    rms : float, root-mean-square distance of the pose's trunk joints to the fitted reference's
        (metres): how far the pose's trunk is from the reference shape
    """
    out = np.empty_like(joints, dtype=np.float64)
    rms = rigid_trunk_into(np.ascontiguousarray(joints, dtype=np.float64),
                           np.ascontiguousarray(reference, dtype=np.float64),
                           _TRUNK_INDEX, _TRUNK_FOLLOWER_START, _TRUNK_FOLLOWER_INDEX, out)
    return out, float(rms)


#: The arm configurations of the jump library, as (elbow, hand) directions in body axes
#: (left, up, forward) for the subject's left arm (the right arm mirrors the first axis):
#: hanging down, reaching forward towards the camera, raised above the head.
ARM_CONFIGURATIONS: tuple[tuple[tuple[float, float, float], tuple[float, float, float]], ...] = (
    ((0.15, -1.0, 0.0), (0.05, -1.0, 0.1)),
    ((0.1, -0.2, 1.0), (0.0, 0.0, 1.0)),
    ((0.2, 1.0, 0.0), (0.0, 1.0, 0.1)),
)


def arm_proposal(joints: np.ndarray, model: BodyModel, scale: float, side: str, config: int) -> np.ndarray:
    """A pose with one arm moved to a library configuration, the rest unchanged.

    Parameters
    ----------
    joints : ndarray (J, 3), model joints, camera frame, metres
    side : "left" or "right"
    config : int, index into :data:`ARM_CONFIGURATIONS`

    Returns
    -------
    ndarray (J, 3)
    """
    out = joints.copy()
    axes = body_frame(joints)
    d_el, d_ha = _ARM_DIRECTIONS[side][config]
    d_el = d_el @ axes
    d_ha = d_ha @ axes
    sh, el, ha = JI[f"{side}_shoulder"], JI[f"{side}_elbow"], JI[f"{side}_hand"]
    out[el] = out[sh] + scale * model.link_length(sh, el) * d_el
    out[ha] = out[el] + scale * model.link_length(el, ha) * d_ha
    return out


def _unit_directions(side: str):
    mirror = np.array([1.0 if side == "left" else -1.0, 1.0, 1.0])
    return [tuple(np.asarray(d) * mirror / np.linalg.norm(d) for d in cfg) for cfg in ARM_CONFIGURATIONS]


_ARM_DIRECTIONS = {side: _unit_directions(side) for side in ("left", "right")}


#: Orientations of the reset pose: upright; upside down by a half turn about the camera's x axis
#: (a handstand entered forwards: the back faces the camera); upside down by a half turn about
#: its z axis (a cartwheel: the front still faces the camera).
RESET_ROTATIONS = (np.eye(3), np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, -1.0, 1.0]))


def reset_pose(model: BodyModel, centroid: np.ndarray, scale: float, orientation: int = 0) -> np.ndarray:
    """The prototypical pose at ``scale``, its surface centroid at ``centroid``.

    Parameters
    ----------
    centroid : ndarray (3,), camera frame, metres: the centroid of the observed foreground points
        (a surface facing the camera, so the body's axis lies about one torso radius behind it).
    orientation : int, index into :data:`RESET_ROTATIONS` (0: upright, facing the camera)

    Returns
    -------
    ndarray (J, 3), model joints, camera frame, metres
    """
    j = model.ref_joints.copy()
    if orientation:
        # upside down the person stands on the hands: the arms reach past the head (the
        # shoulder-to-elbow and elbow-to-hand offsets mirrored vertically in the body frame)
        for side in ("left", "right"):
            s, e, h = JI[f"{side}_shoulder"], JI[f"{side}_elbow"], JI[f"{side}_hand"]
            e_new = j[s] + (j[e] - j[s]) * np.array([1.0, -1.0, 1.0])
            j[h] = e_new + (j[h] - j[e]) * np.array([1.0, -1.0, 1.0])
            j[e] = e_new
    j = j @ RESET_ROTATIONS[orientation].T * scale
    pa, pb = model.endpoints(j)
    t = model.samples_t[:, None]
    pts = (1.0 - t) * pa[model.samples_cap] + t * pb[model.samples_cap]
    w = model.cap_r[model.samples_cap]
    c = (pts * w[:, None]).sum(0) / w.sum()
    offset = np.array([0.0, 0.0, 0.1 * scale])
    return j - c + centroid + offset


def seated(joints: np.ndarray) -> np.ndarray:
    """A copy of an upright pose (J, 3) facing the camera, seated: each thigh turned to point
    at the camera (hip flexed 90 degrees), each shank hanging straight down from the knee, the
    toes pointing at the camera; the trunk, the head and the arms unchanged.

    Parameters
    ----------
    joints : ndarray (J, 3), model joints, camera frame (y down, z forward), metres
    """
    out = joints.copy()
    forward = np.array([0.0, 0.0, -1.0])  # facing the camera
    down = np.array([0.0, 1.0, 0.0])
    for side in ("left", "right"):
        hip, knee, foot, toe = (JI[f"{side}_{p}"] for p in ("hip", "knee", "foot", "toe"))
        thigh = np.linalg.norm(joints[knee] - joints[hip])
        shank = np.linalg.norm(joints[foot] - joints[knee])
        out[knee] = joints[hip] + thigh * forward
        out[foot] = out[knee] + shank * down
        out[toe] = out[foot] + np.linalg.norm(joints[toe] - joints[foot]) * forward
    return out


_DEFAULT: BodyModel | None = None


def default_body_model() -> BodyModel:
    """The body built from the reference XML (built once, then kept)."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = build_body_model()
    return _DEFAULT
