"""The fitter's per-voxel loops compiled (numba), equal to the numpy definitions bit for bit.

Why compiled: the limb step (METHOD §5.4: the sphere steps of ~5 limb fits a frame, the nearest-limb
assignment, the outer edges and sections) was ~60 % of the fitter and the torso steps (§5.1, §5.3) ~27 %,
and their cost was the number of numpy calls on a few hundred voxels each — ~1-2 µs of dispatch apiece, ~4,300 calls a frame — not arithmetic
(docs/performance.md, *The fitter's percentiles*). One compiled loop per query (a sphere's centroid: 8
numpy calls) costs one call. numba compiles these loops from Python source at first use and caches the
machine code beside this file; a hand-written C extension would need a compiler on every player's
machine, which a wheel of numba does not.

Every kernel computes the very floating-point operations of its numpy definition in
:mod:`bodypad.pipeline.fit.limbs` (:class:`~bodypad.pipeline.fit.limbs.Kernels`), in the same order: the squared
distance ``(dx² + dz²) + dy²`` (:func:`geometry._sq3`), the row dot ``(x·v₀ + y·v₁) + z·v₂``
(:func:`geometry.dot_rows`), sums in row order (:func:`geometry.row_sum`), the segment distance's
``(dd − s·2t) + t²·l2``, and numpy's linear percentile; no ``fastmath`` (no reassociation, no fused
multiply-adds). So the tracker's results are the same to the bit on either path
(tests/fit/test_compiled.py compares every kernel, and the whole tracker over a session).

:class:`CompiledKernels` is what ``fit.kernels = "compiled"`` (or ``"auto"`` when numba imports) gives the
tracker; :class:`bodypad.pipeline.fit.limbs.Kernels` is the numpy definition.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from bodypad.pipeline.fit.limbs import Kernels

__all__ = ["CompiledKernels", "warm_up"]

_JIT = dict(cache=True, nogil=True)


@njit(**_JIT)
def _seg_d2(x, y, z, a, ab, l2):
    """Squared distance of one point to the segment a → a + ab: ``limbs.segment_dist2``'s operations."""
    dx = x - a[0]
    dy = y - a[1]
    dz = z - a[2]
    dd = (dx * dx + dz * dz) + dy * dy
    if l2 < 1e-12:
        return dd, dd
    s = (dx * ab[0] + dy * ab[1]) + dz * ab[2]
    t = s / l2
    if t < 0.0:
        t = 0.0
    if t > 1.0:
        t = 1.0
    return (dd - s * (2 * t)) + (t * t) * l2, dd


@njit(**_JIT)
def _seg_mask(pts, pool, a, ab, l2, r2):
    n = pts.shape[0]
    out = np.zeros(n, np.bool_)
    for i in range(n):
        if pool is not None and not pool[i]:
            continue
        d2, _ = _seg_d2(pts[i, 0], pts[i, 1], pts[i, 2], a, ab, l2)
        out[i] = d2 <= r2
    return out


@njit(**_JIT)
def _segment_pass(x, y, z, a, ab, l2, out, dd_out):
    """``out`` = squared distances of the points (x, y, z) to the segment a → a + ab, ``dd_out`` to ``a``:
    ``limbs.segment_dist2``'s operations (and ``_seg_d2``'s), a segment at a time so the loop vectorises."""
    a0, a1, a2 = a[0], a[1], a[2]
    b0, b1, b2 = ab[0], ab[1], ab[2]
    if l2 < 1e-12:
        for i in range(x.shape[0]):
            dx = x[i] - a0
            dy = y[i] - a1
            dz = z[i] - a2
            dd = (dx * dx + dz * dz) + dy * dy
            out[i] = dd
            dd_out[i] = dd
        return
    for i in range(x.shape[0]):
        dx = x[i] - a0
        dy = y[i] - a1
        dz = z[i] - a2
        dd = (dx * dx + dz * dz) + dy * dy
        s = (dx * b0 + dy * b1) + dz * b2
        t = s / l2
        t = 0.0 if t < 0.0 else t
        t = 1.0 if t > 1.0 else t
        out[i] = (dd - s * (2 * t)) + (t * t) * l2
        dd_out[i] = dd


