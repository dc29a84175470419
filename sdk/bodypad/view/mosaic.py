"""The camera mosaic: every view with its silhouette tinted and the fitted skeleton projected on it."""

from __future__ import annotations

import math

import cv2
import numpy as np

from bodypad.camera import CameraGroup
from bodypad.view.skeleton import draw_skeleton_2d

__all__ = ["camera_panel", "mosaic"]

_TINT = np.array([60, 220, 60], dtype=np.float32)  # BGR green for silhouettes


def camera_panel(image: np.ndarray | None, mask: np.ndarray | None, uv: np.ndarray | None, *,
                 size: tuple[int, int], name: str = "") -> np.ndarray:
    """One camera's tile.

    ``image`` (H, W, 3) uint8 BGR or None (camera absent: a dark tile);
    ``mask`` (H, W) bool silhouette or None; ``uv`` (15, 2) pixels of the
    skeleton in this camera's image or None. ``size`` is the tile's
    (width, height) in pixels. Returns (height, width, 3) uint8 BGR.
    """
    tw, th = size
    if image is None:
        tile = np.full((th, tw, 3), 24, np.uint8)
        cv2.putText(tile, "no signal", (tw // 2 - 48, th // 2), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 200), 1,
                    cv2.LINE_AA)
    else:
        h, w = image.shape[:2]
        s = min(tw / w, th / h)  # keep the image's aspect: letterbox a portrait camera
        fw, fh = max(1, round(w * s)), max(1, round(h * s))
        ox, oy = (tw - fw) // 2, (th - fh) // 2
        fitted = cv2.resize(image, (fw, fh), interpolation=cv2.INTER_AREA)
        if mask is not None and mask.shape == (h, w):
            m = cv2.resize(mask.view(np.uint8), (fw, fh), interpolation=cv2.INTER_NEAREST)
            if m.any():
                tinted = cv2.addWeighted(fitted, 0.45, np.broadcast_to(_TINT, fitted.shape).astype(np.uint8), 0.55, 0.0)
                np.copyto(fitted, tinted, where=m[..., None].astype(bool))
                edge = cv2.morphologyEx(m, cv2.MORPH_GRADIENT, np.ones((3, 3), np.uint8)) > 0
                fitted[edge] = (90, 255, 90)
        tile = np.full((th, tw, 3), 24, np.uint8)
        tile[oy:oy + fh, ox:ox + fw] = fitted
        if uv is not None:
            draw_skeleton_2d(tile, np.asarray(uv, float) * s + [ox, oy], thickness=2 if tw >= 300 else 1)
    if name:
        cv2.putText(tile, name, (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 3, cv2.LINE_AA)
        cv2.putText(tile, name, (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    return tile


def mosaic(images: list[np.ndarray | None], masks: list[np.ndarray | None] | None, joints: np.ndarray | None,
           cameras: CameraGroup, *, size: tuple[int, int]) -> np.ndarray:
    """All views in a grid of ``size`` (width, height) pixels, ``ceil(sqrt(C))`` columns.

    ``joints`` (15, 3) float64 metres, world (NaN rows are skipped), or None.
    """
    n = len(images)
    cols = max(1, math.ceil(math.sqrt(n)))
    rows = max(1, math.ceil(n / cols))
    W, H = size
    tw, th = W // cols, H // rows
    out = np.zeros((H, W, 3), np.uint8)
    for c in range(n):
        uv = None
        if joints is not None and c < len(cameras) and np.isfinite(joints).any():
            uv = cameras[c].project(np.nan_to_num(joints, nan=0.0))
            uv[~np.all(np.isfinite(joints), axis=1)] = np.nan
        cam_name = cameras[c].name if c < len(cameras) else f"cam {c}"
        m = masks[c] if masks is not None and c < len(masks) else None
        tile = camera_panel(images[c], m, uv, size=(tw, th), name=cam_name)
        r, k = divmod(c, cols)
        out[r * th:(r + 1) * th, k * tw:(k + 1) * tw] = tile
    return out
