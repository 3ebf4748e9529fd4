"""The prototype's departures from the humanoid XML (:class:`rangetrack.body.model.BodyGeometry`)."""

import numpy as np
import pytest

from rangetrack.body._kernels import capsule_capsule_distance
from rangetrack.body.model import JI, BodyGeometry, build_body_model


@pytest.fixture(scope="module")
def xml_body():
    return build_body_model(geometry=BodyGeometry.xml())


def _capsule(body, name):
    pa, pb = body.endpoints(body.ref_joints)
    i = body.cap_names.index(name)
    return pa[i], pb[i], body.cap_r[i]


def test_joints_move_as_asked(xml_body):
    g = BodyGeometry(shoulder_drop=0.03, neck_rise=0.02, head_rise=0.01, hip_rise=0.015, hip_half_width=0.09,
                     upper_arm=0.27)
    body = build_body_model(geometry=g)
    ref, new = xml_body.ref_joints, body.ref_joints  # camera frame, y down, torso at the origin

    def rel(j, a, b):
        return j[JI[a]] - j[JI[b]]

    # the shoulders 3 cm lower, the hips 1.5 cm higher: 4.5 cm less between them (y down)
    assert rel(new, "left_shoulder", "left_hip")[1] - rel(ref, "left_shoulder", "left_hip")[1] == pytest.approx(0.045)
    # the neck 2 cm above the shoulders
    assert rel(new, "left_shoulder", "neck")[1] == pytest.approx(0.02)
    assert rel(new, "left_hip", "right_hip")[0] == pytest.approx(0.18)
    assert np.linalg.norm(rel(new, "left_elbow", "left_shoulder")) == pytest.approx(0.27)
    # the forearm and the legs keep their lengths
    for a, b in (("left_hand", "left_elbow"), ("left_knee", "left_hip"), ("left_foot", "left_knee")):
        assert np.linalg.norm(rel(new, a, b)) == pytest.approx(np.linalg.norm(rel(ref, a, b)))
    # the height follows: the legs rose with the hips, the head 1 cm
    assert body.height == pytest.approx(xml_body.height - 0.015 + 0.01)


def test_trunk_capsules_and_heel(xml_body):
    g = BodyGeometry(trunk_radii=(0.12, 0.11, 0.13), trunk_half=(0.05, 0.04, 0.06), heel_drop=0.05)
    body = build_body_model(geometry=g)
    for name, r, half in (("chest", 0.12, 0.05), ("belly", 0.11, 0.04), ("pelvis", 0.13, 0.06)):
        a, b, radius = _capsule(body, name)
        assert radius == pytest.approx(r)
        assert np.linalg.norm(a - b) == pytest.approx(2 * half, abs=1e-6)
    a_new = _capsule(body, "left_foot")[0]
    a_old = _capsule(xml_body, "left_foot")[0]
    assert np.linalg.norm(a_new - a_old) == pytest.approx(0.02, abs=1e-6)
    # capsules that must not collide still keep apart at rest
    pa, pb = body.endpoints(body.ref_joints)
    for i, j in body.collision_pairs:
        assert capsule_capsule_distance(pa[i], pb[i], body.cap_r[i], pa[j], pb[j], body.cap_r[j])[0] > 0


def test_the_prototype_is_deeper_than_the_xml_body(xml_body):
    from rangetrack.body.model import PROTOTYPE_GEOMETRY, default_body_model

    body = default_body_model()
    assert np.array_equal(body.ref_joints, build_body_model(geometry=PROTOTYPE_GEOMETRY).ref_joints)
    for name in ("chest", "belly", "pelvis"):
        assert _capsule(body, name)[2] > _capsule(xml_body, name)[2]
    # the shoulders below the neck, as people's are
    assert body.ref_joints[JI["left_shoulder"], 1] > body.ref_joints[JI["neck"], 1]
    assert xml_body.ref_joints[JI["left_shoulder"], 1] == pytest.approx(xml_body.ref_joints[JI["neck"], 1])