@njit(**_JIT)
def _assign(pts, starts, abs_, l2s):
    """Per point the nearest of K chains (2 segments each: rows 2k, 2k+1), its squared distance, and the
    squared distances to each chain's root (``limbs.assign_to_limbs``)."""
    n = pts.shape[0]
    k_n = starts.shape[0] // 2
    idx = np.zeros(n, np.intp)
    best = np.empty(n)
    root_d2 = np.empty((k_n, n))
    x = np.ascontiguousarray(pts[:, 0])
    y = np.ascontiguousarray(pts[:, 1])
    z = np.ascontiguousarray(pts[:, 2])
    da = np.empty(n)
    db = np.empty(n)
    scratch = np.empty(n)
    for k in range(k_n):
        _segment_pass(x, y, z, starts[2 * k], abs_[2 * k], l2s[2 * k], da, root_d2[k])
        _segment_pass(x, y, z, starts[2 * k + 1], abs_[2 * k + 1], l2s[2 * k + 1], db, scratch)
        for i in range(n):
            d = da[i] if da[i] <= db[i] else db[i]  # np.minimum of two finite values
            if k == 0:
                best[i] = d
            elif d < best[i]:  # the first of equal minima, as np.argmin
                idx[i] = k
                best[i] = d
    return idx, best, root_d2


@njit(**_JIT)
def _percentile(v, q):
    """numpy's linear percentile of a 1-D finite non-empty array (``geometry.percentile``'s arithmetic)."""
    n = v.shape[0]
    pos = (n - 1) * (q / 100)
    if pos >= n - 1:
        return v.max()
    lo = int(np.floor(pos)) if pos > 0 else 0
    gamma = pos - lo
    part = np.partition(v, lo)  # the two order statistics around pos: any selection gives the same values
    a = part[lo]
    b = part[lo + 1:].min()
    diff = b - a
    if gamma >= 0.5:
        return b - diff * (1 - gamma)
    return a + diff * gamma


@njit(**_JIT)
def _extremity(pts, pool, origin, direction, radius2, max_reach, min_voxels):
    n = pts.shape[0]
    vals = np.empty(n)
    k = 0
    for i in range(n):
        if pool is not None and not pool[i]:
            continue
        dx = pts[i, 0] - origin[0]
        dy = pts[i, 1] - origin[1]
        dz = pts[i, 2] - origin[2]
        s = (dx * direction[0] + dy * direction[1]) + dz * direction[2]
        r2 = ((dx * dx + dz * dz) + dy * dy) - s * s
        if s > 0 and s <= max_reach and r2 <= radius2:
            vals[k] = s
            k += 1
    if k < min_voxels:
        return np.nan, False
    return _percentile(vals[:k], 98.0), True


@njit(**_JIT)
def _edge_values(pts, joint, outward, r2):
    n = pts.shape[0]
    vals = np.empty(n)
    k = 0
    for i in range(n):
        dx = pts[i, 0] - joint[0]
        dy = pts[i, 1] - joint[1]
        dz = pts[i, 2] - joint[2]
        if (dx * dx + dz * dz) + dy * dy <= r2:
            vals[k] = (dx * outward[0] + dy * outward[1]) + dz * outward[2]
            k += 1
    return vals[:k]


@njit(**_JIT)
def _section(pts, joint, bone, lo, hi, reach2):
    """The offsets from ``joint`` of the points in a limb's cross-section (``limbs._section``'s mask), in order."""
    n = pts.shape[0]
    out = np.empty((n, 3))
    k = 0
    for i in range(n):
        dx = pts[i, 0] - joint[0]
        dy = pts[i, 1] - joint[1]
        dz = pts[i, 2] - joint[2]
        s = (dx * bone[0] + dy * bone[1]) + dz * bone[2]
        r2 = ((dx * dx + dz * dz) + dy * dy) - s * s
        if s >= lo and s <= hi and r2 <= reach2:
            out[k, 0] = dx
            out[k, 1] = dy
            out[k, 2] = dz
            k += 1
    return out[:k]


