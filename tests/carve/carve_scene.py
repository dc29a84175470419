"""A small stand-in scene for carving tests: a ring of cameras and a moving player made of capsules.

The player's masks are exact projections of convex capsules (each capsule's
projected sample points → convex hull → filled polygon), so they move every
frame like a real walking player with swinging arms.
"""

from __future__ import annotations

import cv2
import numpy as np

from bodypad.camera import Camera, CameraGroup, look_at


def ring_rig(n: int = 4, *, radius: float = 3.2, height: float = 1.9, size: tuple[int, int] = (640, 480),
             f: float = 520.0, dist: tuple[float, ...] = (-0.12, 0.05, 0.001, -0.001, 0.0),
             target: tuple[float, float, float] = (0.0, 0.0, 1.0), phase: float = 0.35) -> CameraGroup:
    """``n`` cameras on a circle around ``target``, tripod height ``height`` m, with lens distortion."""
    w, h = size
    K = np.array([[f, 0, w / 2 - 0.5], [0, f, h / 2 - 0.5], [0, 0, 1.0]])
    cams = []
    for i in range(n):
        a = phase + 2 * np.pi * i / n
        eye = np.array([radius * np.cos(a), radius * np.sin(a), height])
        R, t = look_at(eye, np.asarray(target))
        cams.append(Camera.from_parts(name=f"cam{i}", size=size, K=K, dist=np.asarray(dist), R=R, t=t))
    return CameraGroup(cams)


def _capsule_points(a: np.ndarray, b: np.ndarray, r: float, n: int = 10) -> np.ndarray:
    """Points on the surface of a capsule from ``a`` to ``b`` of radius ``r`` (enough for its convex hull)."""
    d = b - a
    u = np.cross(d, [0.0, 0.0, 1.0] if abs(d[2]) < 0.9 * np.linalg.norm(d) else [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(d / np.linalg.norm(d), u)
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ph = np.linspace(-np.pi / 2, np.pi / 2, n // 2 + 1)
    T, P = np.meshgrid(th, ph)
    sph = np.stack([np.cos(P) * np.cos(T), np.cos(P) * np.sin(T), np.sin(P)], axis=-1).reshape(-1, 3)
    w = d / np.linalg.norm(d)
    ball = r * (sph[:, :1] * u + sph[:, 1:2] * v + sph[:, 2:] * w)
    return np.concatenate([a + ball, b + ball])


def player_capsules(t: float) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """The player at time ``t`` s: walking on a small circle, arms and legs swinging; (a, b, radius) metres."""
    cx, cy = 0.5 * np.cos(0.4 * t), 0.5 * np.sin(0.4 * t)
    heading = 0.4 * t + np.pi / 2
    fwd = np.array([np.cos(heading), np.sin(heading), 0.0])
    side = np.array([-fwd[1], fwd[0], 0.0])
    base = np.array([cx, cy, 0.0])
    swing = 0.5 * np.sin(2 * np.pi * 0.9 * t)
    arm_lift = 0.6 + 0.6 * np.sin(2 * np.pi * 0.25 * t)
    z = np.array([0.0, 0.0, 1.0])
    pelvis = base + 0.95 * z
    neck = base + 1.45 * z
    head = base + 1.62 * z
    caps = [(pelvis, neck, 0.15), (head, head + 0.01 * z, 0.11)]
    for s, sw in ((1, swing), (-1, -swing)):
        hip = pelvis + 0.1 * s * side
        knee = hip + 0.45 * (-np.cos(sw) * z + np.sin(sw) * fwd)
        foot = knee + 0.45 * (-np.cos(sw * 0.5) * z + np.sin(sw * 0.5) * fwd)
        caps += [(hip, knee, 0.07), (knee, foot, 0.05)]
        sh = neck + 0.18 * s * side - 0.03 * z
        el = sh + 0.3 * (np.sin(arm_lift) * s * side - np.cos(arm_lift) * z + 0.3 * sw * fwd)
        hand = el + 0.28 * (np.sin(arm_lift) * s * side - np.cos(arm_lift) * z - 0.3 * sw * fwd)
        caps += [(sh, el, 0.045), (el, hand, 0.035)]
    return caps


def player_masks(cameras: CameraGroup, t: float) -> list[np.ndarray]:
    """(H, W) bool silhouettes of :func:`player_capsules` at ``t`` in every camera."""
    caps = player_capsules(t)
    out = []
    for cam in cameras:
        w, h = cam.size
        m = np.zeros((h, w), np.uint8)
        for a, b, r in caps:
            uv = cam.project(_capsule_points(a, b, r))
            uv = uv[np.isfinite(uv).all(axis=1)]
            if len(uv) < 3:
                continue
            hull = cv2.convexHull(np.round(uv * 16).astype(np.int32))
            cv2.fillConvexPoly(m, hull, 1, lineType=cv2.LINE_8, shift=4)
        out.append(m.astype(bool))
    return out


def masks_sequence(cameras: CameraGroup, n: int, *, fps: float = 25.0, t0: float = 0.0) -> list[list[np.ndarray]]:
    """``n`` consecutive frames of :func:`player_masks` (no frame repeats)."""
    return [player_masks(cameras, t0 + i / fps) for i in range(n)]
