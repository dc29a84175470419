"""A 3D view of the voxel hull and the fitted skeleton: an orthographic projection from above and aside.

The world (z up, metres) is seen from azimuth ``azimuth_deg`` around z and
``elevation_deg`` above the floor. Voxels are painted far to near (painter's
order) as small squares, shaded by height and by part label when the fitter
labelled them; the floor of the play volume is drawn as a grid.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from bodypad.view.skeleton import EDGES, PALETTE, edge_colour

__all__ = ["ObliqueProjection", "scene_panel"]


class ObliqueProjection:
    """World points (metres) → panel pixels, fitted so the box ``lo``–``hi`` fills the panel.

    ``size`` is (width, height) pixels. :meth:`__call__` maps (N, 3) points to
    ((N, 2) float pixels, (N,) depth, larger = farther from the viewer).
    """

    def __init__(self, lo: np.ndarray, hi: np.ndarray, *, size: tuple[int, int], azimuth_deg: float = 35.0,
                 elevation_deg: float = 22.0, margin: float = 0.08) -> None:
        a, e = math.radians(azimuth_deg), math.radians(elevation_deg)
        # view axes in world coordinates: right, up (on screen), towards the viewer
        right = np.array([math.cos(a), math.sin(a), 0.0])
        forward = np.array([-math.sin(a), math.cos(a), 0.0])  # horizontal, away from the viewer
        up = np.array([0.0, 0.0, 1.0])
        screen_up = math.cos(e) * up + math.sin(e) * forward
        depth = math.cos(e) * forward - math.sin(e) * up
        self.axes = np.stack([right, screen_up, depth])  # (3, 3)
        self.size = size
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        p = corners @ self.axes.T
        pmin, pmax = p[:, :2].min(0), p[:, :2].max(0)
        w, h = size
        span = np.maximum(pmax - pmin, 1e-6)
        self.scale = float(min(w * (1 - 2 * margin) / span[0], h * (1 - 2 * margin) / span[1]))
        self.centre = (pmin + pmax) / 2.0

    def __call__(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p = np.atleast_2d(np.asarray(X, float)) @ self.axes.T
        w, h = self.size
        u = (p[:, 0] - self.centre[0]) * self.scale + w / 2.0
        v = h / 2.0 - (p[:, 1] - self.centre[1]) * self.scale
        return np.stack([u, v], axis=1), p[:, 2]


def _floor(img: np.ndarray, proj: ObliqueProjection, lo: np.ndarray, hi: np.ndarray, step: float = 0.5) -> None:
    xs = np.arange(math.ceil(lo[0] / step) * step, hi[0] + 1e-9, step)
    ys = np.arange(math.ceil(lo[1] / step) * step, hi[1] + 1e-9, step)
    segs = [((x, lo[1], 0.0), (x, hi[1], 0.0)) for x in xs] + [((lo[0], y, 0.0), (hi[0], y, 0.0)) for y in ys]
    for a, b in segs:
        uv, _ = proj(np.array([a, b]))
        cv2.line(img, tuple(np.round(uv[0]).astype(int)), tuple(np.round(uv[1]).astype(int)), (70, 70, 70), 1,
                 cv2.LINE_AA)
    o, _ = proj(np.array([[0, 0, 0], [0.5, 0, 0], [0, 0.5, 0], [0, 0, 0.5]], float))
    o = np.round(o).astype(int)
    for k, col in ((1, (60, 60, 230)), (2, (60, 200, 60)), (3, (230, 120, 60))):  # x red, y green, z blue
        cv2.line(img, tuple(o[0]), tuple(o[k]), col, 2, cv2.LINE_AA)


def scene_panel(centres: np.ndarray | None, joints: np.ndarray | None, *, size: tuple[int, int],
                lo: np.ndarray, hi: np.ndarray, voxel_m: float = 0.02, labels: np.ndarray | None = None,
                azimuth_deg: float = 35.0, elevation_deg: float = 22.0, label: str = "voxels + skeleton") -> np.ndarray:
    """The 3D panel, (height, width, 3) uint8 BGR.

    ``centres`` (M, 3) voxel centres, metres, world (or None); ``labels`` (M,)
    int part labels (-1 = unlabelled) for colouring; ``joints`` (15, 3)
    metres, world (NaN rows skipped). ``lo``/``hi`` bound the play volume.
    ``label`` is written top left.
    """
    w, h = size
    img = np.full((h, w, 3), 18, np.uint8)
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    proj = ObliqueProjection(lo, hi, size=size, azimuth_deg=azimuth_deg, elevation_deg=elevation_deg)
    _floor(img, proj, lo, hi)
    if centres is not None and len(centres):
        uv, depth = proj(centres)
        order = np.argsort(-depth)  # far first, near painted over them
        uv, depth = uv[order], depth[order]
        z = np.asarray(centres, float)[order, 2]
        shade = np.clip(0.55 + 0.45 * (z - lo[2]) / max(hi[2] - lo[2], 1e-6), 0.3, 1.0)
        if labels is not None and len(labels) == len(centres):
            lab = np.asarray(labels)[order]
            base = np.where(lab[:, None] >= 0, PALETTE[np.maximum(lab, 0) % len(PALETTE)], (200, 200, 200))
        else:
            base = np.broadcast_to(np.array([200, 200, 200], float), (len(z), 3))
        col = (base * shade[:, None]).astype(np.uint8)
        r = max(1, int(round(voxel_m * proj.scale * 0.6)))
        ui = np.round(uv).astype(int)
        for dy in range(-r, r + 1):
            for dx in range(-r, r + 1):
                u, v = ui[:, 0] + dx, ui[:, 1] + dy
                ok = (u >= 0) & (u < w) & (v >= 0) & (v < h)
                img[v[ok], u[ok]] = col[ok]
    if joints is not None:
        j = np.asarray(joints, float)
        ok = np.all(np.isfinite(j), axis=1)
        if ok.any():
            uv, _ = proj(np.nan_to_num(j))
            for a, b in EDGES:
                if ok[a] and ok[b]:
                    cv2.line(img, tuple(np.round(uv[a]).astype(int)), tuple(np.round(uv[b]).astype(int)),
                             edge_colour(a, b), 3, cv2.LINE_AA)
            for i in np.flatnonzero(ok):
                cv2.circle(img, tuple(np.round(uv[i]).astype(int)), 4, (255, 255, 255), -1, cv2.LINE_AA)
    cv2.putText(img, label, (8, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (200, 200, 200), 1, cv2.LINE_AA)
    return img
