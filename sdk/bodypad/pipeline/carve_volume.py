"""The play volume of an imported rig, derived from where its cameras look (docs/carving.md)."""

from __future__ import annotations

import logging

import numpy as np

from bodypad.camera import CameraGroup
from bodypad.errors import RigError

__all__ = ["volume_from_cameras", "coverage"]

log = logging.getLogger(__name__)


def coverage(cameras: CameraGroup, points: np.ndarray) -> np.ndarray:
    """(N, 3) world points, metres → (N,) int number of cameras whose image holds them (in front)."""
    n = np.zeros(len(points), np.int32)
    for cam in cameras:
        uv, z = cam.project(points, return_depth=True)
        with np.errstate(invalid="ignore"):
            n += cam.in_image(uv) & (z > 0)
    return n


def volume_from_cameras(cameras: CameraGroup, *, height_m: float = 2.2, step_m: float = 0.05,
                        probe_z_m: tuple[float, ...] = (0.0, 1.0), margin_m: float = 1.0,
                        ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """The box over the floor region seen by at least n − 1 cameras (n ≤ 2: all), z from 0 to ``height_m``.

    The floor (z = 0, world z up) is sampled every ``step_m`` over the
    cameras' footprint (the box around their centres, ``margin_m`` wider); a
    floor point counts when it is seen by enough cameras at every height of
    ``probe_z_m``. Returns ((xlo, ylo, 0), (xhi, yhi, height_m)), metres.
    Raises :class:`bodypad.errors.RigError` if no floor point qualifies.
    """
    n = len(cameras)
    need = n - 1 if n >= 3 else n
    centres = np.stack([c.centre for c in cameras])
    lo = centres[:, :2].min(axis=0) - margin_m
    hi = centres[:, :2].max(axis=0) + margin_m
    xs = np.arange(lo[0], hi[0] + 1e-9, step_m)
    ys = np.arange(lo[1], hi[1] + 1e-9, step_m)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    xy = np.stack([gx.ravel(), gy.ravel()], axis=1)
    ok = np.ones(len(xy), bool)
    for z in probe_z_m:
        pts = np.concatenate([xy, np.full((len(xy), 1), z)], axis=1)
        ok &= coverage(cameras, pts) >= need
    if not ok.any():
        raise RigError("no floor region is seen by enough cameras to carve in; set carve.bounds",
                       field="carve.bounds", expected=f"floor points seen by ≥ {need} of {n} cameras", got="none")
    sel = xy[ok]
    a = sel.min(axis=0) - step_m / 2
    b = sel.max(axis=0) + step_m / 2
    log.info("play volume from %d cameras: x %.2f…%.2f, y %.2f…%.2f, z 0…%.2f m", n, a[0], b[0], a[1], b[1], height_m)
    return (float(a[0]), float(a[1]), 0.0), (float(b[0]), float(b[1]), float(height_m))
