"""The phantom cover's loops compiled by numba: :mod:`bodypad.pipeline.fit.cover`'s steps, the same voxels kept.

Why compiled: the definition builds every voxel's cell list (a few per camera), then visits the voxels one by
one — ~100 ms a frame for a 14 000-voxel hull in numpy and a Python loop, against the fitter's ~5 ms budget.
Here one pass per step: the bones' distances (the fitter's segment distance, :func:`compiled._seg_d2`, the
same operations), each voxel's cells that hold a voxel's centre listed once, as the definition's
``footprint_cells`` lists them (the same floor / clip, int32 cell ids), the greedy visit over those lists, and
the growing back by scanning each voxel's neighbourhood in a dense box. No ``fastmath``: the same floating-point
operations, the same results.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from bodypad.pipeline.fit.compiled import _seg_d2

_JIT = dict(cache=True, nogil=True)


@njit(**_JIT)
def _distance(pts, a, ab, l2, r, ok):
    n = pts.shape[0]
    d = np.full(n, np.inf)
    for k in range(a.shape[0]):
        if not ok[k]:
            continue
        for i in range(n):
            d2, _ = _seg_d2(pts[i, 0], pts[i, 1], pts[i, 2], a[k], ab[k], l2[k])
            e = math.sqrt(max(d2, 0.0)) - r[k]
            if e < d[i]:
                d[i] = e
    return d


def skeleton_distance(pts: np.ndarray, joints: np.ndarray, radii, edges) -> np.ndarray:
    """:func:`cover.skeleton_distance`, compiled."""
    a = np.zeros((len(edges), 3))
    ab = np.zeros((len(edges), 3))
    l2 = np.zeros(len(edges))
    r = np.zeros(len(edges))
    ok = np.zeros(len(edges), np.bool_)
    for k, (i, j) in enumerate(edges):
        pa, pb = joints[i], joints[j]
        if np.all(np.isfinite(pa)) and np.all(np.isfinite(pb)):
            ok[k] = True
            a[k], ab[k] = pa, pb - pa
            l2[k] = float(ab[k] @ ab[k])  # as limbs.segment_dist2 computes it
            r[k] = 0.0 if radii is None else float(radii[k])
    return _distance(np.ascontiguousarray(pts, np.float64), a, ab, l2, r, ok)


@njit(**_JIT)
def project(params, X, voxel_m):
    """:func:`cover._project_one` for every camera (rows of ``params``), compiled: the same operations."""
    c, n = params.shape[0], X.shape[0]
    U = np.zeros((c, n))
    V = np.zeros((c, n))
    Hf = np.zeros((c, n))
    seen = np.zeros((c, n), np.bool_)
    for k in range(c):
        q = params[k]
        k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4 = (q[17], q[18], q[19], q[20], q[21], q[22], q[23], q[24],
                                                          q[25], q[26], q[27], q[28])
        for i in range(n):
            x, y, z = X[i, 0], X[i, 1], X[i, 2]
            xc = q[0] * x + q[1] * y + q[2] * z + q[9]
            yc = q[3] * x + q[4] * y + q[5] * z + q[10]
            zc = q[6] * x + q[7] * y + q[8] * z + q[11]
            front = zc > 1e-6
            zs = zc if front else 1.0
            xn = xc / zs
            yn = yc / zs
            r2 = xn * xn + yn * yn
            r4 = r2 * r2
            r6 = r4 * r2
            radial = (1 + k1 * r2 + k2 * r4 + k3 * r6) / (1 + k4 * r2 + k5 * r4 + k6 * r6)
            xd = xn * radial + 2 * p1 * xn * yn + p2 * (r2 + 2 * xn * xn) + s1 * r2 + s2 * r4
            yd = yn * radial + p1 * (r2 + 2 * yn * yn) + 2 * p2 * xn * yn + s3 * r2 + s4 * r4
            u = q[12] * xd + q[13] * yd + q[14]
            v = q[15] * yd + q[16]
            ok = front and math.isfinite(u) and math.isfinite(v) and u >= 0 and v >= 0 and u < q[29] and v < q[30]
            Hf[k, i] = 0.5 * q[12] * voxel_m / zs
            if ok:
                U[k, i] = u
                V[k, i] = v
                seen[k, i] = True
    return U, V, Hf, seen


@njit(**_JIT)
def _box(u, v, h, inv, nu, nv):
    u0 = min(max(math.floor((u - h) * inv), 0.0), nu - 1.0)
    u1 = min(max(math.floor((u + h) * inv), 0.0), nu - 1.0)
    v0 = min(max(math.floor((v - h) * inv), 0.0), nv - 1.0)
    v1 = min(max(math.floor((v + h) * inv), 0.0), nv - 1.0)
    return int(u0), int(u1), int(v0), int(v1)


@njit(**_JIT)
def _cover(U, V, Hf, seen, inv, nu, nv, order, ijk, grow):
    c, n = U.shape
    base = np.zeros(c + 1, np.int64)
    for k in range(c):
        base[k + 1] = base[k] + nu[k] * nv[k]
    inside = np.zeros(base[c], np.bool_)
    box = np.zeros((n, c, 4), np.int32)  # each voxel's cell square per camera (u0, u1, v0, v1); u1 < u0: unseen
    start = np.zeros(n + 1, np.int64)   # an upper bound of each voxel's cells first: its squares' areas
    for i in range(n):
        area = 0
        for k in range(c):
            if seen[k, i]:
                inside[base[k] + int(math.floor(V[k, i] * inv[k])) * nu[k] + int(math.floor(U[k, i] * inv[k]))] = True
                u0, u1, v0, v1 = _box(U[k, i], V[k, i], Hf[k, i], inv[k], nu[k], nv[k])
                box[i, k, 0], box[i, k, 1], box[i, k, 2], box[i, k, 3] = u0, u1, v0, v1
                area += (u1 - u0 + 1) * (v1 - v0 + 1)
            else:
                box[i, k, 0], box[i, k, 1] = 1, 0
        start[i + 1] = start[i] + area
    # each voxel's cells that hold a voxel's centre, listed once (camera, row, column: the definition's order),
    # so that the visit below reads a short list instead of re-scanning the squares
    cells = np.empty(start[n], np.int32)
    stop = np.empty(n, np.int64)
    count = np.zeros(base[c], np.int32)
    for i in range(n):
        w = start[i]
        for k in range(c):
            for y in range(box[i, k, 2], box[i, k, 3] + 1):
                row = base[k] + y * nu[k]
                for x in range(box[i, k, 0], box[i, k, 1] + 1):
                    if inside[row + x]:
                        count[row + x] += 1
                        cells[w] = row + x
                        w += 1
        stop[i] = w
    core = np.ones(n, np.bool_)
    for q in range(n):
        i = order[q]
        drop = True
        for w in range(start[i], stop[i]):
            if count[cells[w]] <= 1:
                drop = False
                break
        if drop:
            core[i] = False
            for w in range(start[i], stop[i]):
                count[cells[w]] -= 1
    if grow <= 0 or n == 0:
        return core
    lo = np.empty(3, np.int64)
    hi = np.empty(3, np.int64)
    for a in range(3):
        lo[a] = ijk[0, a]
        hi[a] = ijk[0, a]
        for i in range(n):
            lo[a] = min(lo[a], ijk[i, a])
            hi[a] = max(hi[a], ijk[i, a])
    s0, s1, s2 = hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1
    occ = np.zeros((s0, s1, s2), np.bool_)
    anyc = False
    for i in range(n):
        if core[i]:
            occ[ijk[i, 0] - lo[0], ijk[i, 1] - lo[1], ijk[i, 2] - lo[2]] = True
            anyc = True
    if not anyc:
        return core
    keep = np.zeros(n, np.bool_)
    for i in range(n):
        x, y, z = ijk[i, 0] - lo[0], ijk[i, 1] - lo[1], ijk[i, 2] - lo[2]
        found = False
        for a in range(max(x - grow, 0), min(x + grow, s0 - 1) + 1):
            for b in range(max(y - grow, 0), min(y + grow, s1 - 1) + 1):
                for e in range(max(z - grow, 0), min(z + grow, s2 - 1) + 1):
                    if occ[a, b, e]:
                        found = True
                        break
                if found:
                    break
            if found:
                break
        keep[i] = found
    return keep


def cover(proj, order: np.ndarray, ijk: np.ndarray, grow: int) -> np.ndarray:
    """``grow_back(greedy_cover(order, *footprint_cells(proj)), ijk, grow)``, compiled."""
    return _cover(proj.u, proj.v, proj.half, proj.seen, 1.0 / proj.px, proj.nu, proj.nv,
                  np.ascontiguousarray(order, np.int64), np.ascontiguousarray(ijk, np.int64), int(grow))


def warm_up() -> None:
    """Compile (or load) the loops on tiny inputs, so no frame pays for it."""
    from bodypad.pipeline.fit.cover import Projections

    z = np.zeros((1, 1))
    proj = Projections(z, z.copy(), z + 1.0, np.ones((1, 1), np.bool_), np.ones(1), np.ones(1, np.int64),
                       np.ones(1, np.int64))
    cover(proj, np.zeros(1, np.int64), np.zeros((1, 3), np.int64), 1)
    _distance(np.zeros((1, 3)), np.zeros((1, 3)), np.ones((1, 3)), np.ones(1), np.zeros(1), np.ones(1, np.bool_))
    project(np.zeros((1, 31)), np.zeros((1, 3)), 0.02)
