"""Rigid transforms, DH kinematics and pinhole camera models."""

from uvs.geometry.camera import Intrinsics, PinholeCamera, StereoRig
from uvs.geometry.dh import DHChain, DHLink, IKResult, dh_transform
from uvs.geometry.transforms import (
    homogeneous,
    invert,
    rot_x,
    rot_y,
    rot_z,
    transform_points,
    translation,
)

__all__ = [
    "DHChain",
    "DHLink",
    "IKResult",
    "Intrinsics",
    "PinholeCamera",
    "StereoRig",
    "dh_transform",
    "homogeneous",
    "invert",
    "rot_x",
    "rot_y",
    "rot_z",
    "transform_points",
    "translation",
]