@njit(**_JIT)
def _slab_mean(pts, joint, bone, lo, hi, reach2, min_voxels):
    d = _section(pts, joint, bone, lo, hi, reach2)
    k = d.shape[0]
    out = np.zeros(3)
    if k < min_voxels:
        return out, False
    sx = 0.0
    sy = 0.0
    sz = 0.0
    for i in range(k):
        sx += d[i, 0]
        sy += d[i, 1]
        sz += d[i, 2]
    out[0] = sx / k
    out[1] = sy / k
    out[2] = sz / k
    return out, True


@njit(**_JIT)
def _section_width(pts, joint, bone, outward, lo, hi, reach2, percentile, min_voxels):
    d = _section(pts, joint, bone, lo, hi, reach2)
    k = d.shape[0]
    if k < min_voxels:
        return np.nan, False
    u = np.empty(k)
    for i in range(k):
        u[i] = (d[i, 0] * outward[0] + d[i, 1] * outward[1]) + d[i, 2] * outward[2]
    return _percentile(u, percentile) - _percentile(u, 100.0 - percentile), True


@njit(**_JIT)
def _cube_centroid(pts, c, half):
    cx, cy, cz = c[0], c[1], c[2]
    sx = 0.0
    sy = 0.0
    sz = 0.0
    n = 0
    for i in range(pts.shape[0]):
        x, y, z = pts[i, 0], pts[i, 1], pts[i, 2]
        if abs(x - cx) <= half and abs(y - cy) <= half and abs(z - cz) <= half:
            sx += x
            sy += y
            sz += z
            n += 1
    out = np.empty(3)
    if n:
        out[0] = sx / n
        out[1] = sy / n
        out[2] = sz / n
    return out, n


@njit(**_JIT)
def _cylinder(pts, free, neck, axis, length, r2max, split):
    """Centroids of the ``free`` points within the cylinder from ``neck`` along ``axis``: of the whole
    (``split`` False: s in [0, length]) or of its two halves (s in [0, length/2] and (length/2, length])."""
    half = 0.5 * length
    acc = np.zeros((2, 3))
    cnt = np.zeros(2, np.int64)
    for i in range(pts.shape[0]):
        if not free[i]:
            continue
        x, y, z = pts[i, 0], pts[i, 1], pts[i, 2]
        dx = x - neck[0]
        dy = y - neck[1]
        dz = z - neck[2]
        s = (dx * axis[0] + dy * axis[1]) + dz * axis[2]
        r2 = ((dx * dx + dz * dz) + dy * dy) - s * s
        if not (r2 <= r2max) or s > length:
            continue
        if split:
            if s >= 0 and s <= half:
                k = 0
            elif s > half:
                k = 1
            else:
                continue
        elif s >= 0:
            k = 0
        else:
            continue
        acc[k, 0] += x
        acc[k, 1] += y
        acc[k, 2] += z
        cnt[k] += 1
    for k in range(2):
        if cnt[k]:
            acc[k, 0] /= cnt[k]
            acc[k, 1] /= cnt[k]
            acc[k, 2] /= cnt[k]
    return acc, cnt


@njit(**_JIT)
def _point_seg_d2(p, a, ab, l2):
    d2, _ = _seg_d2(p[0], p[1], p[2], a, ab, l2)
    return d2


