"""How the skeleton is drawn: which points are joined, in which colour."""

from __future__ import annotations

import cv2
import numpy as np

from bodypad.models.skeleton import BONES, JOINT_INDEX

__all__ = ["EDGES", "edge_colour", "draw_skeleton_2d", "PALETTE"]

EDGES: tuple[tuple[int, int], ...] = tuple(
    (JOINT_INDEX[a], JOINT_INDEX[b])
    for a, b in list(BONES.values())
    + [("neck", "left_shoulder"), ("neck", "right_shoulder"), ("pelvis", "left_hip"), ("pelvis", "right_hip")]
)
"""Pairs of indices into the (15, 3) joint array that are drawn as lines."""

_LEFT = (255, 170, 40)  # BGR: the player's left side in blue-ish orange-free tones
_RIGHT = (40, 90, 255)
_MID = (60, 230, 255)

PALETTE: np.ndarray = np.array(
    [[80, 200, 255], [60, 230, 255], [90, 220, 120], [255, 170, 40], [255, 120, 60], [255, 80, 140],
     [40, 90, 255], [60, 60, 230], [140, 60, 220], [200, 200, 60], [160, 160, 40], [120, 120, 20],
     [60, 200, 200], [40, 160, 160], [20, 120, 120]], dtype=np.uint8)
"""A BGR colour per part label (label k uses ``PALETTE[k % len(PALETTE)]``)."""


def edge_colour(a: int, b: int) -> tuple[int, int, int]:
    """BGR colour of an edge: the player's left side, right side, or the middle."""
    names = [n for n, i in JOINT_INDEX.items() if i in (a, b)]
    if any(n.startswith("left_") for n in names):
        return _LEFT
    if any(n.startswith("right_") for n in names):
        return _RIGHT
    return _MID


def draw_skeleton_2d(img: np.ndarray, uv: np.ndarray, *, thickness: int = 2) -> None:
    """Draw a skeleton in place from (15, 2) pixel positions (NaN = not drawn)."""
    ok = np.all(np.isfinite(uv), axis=1)
    h, w = img.shape[:2]
    lim = 4 * max(h, w)
    for a, b in EDGES:
        if ok[a] and ok[b]:
            pa = tuple(int(v) for v in np.clip(np.round(uv[a]), -lim, lim))
            pb = tuple(int(v) for v in np.clip(np.round(uv[b]), -lim, lim))
            cv2.line(img, pa, pb, edge_colour(a, b), thickness, cv2.LINE_AA)
    for i in np.flatnonzero(ok):
        p = tuple(int(v) for v in np.clip(np.round(uv[i]), -lim, lim))
        cv2.circle(img, p, thickness + 1, (255, 255, 255), -1, cv2.LINE_AA)
    hi = JOINT_INDEX["head"]
    if ok[hi]:
        cv2.circle(img, tuple(int(v) for v in np.clip(np.round(uv[hi]), -lim, lim)), 4 * thickness, _MID, thickness,
                   cv2.LINE_AA)
