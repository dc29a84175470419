"""The synthetic world's camera rig.

Cameras stand on a circle of radius 2.4 m around the play area's centre (the
corners of a ~3.4 × 3.4 m square for four cameras), about 1.9 m high,
aimed at the player (a point 1.12 m above the centre, so the whole body fits
the frame), with mild barrel distortion. Opposite cameras are turned 20°
out of line so that no camera looks straight into another (as in the paper);
2–8 cameras, any resolution (the focal length scales with the width: a
~71° horizontal field of view).
"""

from __future__ import annotations

import math

import numpy as np

from bodypad.camera import Camera, CameraGroup, look_at
from bodypad.errors import BodypadInputError
from bodypad.models.camera import Rig

__all__ = ["make_rig", "camera_azimuths", "RIG_RADIUS_M", "CAMERA_HEIGHT_M", "AIM_POINT"]

RIG_RADIUS_M = 2.4
CAMERA_HEIGHT_M = 1.9
AIM_POINT = np.array([0.0, 0.0, 1.12])
PLAY_VOLUME = (np.array([-1.1, -1.1, 0.0]), np.array([1.1, 1.1, 2.3]))
"""The default carve volume around the play area (lo, hi), metres, world; in the rig's metadata too."""


def camera_azimuths(n: int) -> np.ndarray:
    """(n,) azimuths (radians, world) of ``n`` cameras: even spacing, the second half turned 20° on."""
    az = np.array([2 * math.pi * k / n for k in range(n)]) + math.radians(40.0)
    if n % 2 == 0:
        az[n // 2:] += math.radians(20.0)
    return az


def make_rig(cameras: int = 4, size: tuple[int, int] = (640, 480)) -> Rig:
    """The default rig: ``cameras`` (2–8) cameras of ``size`` (width, height) pixels."""
    if not isinstance(cameras, int) or not 2 <= cameras <= 8:
        raise BodypadInputError("the synthetic rig has 2 to 8 cameras", field="cameras", expected="2..8",
                                got=repr(cameras))
    w, h = int(size[0]), int(size[1])
    if w < 64 or h < 48:
        raise BodypadInputError("synthetic image size too small", field="size", expected="≥ 64×48", got=f"{w}×{h}")
    cams = []
    for k, a in enumerate(camera_azimuths(cameras)):
        height = CAMERA_HEIGHT_M + 0.05 * math.sin(3.0 * k + 1.0)
        eye = np.array([RIG_RADIUS_M * math.cos(a), RIG_RADIUS_M * math.sin(a), height])
        R, t = look_at(eye, AIM_POINT + np.array([0.0, 0.0, 0.04 * math.cos(2.0 * k)]))
        f = 0.70 * w * (1.0 + 0.01 * math.sin(5.0 * k))
        K = np.array([[f, 0.0, w / 2 - 0.5 + 2.0 * math.sin(k)], [0.0, f, h / 2 - 0.5 + 1.5 * math.cos(k)], [0.0, 0.0, 1.0]])
        k1 = -0.08 + 0.01 * math.sin(2.0 * k)
        dist = np.array([k1, 0.012, 0.0005 * math.cos(k), -0.0004 * math.sin(k), 0.0])
        cams.append(Camera.from_parts(name=f"cam_{k + 1:02d}", size=(w, h), K=K, dist=dist, R=R, t=t))
    return CameraGroup(cams).to_rig(metadata={
        "source": "bodypad synthetic world", "up": "z", "units": "m",
        # The carve volume a pad on this rig uses by default (carve.default_grid reads it).
        "play_volume": [PLAY_VOLUME[0].tolist(), PLAY_VOLUME[1].tolist()],
    })