@njit(**_JIT)
def _ball_sum(pts, pool, cx, cy, cz, r2):
    """The centroid (x, y, z) and count of the ``pool`` points within √r2 of (cx, cy, cz); zeros when none."""
    sx = 0.0
    sy = 0.0
    sz = 0.0
    n = 0
    for i in range(pts.shape[0]):
        if pool is not None and not pool[i]:
            continue
        x, y, z = pts[i, 0], pts[i, 1], pts[i, 2]
        dx = x - cx
        dy = y - cy
        dz = z - cz
        if (dx * dx + dz * dz) + dy * dy <= r2:
            sx += x
            sy += y
            sz += z
            n += 1
    if n:
        return sx / n, sy / n, sz / n, n
    return 0.0, 0.0, 0.0, 0


@njit(**_JIT)
def _unit3(x, y, z, fx, fy, fz):
    """``geometry.unit`` of (x, y, z), the fallback (fx, fy, fz) when its length is under 1e-9."""
    n = np.sqrt((x * x + y * y) + z * z)  # what v.dot(v) adds for a (3,) vector
    if n >= 1e-9:
        return x / n, y / n, z / n
    return fx, fy, fz


@njit(**_JIT)
def _segment_dir(pts, pool, root, cx, cy, cz, capture_r, length, fx, fy, fz, refine_r, refine_iterations):
    """``limbs._segment``: the unit direction from ``root`` and the last sphere's count."""
    x, y, z, n = _ball_sum(pts, pool, cx, cy, cz, capture_r * capture_r)
    if n == 0:
        return fx, fy, fz, 0
    dx, dy, dz = _unit3(x - root[0], y - root[1], z - root[2], fx, fy, fz)
    h = 0.5 * length
    for _ in range(refine_iterations):
        x, y, z, n2 = _ball_sum(pts, pool, root[0] + dx * h, root[1] + dy * h, root[2] + dz * h,
                                refine_r * refine_r)
        if n2 == 0:
            break
        dx, dy, dz = _unit3(x - root[0], y - root[1], z - root[2], dx, dy, dz)
        n = n2
    return dx, dy, dz, n


@njit(**_JIT)
def _grow(pts, pool, cx, cy, cz, radius, max_radius):
    """``limbs._grow_centroid``."""
    r = radius
    while r <= max_radius:
        x, y, z, n = _ball_sum(pts, pool, cx, cy, cz, r * r)
        if n:
            return x, y, z, n
        r *= 1.5
    return cx, cy, cz, 0


@njit(**_JIT)
def _tracked_capture(b0, b1, b2, prev, length, sphere_margin):
    """The tracked capture sphere of a segment from (b0, b1, b2): its centre half a segment along last frame's
    direction ``prev``, its radius ``sphere_margin`` half segments, and ``prev`` as the fallback direction."""
    h = 0.5 * length
    return ((b0 + prev[0] * h, b1 + prev[1] * h, b2 + prev[2] * h), sphere_margin * 0.5 * length,
            (prev[0], prev[1], prev[2]))


