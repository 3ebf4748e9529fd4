"""The body: skeleton topology, the prototypical capsule model, the partial-pose library."""

from .model import (
    ARM_CONFIGURATIONS,
    MODEL_JOINT_NAMES,
    PROTOTYPE_GEOMETRY,
    BodyGeometry,
    BodyModel,
    arm_proposal,
    body_frame,
    build_body_model,
    default_body_model,
    reset_pose,
    trunk_twist,
)

__all__ = [
    "ARM_CONFIGURATIONS",
    "MODEL_JOINT_NAMES",
    "PROTOTYPE_GEOMETRY",
    "BodyGeometry",
    "BodyModel",
    "arm_proposal",
    "body_frame",
    "build_body_model",
    "default_body_model",
    "reset_pose",
    "trunk_twist",
]
