"""A small hand-made scene for view tests: four cameras around a stick figure, its voxels and masks."""

from __future__ import annotations

import cv2
import numpy as np

from bodypad.camera import Camera, CameraGroup, look_at
from bodypad.models import Y_POSE
from bodypad.pipeline.types import FitResult, FrameResult, Hull

Y_JOINTS = np.array([
    [0, 0, 1.62], [0, 0, 1.47], [0, 0, 0.95],
    [0.18, 0, 1.44], [0.24, 0, 1.72], [0.28, 0, 1.98],
    [-0.18, 0, 1.44], [-0.24, 0, 1.72], [-0.28, 0, 1.98],
    [0.1, 0, 0.93], [0.1, 0, 0.5], [0.1, 0, 0.08],
    [-0.1, 0, 0.93], [-0.1, 0, 0.5], [-0.1, 0, 0.08]], dtype=float)
"""(15, 3) metres, world: a person in a Y-pose standing at the origin, facing -y."""

_SEGMENTS = [(0, 1), (1, 2), (3, 4), (4, 5), (6, 7), (7, 8), (9, 10), (10, 11), (12, 13), (13, 14), (3, 6), (9, 12)]


def cameras(n: int = 4) -> CameraGroup:
    cams = []
    K = np.array([[520.0, 0, 320], [0, 520.0, 240], [0, 0, 1]])
    for k in range(n):
        a = np.deg2rad(50 + 360 / n * k)
        R, t = look_at(np.array([3.0 * np.cos(a), 3.0 * np.sin(a), 1.9]), np.array([0.0, 0.0, 1.0]))
        cams.append(Camera.from_parts(name=f"cam_{k + 1:02d}", size=(640, 480), K=K, dist=np.zeros(5), R=R, t=t))
    return CameraGroup(cams)


def hull(joints: np.ndarray = Y_JOINTS, voxel_m: float = 0.02) -> Hull:
    pts = np.concatenate([joints[a] + np.linspace(0, 1, 30)[:, None] * (joints[b] - joints[a]) for a, b in _SEGMENTS])
    base = np.round(pts / voxel_m).astype(int)
    offs = np.array([(x, y, z) for x in range(-2, 3) for y in range(-2, 3) for z in (-1, 0, 1)])
    idx = np.unique((base[:, None, :] + offs[None]).reshape(-1, 3), axis=0)
    return Hull(indices=idx.astype(np.int32), centres=idx * voxel_m, views=np.full(len(idx), 4, np.uint8),
                n_views=4, voxel_m=voxel_m)


def frame(index: int = 0, group: CameraGroup | None = None, *, tracked: bool = True,
          joints: np.ndarray = Y_JOINTS) -> tuple[list[np.ndarray], FrameResult]:
    """(images, result) for one frame: plain room images, masks from the projected voxels."""
    group = group or cameras()
    h = hull(joints)
    images, masks = [], []
    for c in group:
        im = np.full((480, 640, 3), (120, 130, 140), np.uint8)
        cv2.rectangle(im, (0, 320), (640, 480), (70, 80, 90), -1)
        uv = c.project(h.centres)
        m = np.zeros((480, 640), np.uint8)
        for u, v in np.round(uv[np.all(np.isfinite(uv), axis=1)]).astype(int):
            if 0 <= u < 640 and 0 <= v < 480:
                cv2.circle(m, (int(u), int(v)), 3, 1, -1)
        images.append(im)
        masks.append(m > 0)
    fit = FitResult(tracked=tracked, joints=joints if tracked else np.full((15, 3), np.nan),
                    confidence=np.ones(15), labels=None, state="tracked" if tracked else "lost")
    res = FrameResult(index=index, t=index / 25.0, arrival=0.0, masks=masks, hull=h, fit=fit,
                      pose=Y_POSE if tracked else None)
    return images, res