@njit(**_JIT)
def _sphere_steps(pts, root, r_out, prev0, prev1, first, paper, L1, L2, R1, R2, offset, sphere_margin,
                  refine_fraction, refine_iterations, end_sphere, mid_recentre):
    """``limbs._sphere_steps``, its operations in its order."""
    r0, r1, r2 = root[0], root[1], root[2]
    if first:
        c = (r0 + r_out[0] * offset, r1 + r_out[1] * offset, r2 + r_out[2] * offset)
        rad1 = L1
        fb = (r_out[0], r_out[1], r_out[2])
    else:
        c, rad1, fb = _tracked_capture(r0, r1, r2, prev0, L1, sphere_margin)
    ux, uy, uz, n_mid = _segment_dir(pts, None, root, c[0], c[1], c[2], rad1, L1, fb[0], fb[1], fb[2],
                                     refine_fraction * L1, refine_iterations)
    m0, m1, m2 = r0 + ux * L1, r1 + uy * L1, r2 + uz * L1
    if end_sphere or mid_recentre > 0:
        r = R1 if end_sphere else mid_recentre * R1
        x, y, z, n_mid = _grow(pts, None, m0, m1, m2, r, 3 * r)
        ux, uy, uz = _unit3(x - r0, y - r1, z - r2, ux, uy, uz)
        m0, m1, m2 = r0 + ux * L1, r1 + uy * L1, r2 + uz * L1
    mid = np.array([m0, m1, m2])
    ab = np.array([m0 - r0, m1 - r1, m2 - r2])
    l2 = (ab[0] * ab[0] + ab[1] * ab[1]) + ab[2] * ab[2]
    rr = 1.8 * R1
    upper = _seg_mask(pts, None, root, ab, l2, rr * rr)
    pool = ~upper
    if first:
        k = (L1 - R2) if paper else 0.5 * L2
        c = (m0 + ux * k, m1 + uy * k, m2 + uz * k)
        rad2 = 0.5 * L2 * (1.0 if paper else sphere_margin)
        fb = (ux, uy, uz)
    else:
        c, rad2, fb = _tracked_capture(m0, m1, m2, prev1, L2, sphere_margin)
    vx, vy, vz, n_end = _segment_dir(pts, pool, mid, c[0], c[1], c[2], rad2, L2, fb[0], fb[1], fb[2],
                                     refine_fraction * L2, refine_iterations)
    e0, e1, e2 = m0 + vx * L2, m1 + vy * L2, m2 + vz * L2
    if end_sphere:
        x, y, z, n_end = _grow(pts, pool, e0, e1, e2, R2, 3 * R2)
        vx, vy, vz = _unit3(x - m0, y - m1, z - m2, vx, vy, vz)
        e0, e1, e2 = m0 + vx * L2, m1 + vy * L2, m2 + vz * L2
    return mid, np.array([e0, e1, e2]), np.array([vx, vy, vz]), n_mid, n_end, upper, pool


@njit(**_JIT)
def _tangent_extremes(xy, c0, cam, w):
    k_n = cam.shape[0]
    tmin = np.empty(k_n)
    tmax = np.empty(k_n)
    along_min = np.inf
    for k in range(k_n):
        cx, cy, w0, w1 = cam[k, 0], cam[k, 1], w[k, 0], w[k, 1]
        lo = np.inf
        hi = -np.inf
        for i in range(xy.shape[0]):
            vx = (xy[i, 0] - c0[0]) - cx
            vy = (xy[i, 1] - c0[1]) - cy
            along = w0 * vx + w1 * vy
            t = (w0 * vy - w1 * vx) / along
            if along < along_min:
                along_min = along
            if t < lo:
                lo = t
            if t > hi:
                hi = t
        tmin[k] = lo
        tmax[k] = hi
    return tmin, tmax, along_min


@njit(**_JIT)
def _neck_coords(pts, neck, axis):
    n = pts.shape[0]
    d = np.empty((n, 3))
    dd = np.empty(n)
    s = np.empty(n)
    r2 = np.empty(n)
    for i in range(n):
        dx = pts[i, 0] - neck[0]
        dy = pts[i, 1] - neck[1]
        dz = pts[i, 2] - neck[2]
        d[i, 0] = dx
        d[i, 1] = dy
        d[i, 2] = dz
        q = (dx * dx + dz * dz) + dy * dy
        t = (dx * axis[0] + dy * axis[1]) + dz * axis[2]
        dd[i] = q
        s[i] = t
        r2[i] = q - t * t
    return d, dd, s, r2


@njit(**_JIT)
def _elliptic_slab(d, s, lat, fwd, half_width, half_depth, s_lo, s_hi):
    n = d.shape[0]
    out = np.empty(n, np.bool_)
    for i in range(n):
        u = ((d[i, 0] * lat[0] + d[i, 1] * lat[1]) + d[i, 2] * lat[2]) / half_width
        v = ((d[i, 0] * fwd[0] + d[i, 1] * fwd[1]) + d[i, 2] * fwd[2]) / half_depth
        out[i] = (u * u + v * v <= 1.0) and s[i] >= s_lo and s[i] <= s_hi
    return out


