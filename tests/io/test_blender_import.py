"""The BVH export imported by Blender itself (runs where the `bpy` module is installed)."""

import numpy as np
import pytest

from rangetrack.io import Track, write_track
from rangetrack.joints import JOINT_NAMES
from tests.io._scene import rendered_sequence


def test_blender_imports_the_bvh_and_reproduces_the_joints(tmp_path):
    bpy = pytest.importorskip("bpy")
    from mathutils import Vector

    seq = rendered_sequence("cartwheel", frames=40, width=80, height=60)
    n = len(seq.joints)
    path = tmp_path / "cartwheel.bvh"
    write_track(Track.from_frames(seq.joints, np.ones(n), np.zeros(n), np.zeros(n)), path, seq)

    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_anim.bvh(filepath=str(path), global_scale=1.0, rotate_mode="NATIVE", update_scene_fps=True)
    arm = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
    assert set(JOINT_NAMES) <= {b.name for b in arm.pose.bones}
    assert bpy.context.scene.render.fps / bpy.context.scene.render.fps_base == pytest.approx(seq.fps, rel=1e-6)
    err = 0.0
    for t in range(n):
        bpy.context.scene.frame_set(bpy.context.scene.frame_start + t)
        for i, name in enumerate(JOINT_NAMES):
            head = arm.matrix_world @ arm.pose.bones[name].head
            x, y, z = seq.joints[t, i]
            # camera (x, y, z) -> BVH (x, -y, -z) -> Blender's z-up import (x, -z_bvh, y_bvh)
            err = max(err, (head - Vector((x, z, -y))).length)
    assert err < 1e-3
