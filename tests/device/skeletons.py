"""Hand-made skeletons for the device tests: a stick figure posed by angles.

The figure stands at the origin facing ``facing`` (radians about z, 0 = +y),
so its left is -x at facing 0. Angles in degrees.
"""

from __future__ import annotations

import math

import numpy as np

from bodypad.models.skeleton import JOINT_INDEX as J


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def _rot_x(a: float) -> np.ndarray:  # pitch about the lateral (x) axis: +a tips +z towards +y
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def figure(*, left_arm: tuple[float, float] = (-90, 0), right_arm: tuple[float, float] = (-90, 0),
           left_leg: tuple[float, float] = (0, 0), right_leg: tuple[float, float] = (0, 0),
           lean: float = 0.0, facing: float = 0.0, at: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """(15, 3) metres, world.

    arm = (elevation above the trunk's horizontal, azimuth forward of straight-out-sideways);
    leg = (forward swing, sideways swing) of the thigh from hanging vertical (gravity frame);
    lean = trunk pitch forward about the hips.
    """
    j = np.zeros((15, 3))
    # body frame: x = player's right, y = forward, z = up; left side at -x
    pelvis = np.array([0.0, 0.0, 0.95])
    trunk = _rot_x(-math.radians(lean))  # +lean tips the spine towards +y (forward)
    up = trunk @ np.array([0, 0, 1.0])
    neck = pelvis + 0.52 * up
    j[J["pelvis"]], j[J["neck"]], j[J["head"]] = pelvis, neck, neck + 0.2 * up
    for side, sx in (("left", -1.0), ("right", 1.0)):
        sh = neck - 0.05 * up + trunk @ np.array([sx * 0.19, 0, 0])
        el, az = left_arm if side == "left" else right_arm
        e, a = math.radians(el), math.radians(az)
        d = trunk @ np.array([sx * math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
        j[J[f"{side}_shoulder"]] = sh
        j[J[f"{side}_elbow"]] = sh + 0.3 * d
        j[J[f"{side}_hand"]] = sh + 0.55 * d
        hip = pelvis + np.array([sx * 0.1, 0, 0])
        fl, ab = left_leg if side == "left" else right_leg
        f, b = math.radians(fl), math.radians(ab)
        t = np.array([sx * math.sin(b), math.sin(f), -math.cos(f) * math.cos(b)])
        t /= np.linalg.norm(t)
        j[J[f"{side}_hip"]] = hip
        j[J[f"{side}_knee"]] = hip + 0.45 * t
        j[J[f"{side}_foot"]] = hip + 0.45 * t + np.array([0, 0, -0.45])
    j = j @ _rot_z(facing).T
    j[:, :2] += np.asarray(at)
    return j


Y = dict(left_arm=(60, 0), right_arm=(60, 0))
BOW = dict(lean=60)
T = dict(left_arm=(0, 0), right_arm=(0, 0))
