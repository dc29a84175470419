"""Phantom volume out of a visual hull: the smallest part of it the silhouettes need, guided by the last fit.

A visual hull is every voxel whose centre falls inside every view's silhouette. Where two body parts'
viewing cones cross away from the body, it holds *phantom* volume: voxels that every view can explain by
another part behind or in front of them (the Y-pose's strip in front of the head, the wedge in front of the
chest when both forearms are held forward, and on a rig whose cameras face each other in pairs — the Pose2Sim
demo, effectively two viewing directions 50° apart — a good third of the hull). Silhouettes cannot tell a
phantom from a body part; which of the hull's voxels the silhouettes *need* they can.

The rule (:func:`needed_voxels`): each camera's image is cut into cells of about half a voxel's projected
side, and every voxel covers the cells of its projected square (in every camera that sees it) that hold some
voxel's projected centre. Voxels are visited from the farthest from the previous frame's body inwards (the
distance to its bones less each part's radius), and a voxel is dropped when each of its cells, in every camera,
is still covered by another voxel kept so far — so every cell the hull covered stays covered, and of two
explanations of a cell the one nearer the tracked body is kept. What is left is a thin core (a solid trunk keeps
only what its outline needs); :func:`phantom_free` gives back every hull voxel within ``grow`` voxels of that
core, and optionally those inside the previous body's parts (``near_m``), and the phantom — farther than that
from anything needed — is gone.

Measured on the Pose2Sim demo's reference capsules carved through its own four cameras (perfect silhouettes,
``docs/track_reference_silhouettes.py``, docs/fitting.md *2026-12-24*): the tracker on the raw hull 387 mm; on
the hull within 5 cm of the true body (an oracle) 112 mm; with the cover's core and the flank retry 77 mm, and
with ``bodypad track``'s recording fit (the previous body's volume kept too, ``near_m`` = 0) 112 mm.

The numpy functions here are the definition; ``phantom_free(..., compiled=True)`` runs the same steps as
loops compiled by numba (:mod:`bodypad.pipeline.fit._cover_nb`), the same voxels kept
(tests/fit/test_cover.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from bodypad.models.skeleton import BONES, JOINT_INDEX

__all__ = ["Projections", "camera_params", "project", "footprint_cells", "greedy_cover", "grow_back", "skeleton_distance",
           "needed_voxels", "phantom_free"]

_EDGES = tuple((JOINT_INDEX[a], JOINT_INDEX[b]) for a, b in BONES.values())


def skeleton_distance(pts: np.ndarray, joints: np.ndarray, radii: np.ndarray | None = None) -> np.ndarray:
    """(M,) metres from each point to the nearest bone of the skeleton ``joints`` (15, 3), less that bone's
    radius (``radii``, (10,) in BONES order; default 0: the distance to the bone's line); inf if no bone is
    finite. The segment distance is the fitter's (:func:`bodypad.pipeline.fit.limbs.segment_dist2`)."""
    from bodypad.pipeline.fit.limbs import segment_dist2

    d = np.full(len(pts), np.inf)
    for k, (a, b) in enumerate(_EDGES):
        pa, pb = joints[a], joints[b]
        if not (np.all(np.isfinite(pa)) and np.all(np.isfinite(pb))):
            continue
        r = 0.0 if radii is None else float(radii[k])
        np.minimum(d, np.sqrt(np.maximum(segment_dist2(pts, pa, pb), 0.0)) - r, out=d)
    return d


@dataclass
class Projections:
    """Every voxel's projection in every camera, as the cover uses it (one numpy pass, shared by both paths).

    ``u``, ``v`` (C, M) pixels; ``half`` (C, M) half the voxel's projected side, pixels; ``seen`` (C, M) in
    front and inside the image; ``px`` (C,) the cell side, pixels; ``nu``, ``nv`` (C,) cells across, down."""

    u: np.ndarray
    v: np.ndarray
    half: np.ndarray
    seen: np.ndarray
    px: np.ndarray
    nu: np.ndarray
    nv: np.ndarray


def camera_params(cam: Any) -> np.ndarray:
    """(31,) one camera as the cover's projection reads it: R (9, row-major), t (3), K's fx, skew, cx, fy, cy,
    the 12 OpenCV distortion coefficients k1 k2 p1 p2 k3 k4 k5 k6 s1 s2 s3 s4 (absent ones 0), width, height."""
    d = np.zeros(14)
    d[:len(cam.dist)] = np.ravel(cam.dist)
    if np.any(d[12:] != 0):
        raise NotImplementedError("tilted-sensor distortion (tau) is not supported by the phantom cover")
    K = np.asarray(cam.K, np.float64)
    return np.concatenate([np.asarray(cam.R, np.float64).ravel(), np.ravel(cam.t).astype(np.float64),
                           [K[0, 0], K[0, 1], K[0, 2], K[1, 1], K[1, 2]], d[:12],
                           [float(cam.size[0]), float(cam.size[1])]])


def _project_one(cam: Any, q: np.ndarray, X: np.ndarray, voxel_m: float) -> tuple[np.ndarray, ...]:
    """One camera's (u, v, half, seen) of points ``X``: :meth:`Camera.project`'s OpenCV model, with the
    camera-frame and pixel products written out element by element in a fixed order (a matrix product's order is
    BLAS's own) and the lens through :meth:`Camera.distort_normalised` (already element by element), so that the
    compiled twin (``_cover_nb.project``, on ``q`` = :func:`camera_params`) computes the same bits."""
    x, y, z = X[:, 0], X[:, 1], X[:, 2]
    xc = q[0] * x + q[1] * y + q[2] * z + q[9]
    yc = q[3] * x + q[4] * y + q[5] * z + q[10]
    zc = q[6] * x + q[7] * y + q[8] * z + q[11]
    front = zc > 1e-6
    zs = np.where(front, zc, 1.0)
    xd, yd = cam.distort_normalised(np.stack([xc / zs, yc / zs], axis=1)).T
    u = q[12] * xd + q[13] * yd + q[14]
    v = q[15] * yd + q[16]
    with np.errstate(invalid="ignore"):
        seen = front & np.isfinite(u) & np.isfinite(v) & (u >= 0) & (v >= 0) & (u < q[29]) & (v < q[30])
    half = 0.5 * q[12] * voxel_m / zs
    return np.where(seen, u, 0.0), np.where(seen, v, 0.0), half, seen


def project(cameras: Sequence[Any], centres: np.ndarray, voxel_m: float, *, cell: float = 0.5,
            compiled: bool = False) -> Projections:
    """The voxels' :class:`Projections`; a camera's cells are squares of ``cell`` times the mean projected
    voxel side (at least one pixel). ``compiled``: the projection's loop compiled (the same bits)."""
    centres = np.ascontiguousarray(centres, np.float64)
    params = np.stack([camera_params(c) for c in cameras])
    if compiled:
        from bodypad.pipeline.fit import _cover_nb

        u, v, half, seen = _cover_nb.project(params, centres, float(voxel_m))
    else:
        parts = [_project_one(cam, q, centres, float(voxel_m)) for cam, q in zip(cameras, params)]
        u, v, half, seen = (np.stack([p[i] for p in parts]) for i in range(4))
    c = len(cameras)
    px, nu, nv = np.ones(c), np.ones(c, np.int64), np.ones(c, np.int64)
    for k in range(c):
        if seen[k].any():
            px[k] = max(1.0, cell * 2.0 * float(half[k][seen[k]].mean()))
        nu[k], nv[k] = int(np.ceil(params[k, 29] / px[k])), int(np.ceil(params[k, 30] / px[k]))
    return Projections(u, v, half, seen, px, nu, nv)


def footprint_cells(proj: Projections) -> tuple[np.ndarray, np.ndarray, int]:
    """Every voxel's image cells, in CSR form: ``(start, cells, n_cells)``.

    Voxel ``i`` covers ``cells[start[i]:start[i + 1]]``: in each camera that sees its centre, the cells of
    the square of side ``2 · half`` around its projection, row by row, that hold some voxel's projected
    centre (the hull's own silhouette: at the edges a near voxel's square reaches past it, where no other
    voxel does, and would be needed there for nothing). Cell ids of different cameras never coincide.
    """
    c, n = proj.u.shape
    boxes, centre_cells, base = [], [], 0
    for k in range(c):
        ok, nu, nv = proj.seen[k], int(proj.nu[k]), int(proj.nv[k])
        inv = 1.0 / proj.px[k:k + 1]  # a cell's width as a reciprocal (numpy's and the compiled loop's product)
        u, v, h = proj.u[k], proj.v[k], proj.half[k]
        u0 = np.clip(np.floor((u - h) * inv), 0, nu - 1)
        u1 = np.clip(np.floor((u + h) * inv), 0, nu - 1)
        v0 = np.clip(np.floor((v - h) * inv), 0, nv - 1)
        v1 = np.clip(np.floor((v + h) * inv), 0, nv - 1)
        u0, u1, v0, v1 = (np.where(ok, a, 0).astype(np.int64) for a in (u0, u1, v0, v1))
        boxes.append((ok, u0, u1 - u0 + 1, v0, v1 - v0 + 1, nu, base))
        centre_cells.append(base + np.floor(v[ok] * inv).astype(np.int64) * nu + np.floor(u[ok] * inv).astype(np.int64))
        base += nu * nv
    counts = np.zeros(n, np.int64)
    for ok, _, du, _, dv, _, _ in boxes:
        counts += np.where(ok, du * dv, 0)
    start = np.zeros(n + 1, np.int64)
    np.cumsum(counts, out=start[1:])
    cells = np.empty(int(start[-1]), np.int64)
    pos = start[:-1].copy()
    for ok, u0, du, v0, dv, nu, b in boxes:
        ku, kv = (int(du[ok].max()), int(dv[ok].max())) if ok.any() else (0, 0)
        for j in range(kv):
            for i in range(ku):
                idx = np.flatnonzero(ok & (i < du) & (j < dv))
                cells[pos[idx] + j * du[idx] + i] = b + (v0[idx] + j) * nu + u0[idx] + i
        pos += np.where(ok, du * dv, 0)
    inside = np.zeros(base, bool)
    for cc in centre_cells:
        inside[cc] = True
    mine = inside[cells]
    owner = np.repeat(np.arange(n), np.diff(start))
    start = np.zeros(n + 1, np.int64)
    np.cumsum(np.bincount(owner[mine], minlength=n), out=start[1:])
    return start, cells[mine], base


def greedy_cover(order: np.ndarray, start: np.ndarray, cells: np.ndarray, n_cells: int) -> np.ndarray:
    """(M,) bool, the voxels kept: visit ``order``; drop a voxel when every one of its cells keeps another
    voxel (or it has none)."""
    count = np.bincount(cells, minlength=n_cells).astype(np.int64)
    keep = np.ones(len(start) - 1, bool)
    for i in order.tolist():
        mine = cells[start[i]:start[i + 1]]
        if not mine.size or count[mine].min() > 1:
            keep[i] = False
            np.subtract.at(count, mine, 1)
    return keep


def grow_back(core: np.ndarray, indices: np.ndarray, grow: int) -> np.ndarray:
    """(M,) bool: the voxels within ``grow`` steps of the 26-neighbourhood (Chebyshev distance) of a ``core``
    voxel, on the grid (``indices`` (M, 3))."""
    if grow <= 0 or not core.any():
        return core.copy()
    from scipy import ndimage

    ijk = np.asarray(indices, np.int64)
    lo = ijk.min(axis=0) - grow
    occ = np.zeros(tuple(int(q) for q in ijk.max(axis=0) - lo + grow + 1), bool)
    q = ijk[core] - lo
    occ[q[:, 0], q[:, 1], q[:, 2]] = True
    occ = ndimage.binary_dilation(occ, np.ones((3, 3, 3), bool), iterations=grow)
    q = ijk - lo
    return occ[q[:, 0], q[:, 1], q[:, 2]]


def needed_voxels(cameras: Sequence[Any], centres: np.ndarray, voxel_m: float, joints: np.ndarray, *,
                  radii: np.ndarray | None = None, cell: float = 0.5) -> np.ndarray:
    """(M,) bool: the hull's core the silhouettes need, dropping first what lies farthest from the skeleton
    ``joints`` (its bones' surfaces, with ``radii``). The definition (numpy and a plain loop)."""
    start, cells, n_cells = footprint_cells(project(cameras, centres, voxel_m, cell=cell))
    order = np.argsort(-skeleton_distance(centres, joints, radii), kind="stable")
    return greedy_cover(order, start, cells, n_cells)


def phantom_free(cameras: Sequence[Any], centres: np.ndarray, indices: np.ndarray, voxel_m: float,
                 joints: np.ndarray, *, radii: np.ndarray | None = None, cell: float = 0.5, grow: int = 1,
                 near_m: float = -np.inf, compiled: bool = False) -> np.ndarray:
    """(M,) bool, the hull's voxels to fit: those within ``grow`` voxels (26-neighbourhood steps) of the
    needed core, and those within ``near_m`` of the skeleton's surface.

    ``compiled``: the distances, cells, cover and growing in loops compiled by numba
    (:mod:`bodypad.pipeline.fit._cover_nb`), the same voxels kept as this definition's."""
    proj = project(cameras, centres, voxel_m, cell=cell, compiled=compiled)
    if compiled:
        from bodypad.pipeline.fit import _cover_nb as nb

        distance = nb.skeleton_distance(centres, joints, radii, _EDGES)
        order = np.argsort(-distance, kind="stable")
        keep = nb.cover(proj, order, np.asarray(indices, np.int64), int(grow))
    else:
        distance = skeleton_distance(centres, joints, radii)
        order = np.argsort(-distance, kind="stable")
        keep = grow_back(greedy_cover(order, *footprint_cells(proj)), indices, grow)
    return keep | (distance <= near_m)
