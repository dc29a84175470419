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
    pelvis = np.array([0.0, 0.0, 0.53 * H])
    tb = np.radians(bend_deg)
    up = np.array([0.0, np.sin(tb), np.cos(tb)])
    neck = pelvis + up * 0.29 * H
    j[J["pelvis"]], j[J["neck"]] = pelvis, neck
    j[J["head"]] = neck + up * 0.11 * H
    for side, s in (("left", -1), ("right", 1)):
        sh = neck + np.array([s * 0.115 * H, 0, 0]) - up * 0.02 * H
        j[J[f"{side}_shoulder"]] = sh
        ua, la = (left_arm if side == "left" else right_arm)
        el = sh + _u(ua) * 0.186 * H
        j[J[f"{side}_elbow"]] = el
        j[J[f"{side}_hand"]] = el + _u(la) * 0.146 * H
        hip = pelvis + np.array([s * 0.05 * H, 0, 0])
        j[J[f"{side}_hip"]] = hip
        ul, ll = (left_leg if side == "left" else right_leg)
        kn = hip + _u(ul) * 0.245 * H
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


def occupancy(j: np.ndarray, grid: VoxelGridSpec = GRID, H: float = 1.75, *, inflate: float = 0.0) -> Hull:
    """Voxelise the capsule body around skeleton ``j`` (15, 3); ``inflate`` grows every part (metres)."""
    lo = np.asarray(grid.lo)
    vm = grid.voxel_m
    bmin = np.maximum(j.min(0) - 0.25, lo)
    bmax = np.minimum(j.max(0) + 0.25, np.asarray(grid.hi))
    bmin[2] = max(lo[2], 0.0)
    i0 = np.floor((bmin - lo) / vm).astype(int)
    i1 = np.ceil((bmax - lo) / vm).astype(int)
    ii, jj, kk = np.meshgrid(*[np.arange(a, b) for a, b in zip(i0, i1)], indexing="ij")
    idx = np.stack([ii.ravel(), jj.ravel(), kk.ravel()], 1)
    p = lo + (idx + 0.5) * vm
    r = radii(H) + inflate
    occ = np.zeros(len(p), bool)
    caps = [("head", "head", 0.065 * H), ("head", "neck", r[J["neck"]])]
    for s in ("left", "right"):
        caps += [(f"{s}_shoulder", f"{s}_elbow", r[J[f"{s}_shoulder"]]),
                 (f"{s}_elbow", f"{s}_hand", r[J[f"{s}_hand"]]),
                 (f"{s}_hip", f"{s}_knee", r[J[f"{s}_hip"]] * 0.9),
                 (f"{s}_knee", f"{s}_foot", r[J[f"{s}_knee"]])]
    for a, b, rad in caps:
        occ |= _seg_d2(p, j[J[a]], j[J[b]]) <= (rad + inflate) ** 2
    # hands and feet
    for s in ("left", "right"):
        el, hd = j[J[f"{s}_elbow"]], j[J[f"{s}_hand"]]
        tip = hd + _u(hd - el) * 0.07 * H
        occ |= _seg_d2(p, hd, tip) <= (0.022 * H + inflate) ** 2
        ft = j[J[f"{s}_foot"]]
        fwd = _u(np.cross(j[J["left_hip"]] - j[J["right_hip"]], [0, 0, 1.0]))
        toe = ft + fwd * 0.12 * H + np.array([0, 0, -0.025 * H])
        occ |= _seg_d2(p, ft + np.array([0, 0, -0.02 * H]) - fwd * 0.02 * H, toe) <= (0.025 * H + inflate) ** 2
    # torso: elliptic cylinder pelvis−0.04H … neck
    n, pe = j[J["neck"]], j[J["pelvis"]]
    ax = _u(n - pe)
    lat = _u(j[J["left_shoulder"]] - j[J["right_shoulder"]])
    lat = _u(lat - (lat @ ax) * ax)
    fw = np.cross(lat, ax)
    d = p - pe
    s = d @ ax
    u = d @ lat
    v = d @ fw
    a, b = 0.095 * H + inflate, 0.065 * H + inflate
    occ |= (s >= -0.05 * H) & (s <= np.linalg.norm(n - pe)) & ((u / a) ** 2 + (v / b) ** 2 <= 1)
    occ &= p[:, 2] >= 0
    sel = idx[occ].astype(np.int32)
    return Hull(indices=sel, centres=p[occ], views=np.full(len(sel), 4, np.uint8), n_views=4, voxel_m=vm)