def _f3(v: np.ndarray) -> np.ndarray:
    """A (3,) float64 C-contiguous copy-or-view (what the kernels index)."""
    return np.ascontiguousarray(v, dtype=np.float64)


class CompiledKernels(Kernels):
    """:class:`~bodypad.pipeline.fit.limbs.Kernels` with each per-voxel loop one compiled call (same bits)."""

    name = "compiled"

    @staticmethod
    def ball_centroid(pts, pool, centre, radius):
        c = _f3(centre)
        x, y, z, n = _ball_sum(pts, pool, c[0], c[1], c[2], radius * radius)
        return (np.array([x, y, z]), n) if n else (None, 0)

    @staticmethod
    def sphere_steps(pts, root, r_out, prev_dirs, *, paper, L1, L2, R1, R2, offset, sphere_margin, refine_fraction,
                     refine_iterations, end_sphere, mid_recentre):
        first = paper or prev_dirs is None
        p0, p1 = (r_out, r_out) if prev_dirs is None else (prev_dirs[0], prev_dirs[1])
        return _sphere_steps(pts, _f3(root), _f3(r_out), _f3(p0), _f3(p1), first, paper, float(L1), float(L2),
                             float(R1), float(R2), float(offset), float(sphere_margin), float(refine_fraction),
                             int(refine_iterations), bool(end_sphere), float(mid_recentre))

    @staticmethod
    def seg_mask(pts, a, b, radius, pool=None):
        a = _f3(a)
        ab = _f3(b - a)
        return _seg_mask(pts, pool, a, ab, float(ab @ ab), radius * radius)

    @staticmethod
    def assign_to_limbs(pts, chains, *, root_d2=None):
        ch = [np.asarray(c, np.float64) for c in chains]
        if not ch or not all(np.isfinite(c).all() for c in ch) or not len(pts):
            return Kernels.assign_to_limbs(pts, chains, root_d2=root_d2)
        starts = np.empty((2 * len(ch), 3))
        abs_ = np.empty((2 * len(ch), 3))
        l2s = np.empty(2 * len(ch))
        for k, c in enumerate(ch):
            for j in (0, 1):
                ab = c[j + 1] - c[j]
                starts[2 * k + j], abs_[2 * k + j], l2s[2 * k + j] = c[j], ab, float(ab @ ab)
        idx, best, rd2 = _assign(pts, starts, abs_, l2s)
        if root_d2 is not None:
            root_d2.extend(rd2)
        return idx, best

    @staticmethod
    def cube_centroid(pts, centre, half):
        c, n = _cube_centroid(pts, _f3(centre), float(half))
        return (c, n) if n else (None, 0)

    @staticmethod
    def cylinder_centroid(pts, free, neck, axis, length, radius, d=None, dd=None):
        acc, cnt = _cylinder(pts, free, _f3(neck), _f3(axis), float(length), radius * radius, False)
        return (acc[0], int(cnt[0])) if cnt[0] else (None, 0)

    @staticmethod
    def cylinder_halves(pts, free, neck, axis, length, radius, d=None, dd=None):
        acc, cnt = _cylinder(pts, free, _f3(neck), _f3(axis), float(length), radius * radius, True)
        return (acc[0] if cnt[0] else None), (acc[1] if cnt[1] else None)

    @staticmethod
    def neck_coords(pts, neck, axis):
        return _neck_coords(pts, _f3(neck), _f3(axis))

    @staticmethod
    def elliptic_slab(d, s, lateral, fwd, half_width, half_depth, s_lo, s_hi):
        return _elliptic_slab(d, s, _f3(lateral), _f3(fwd), float(half_width), float(half_depth), float(s_lo),
                              float(s_hi))

    @staticmethod
    def tangent_extremes(xy, c0, cam, w):
        if len(xy) == 0 or not (np.isfinite(xy).all() and np.isfinite(cam).all()):
            return Kernels.tangent_extremes(xy, c0, cam, w)  # numpy's NaN rules for min / max
        tmin, tmax, along_min = _tangent_extremes(np.ascontiguousarray(xy), c0, np.ascontiguousarray(cam),
                                                  np.ascontiguousarray(w))
        return tmin, tmax, float(along_min)

    @staticmethod
    def point_seg_dist2(p, a, b):
        a = _f3(a)
        ab = _f3(b - a)
        return float(_point_seg_d2(_f3(p), a, ab, float(ab @ ab)))

    @staticmethod
    def extremity(pts, pool, origin, direction, *, radius, max_reach, min_voxels=3):
        v, ok = _extremity(pts, pool, _f3(origin), _f3(direction), radius * radius, float(max_reach),
                           int(min_voxels))
        return float(v) if ok else None

    @staticmethod
    def outer_edge_shift(pts, joint, outward, radius, *, pad, reach=2.0, percentile=95.0, limits=(-0.02, 0.05)):
        r = reach * radius
        u = _edge_values(pts, _f3(joint), _f3(outward), r * r)
        if len(u) < 5:
            return 0.0
        return min(max(float(_percentile(u, percentile)) + pad - radius, limits[0]), limits[1])

    @staticmethod
    def slab_offset(pts, joint, bone, radius, *, along=(-1.5, 0.0), reach=2.5, min_voxels=5):
        bone = _f3(bone)
        c, ok = _slab_mean(pts, _f3(joint), bone, along[0] * radius, along[1] * radius, (reach * radius) ** 2,
                           int(min_voxels))
        if not ok:
            return np.zeros(3)
        return c - bone * float(c @ bone)

    @staticmethod
    def cross_section_radius(pts, joint, bone, outward, prior, *, pad, along=(-1.5, 0.0), percentile=95.0,
                             min_voxels=8):
        w, ok = _section_width(pts, _f3(joint), _f3(bone), _f3(outward), along[0] * prior, along[1] * prior,
                               (2.5 * prior) ** 2, float(percentile), int(min_voxels))
        return float(0.5 * w + pad) if ok else None


