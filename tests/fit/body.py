"""A capsule body voxelised on a grid: the fitter's own test scene (no cameras, no carving).

Proportions are anthropometric fractions of the stature H (Drillis &
Contini); the skeleton follows CONVENTIONS §2. Poses are given by arm and
leg directions in the body frame (x = the player's right, y = forward,
z = up before the body's yaw is applied).
"""

from __future__ import annotations

import numpy as np

from bodypad.models.grid import VoxelGridSpec
from bodypad.models.skeleton import JOINT_INDEX as J
from bodypad.pipeline.types import Hull

GRID = VoxelGridSpec(lo=(-1.0, -1.0, 0.0), hi=(1.0, 1.0, 2.2), voxel_m=0.02)

DOWN = np.array([0.0, 0.0, -1.0])


def _u(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def skeleton(*, H: float = 1.75, x: float = 0.0, y: float = 0.0, yaw_deg: float = 0.0,
             left_arm=((-1, 0, -3), (-1, 0, -3)), right_arm=((1, 0, -3), (1, 0, -3)),
             left_leg=(DOWN, DOWN), right_leg=(DOWN, DOWN), bend_deg: float = 0.0) -> np.ndarray:
    """(15, 3) joints, metres, world. Arm/leg args: directions (upper, lower) in the body frame.

    The player faces +y at yaw 0 (their left is −x). ``bend_deg`` tilts the
    trunk forward about the pelvis.
    """
    j = np.zeros((15, 3))
    pelvis = np.array([0.0, 0.0, 0.52 * H])
    tb = np.radians(bend_deg)
    up = np.array([0.0, np.sin(tb), np.cos(tb)])
    neck = pelvis + up * 0.315 * H
    j[J["pelvis"]], j[J["neck"]] = pelvis, neck
    j[J["head"]] = neck + up * 0.10 * H
    for side, s in (("left", -1), ("right", 1)):
        sh = neck + np.array([s * 0.105 * H, 0, 0]) - up * 0.035 * H
        j[J[f"{side}_shoulder"]] = sh
        ua, la = (left_arm if side == "left" else right_arm)
        el = sh + _u(ua) * 0.186 * H
        j[J[f"{side}_elbow"]] = el
        j[J[f"{side}_hand"]] = el + _u(la) * 0.146 * H
        hip = pelvis + np.array([s * 0.052 * H, 0, 0])
        j[J[f"{side}_hip"]] = hip
        ul, ll = (left_leg if side == "left" else right_leg)
        kn = hip + _u(ul) * 0.235 * H
        j[J[f"{side}_knee"]] = kn
        j[J[f"{side}_foot"]] = kn + _u(ll) * 0.246 * H
    yaw = np.radians(yaw_deg)
    R = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    return j @ R.T + np.array([x, y, 0.0])


def radii(H: float = 1.75) -> np.ndarray:
    """(15,) part radius at each joint, metres (the truth the fit table uses)."""
    r = np.zeros(15)
    r[J["head"]] = 0.06 * H
    r[J["neck"]] = 0.035 * H
    r[J["pelvis"]] = 0.08 * H
    for s in ("left", "right"):
        r[J[f"{s}_shoulder"]] = 0.026 * H
        r[J[f"{s}_elbow"]] = 0.022 * H
        r[J[f"{s}_hand"]] = 0.018 * H
        r[J[f"{s}_hip"]] = 0.045 * H
        r[J[f"{s}_knee"]] = 0.032 * H
        r[J[f"{s}_foot"]] = 0.025 * H
    return r


def _seg_d2(p, a, b):
    ab = b - a
    t = np.clip(((p - a) @ ab) / max(float(ab @ ab), 1e-12), 0, 1)
    e = p - a - np.outer(t, ab)
    return np.einsum("ij,ij->i", e, e)


class _Raster:
    """A dense boolean block of the grid around the body; primitives are drawn inside their own boxes."""

    def __init__(self, grid: VoxelGridSpec, lo_m: np.ndarray, hi_m: np.ndarray) -> None:
        self.lo = np.asarray(grid.lo)
        self.vm = grid.voxel_m
        self.shape = np.asarray(grid.shape)
        self.i0 = np.clip(np.floor((lo_m - self.lo) / self.vm).astype(int), 0, self.shape)
        self.i1 = np.clip(np.ceil((hi_m - self.lo) / self.vm).astype(int), 0, self.shape)
        self.occ = np.zeros(tuple(self.i1 - self.i0), bool)

    def draw(self, lo_m: np.ndarray, hi_m: np.ndarray, inside) -> None:
        a = np.clip(np.floor((lo_m - self.lo) / self.vm).astype(int), self.i0, self.i1)
        b = np.clip(np.ceil((hi_m - self.lo) / self.vm).astype(int), self.i0, self.i1)
        if np.any(b <= a):
            return
        ii, jj, kk = np.meshgrid(*[np.arange(x, y) for x, y in zip(a, b)], indexing="ij")
        idx = np.stack([ii.ravel(), jj.ravel(), kk.ravel()], 1)
        p = self.lo + (idx + 0.5) * self.vm
        m = inside(p)
        sel = idx[m] - self.i0
        self.occ[sel[:, 0], sel[:, 1], sel[:, 2]] = True

    def capsule(self, a: np.ndarray, b: np.ndarray, r: float) -> None:
        lo, hi = np.minimum(a, b) - r, np.maximum(a, b) + r
        self.draw(lo, hi, lambda p: _seg_d2(p, a, b) <= r * r)


def occupancy(j: np.ndarray, grid: VoxelGridSpec = GRID, H: float = 1.75, *, inflate: float = 0.0) -> Hull:
    """Voxelise the capsule body around skeleton ``j`` (15, 3); ``inflate`` grows every part (metres)."""
    ras = _Raster(grid, j.min(0) - 0.4, j.max(0) + 0.4)
    r = radii(H) + inflate
    caps = [("head", "head", 0.065 * H + inflate), ("head", "neck", r[J["neck"]])]
    for s in ("left", "right"):
        caps += [(f"{s}_shoulder", f"{s}_elbow", r[J[f"{s}_shoulder"]]),
                 (f"{s}_elbow", f"{s}_hand", r[J[f"{s}_hand"]]),
                 (f"{s}_hip", f"{s}_knee", r[J[f"{s}_hip"]] * 0.9),
                 (f"{s}_knee", f"{s}_foot", r[J[f"{s}_knee"]])]
    for a, b, rad in caps:
        ras.capsule(j[J[a]], j[J[b]], rad)
    fwd = _u(np.cross(j[J["left_hip"]] - j[J["right_hip"]], [0, 0, 1.0]))
    for s in ("left", "right"):
        el, hd = j[J[f"{s}_elbow"]], j[J[f"{s}_hand"]]
        ras.capsule(hd, hd + _u(hd - el) * 0.07 * H, 0.022 * H + inflate)
        ft = j[J[f"{s}_foot"]]
        toe = ft + fwd * 0.12 * H + np.array([0, 0, -0.025 * H])
        ras.capsule(ft + np.array([0, 0, -0.02 * H]) - fwd * 0.02 * H, toe, 0.025 * H + inflate)
    # torso: elliptic cylinder pelvis−0.05H … neck
    n, pe = j[J["neck"]], j[J["pelvis"]]
    ax = _u(n - pe)
    lat = _u(j[J["left_shoulder"]] - j[J["right_shoulder"]])
    lat = _u(lat - (lat @ ax) * ax)
    fw = np.cross(lat, ax)
    a, b = 0.095 * H + inflate, 0.065 * H + inflate
    length = float(np.linalg.norm(n - pe))

    def torso(p: np.ndarray) -> np.ndarray:
        d = p - pe
        s_, u, v = d @ ax, d @ lat, d @ fw
        return (s_ >= -0.05 * H) & (s_ <= length) & ((u / a) ** 2 + (v / b) ** 2 <= 1)

    ras.draw(np.minimum(n, pe) - 0.25, np.maximum(n, pe) + 0.25, torso)
    idx = np.argwhere(ras.occ) + ras.i0
    idx = idx[np.lexsort((idx[:, 2], idx[:, 1], idx[:, 0]))].astype(np.int32)
    p = ras.lo + (idx + 0.5) * ras.vm
    keep = p[:, 2] >= 0
    idx, p = idx[keep], p[keep]
    return Hull(indices=idx, centres=p, views=np.full(len(idx), 4, np.uint8), n_views=4, voxel_m=ras.vm)