_warm = False


def warm_up() -> None:
    """Compile (or load from numba's cache) every kernel for the types the tracker passes, on tiny inputs."""
    global _warm
    if _warm:
        return
    k = CompiledKernels
    pts = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1], [0.05, 0.05, 0.05]])
    pool = np.ones(len(pts), bool)
    o, x = np.zeros(3), np.array([1.0, 0.0, 0.0])
    for p in (None, pool):
        k.ball_centroid(pts, p, o, 0.2)
        k.seg_mask(pts, o, x, 0.05, p)
        k.extremity(pts, p, o, x, radius=0.1, max_reach=0.3)
    k.assign_to_limbs(pts, [np.stack([o, x, 2 * x])], root_d2=[])
    for first in (True, False):
        k.sphere_steps(pts, o, x, None if first else (x, x), paper=False, L1=0.3, L2=0.25, R1=0.05, R2=0.04,
                       offset=0.1, sphere_margin=1.3, refine_fraction=0.35, refine_iterations=2, end_sphere=False,
                       mid_recentre=1.5)
    k.cube_centroid(pts, o, 0.1)
    k.cylinder_centroid(pts, pool, o, x, 0.2, 0.1)
    k.cylinder_halves(pts, pool, o, x, 0.2, 0.1)
    k.point_seg_dist2(o, x, 2 * x)
    _, _, s, _ = k.neck_coords(pts, o, x)
    k.elliptic_slab(pts, s, x, np.array([0.0, 1.0, 0.0]), 0.1, 0.1, 0.0, 0.3)
    k.tangent_extremes(pts[:, :2], np.zeros(2), np.array([[3.0, 0.0], [0.0, 3.0]]), np.array([[-1.0, 0.0], [0.0, -1.0]]))
    k.outer_edge_shift(pts, o, x, 0.05, pad=0.01)
    k.slab_offset(pts, o, x, 0.05)
    k.cross_section_radius(pts, o, x, np.array([0.0, 1.0, 0.0]), 0.05, pad=0.01)
    _warm = True
