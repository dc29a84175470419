"""Small pure vector helpers for the fitter: spheres, cylinders, centroids, line fits, k-means.

Every function takes voxel centres as an (M, 3) float array (metres, world,
z up) and returns boolean masks or points; no Python loops over voxels.

Speed (the fitter runs these ~100 times a frame): numpy is slow on rows of
three — ``pts - c`` and ``np.einsum("ij,ij->i", d, d)`` loop per row — and
on boolean row selection, so the helpers work column by column
(:func:`offsets`, :func:`sq_norms`, :func:`take_rows`). They compute the very
same floating-point operations in the same order, so every result is bit
for bit the one of the plain expressions (tests/fit/test_geometry.py).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "offsets", "dot_rows", "sq_norms", "sq_dist", "xy_dist", "in_cube", "take_rows", "row_sum", "median", "percentile", "cross3", "Nearby", "unit", "in_sphere", "in_cylinder", "centroid", "axis_coords",
    "line_fit_2d", "kmeans2", "project_onto_plane", "perpendicular_in_plane", "angle_deg",
]

UP = np.array([0.0, 0.0, 1.0])


def offsets(pts: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """(M, 3) C-ordered ``pts - origin``: the same values, filled a column at a time."""
    d = np.empty((len(pts), 3))
    for k in range(3):
        np.subtract(pts[:, k], origin[k], out=d[:, k])
    return d


def dot_rows(d: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(M,) ``d[i] · v`` of (M, 3) ``d`` and (3,) ``v``, as ``(x·v₀ + y·v₁) + z·v₂`` a column at a time.

    The fitter's row dot products are defined this way rather than as ``d @ v``: BLAS's mat-vec product
    adds a row's three products in an order (and with fused multiply-adds) of its own that changes with
    the number of rows and the build, which the compiled kernels (``fit.compiled``) could not reproduce;
    this order they do, bit for bit.
    """
    v0, v1, v2 = float(v[0]), float(v[1]), float(v[2])
    out = d[:, 0] * v0
    y = d[:, 1] * v1
    out += y
    np.multiply(d[:, 2], v2, out=y)
    out += y
    return out


def _sq3(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """x² + z² + y² in that order, in place in ``x`` (which it returns) — the order in which
    ``np.einsum("ij,ij->i", d, d)`` adds a row of three, so the sums are bit-identical."""
    x *= x
    z *= z
    x += z
    y *= y
    x += y
    return x


def sq_norms(d: np.ndarray) -> np.ndarray:
    """(M,) squared length of each row of (M, 3) ``d``; bit-identical to ``np.einsum("ij,ij->i", d, d)``."""
    x, y, z = d[:, 0], d[:, 1], d[:, 2]
    out = x * x
    out += z * z
    out += y * y
    return out


def sq_dist(pts: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """(M,) squared distance of each point to ``centre`` (3,): ``sq_norms(pts - centre)``."""
    return _sq3(pts[:, 0] - centre[0], pts[:, 1] - centre[1], pts[:, 2] - centre[2])


def xy_dist(pts: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """(M,) horizontal distance of each point to ``centre``: ``np.linalg.norm(pts[:, :2] - centre[:2], axis=1)``."""
    x = pts[:, 0] - centre[0]
    y = pts[:, 1] - centre[1]
    x *= x
    y *= y
    x += y
    return np.sqrt(x, out=x)


def in_cube(pts: np.ndarray, centre: np.ndarray, half: float) -> np.ndarray:
    """(M,) bool: ``np.all(np.abs(pts - centre) <= half, axis=1)``, a column at a time."""
    m = np.abs(pts[:, 0] - centre[0]) <= half
    for k in (1, 2):
        m &= np.abs(pts[:, k] - centre[k]) <= half
    return m


def take_rows(pts: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """``pts[mask]`` for a boolean row mask (the same rows, in order; ``take`` of the indices is faster)."""
    return pts.take(mask.nonzero()[0], axis=0)  # np.flatnonzero of a 1-D mask, without its wrapper


def row_sum(a: np.ndarray) -> np.ndarray:
    """``np.add.reduce(a, axis=0)`` of a C-ordered (N, k) array, bit for bit: einsum adds each column in
    row order as that reduction does, without its per-row loop (3-4 times faster on a few hundred rows)."""
    return np.einsum("ij->j", a)


def median(x: np.ndarray) -> np.floating:
    """``np.median`` of a 1-D float array: the middle order statistic, or the mean of the two — the same value,
    without the generic machinery (a third of the time on a few thousand values)."""
    n = len(x)
    if n == 0 or np.isnan(x).any():
        return np.median(x)
    h = n // 2
    if n % 2:
        return np.partition(x, h)[h]
    part = np.partition(x, (h - 1, h))
    return (part[h - 1] + part[h]) / 2


def percentile(x: np.ndarray, q: float) -> float:
    """``np.percentile(x, q)`` of a 1-D float array with the default (linear) method, as a float, bit for bit:
    the two order statistics around ``(n - 1) · q / 100`` by ``np.partition`` and numpy's own interpolation
    (``a + (b - a)·γ``, or ``b - (b - a)·(1 - γ)`` from γ = 0.5 on), without the generic machinery (about a
    tenth of the time on the fitter's few hundred values). NaNs or an empty array go to ``np.percentile``.
    """
    n = len(x)
    if n == 0 or np.isnan(x).any():
        return float(np.percentile(x, q))
    v = (n - 1) * (q / 100)
    if v >= n - 1:
        return float(np.partition(x, n - 1)[n - 1])
    lo = math.floor(v) if v > 0 else 0
    gamma = v - lo
    part = np.partition(x, (lo, lo + 1))
    a, b = float(part[lo]), float(part[lo + 1])
    diff = b - a
    return b - diff * (1 - gamma) if gamma >= 0.5 else a + diff * gamma


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of two (3,) vectors — the same products and differences — without its general-case overhead."""
    a0, a1, a2 = map(float, a)
    b0, b1, b2 = map(float, b)
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


class Nearby:
    """The points within ``radius`` of ``centre``: ``idx`` (K,) their indices, ascending, and ``pts`` (K, 3).

    For a run of small queries about one place (the head's sphere steps, its column, the neck's
    sphere): a query whose region lies inside the ball (:meth:`holds`) selects from these exactly the
    points, in the same order, that it selects from all — the same counts and centroids, bit for
    bit — at a fraction of the cost.
    """

    def __init__(self, pts: np.ndarray, centre: np.ndarray, radius: float) -> None:
        self.centre = np.array(centre, dtype=np.float64)
        self.radius = float(radius)
        self.idx = np.flatnonzero(in_sphere(pts, self.centre, self.radius))
        self.pts = pts.take(self.idx, axis=0)

    def holds(self, centre: np.ndarray, radius: float) -> bool:
        """Every point within ``radius`` of ``centre`` is among these (a micrometre's margin for rounding)."""
        return float(np.linalg.norm(np.asarray(centre) - self.centre)) + radius <= self.radius - 1e-6


def unit(v: np.ndarray, fallback: np.ndarray | None = None) -> np.ndarray:
    """``v / |v|`` for a (3,) vector; ``fallback`` (default +z) when |v| is ~0."""
    if isinstance(v, np.ndarray) and v.dtype == np.float64 and v.ndim == 1 and v.flags.c_contiguous:
        n = math.sqrt(v.dot(v))  # what np.linalg.norm computes for such a vector
        if n >= 1e-9:
            return v / n
    n = float(np.linalg.norm(v))
    if n < 1e-9:
        return (UP if fallback is None else fallback).astype(np.float64).copy()
    return np.asarray(v, dtype=np.float64) / n


def angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Angle between two (3,) vectors, degrees."""
    c = float(np.dot(unit(a), unit(b)))
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def in_sphere(pts: np.ndarray, centre: np.ndarray, radius: float) -> np.ndarray:
    """(M,) bool: points within ``radius`` metres of ``centre`` (3,)."""
    return sq_dist(pts, centre) <= radius * radius


def axis_coords(pts: np.ndarray, origin: np.ndarray, axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Coordinates along a unit ``axis`` from ``origin``: (M,) along, (M,) squared distance from the axis."""
    d = offsets(pts, origin)
    s = dot_rows(d, axis)
    r2 = sq_norms(d)
    r2 -= s * s
    return s, r2


def in_cylinder(pts: np.ndarray, a: np.ndarray, b: np.ndarray, radius: float) -> np.ndarray:
    """(M,) bool: points inside the finite cylinder with axis a→b (3,) and ``radius``."""
    ab = b - a
    length = float(np.linalg.norm(ab))
    if length < 1e-9:
        return in_sphere(pts, a, radius)
    s, r2 = axis_coords(pts, a, ab / length)
    return (s >= 0) & (s <= length) & (r2 <= radius * radius)


def centroid(pts: np.ndarray, mask: np.ndarray | None = None) -> tuple[np.ndarray | None, int]:
    """Mean of the (masked) points (3,) and how many there were; (None, 0) when none."""
    sel = pts if mask is None else take_rows(pts, mask)
    n = len(sel)
    if n == 0:
        return None, 0
    return row_sum(sel) / n, n  # what sel.mean(axis=0) computes, bit for bit


def line_fit_2d(xy: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Least-squares (total) line through (N, 2) points.

    Returns its unit direction (2,), and the standard deviations along and
    across it (metres). The direction's sign is arbitrary.
    """
    n = len(xy)
    mean = row_sum(xy) / n if n else xy.mean(axis=0)
    c = np.empty((n, 2))  # xy - mean, a column at a time
    for k in range(2):
        np.subtract(xy[:, k], mean[k], out=c[:, k])
    cov = c.T @ c / max(n, 1)
    w, v = np.linalg.eigh(cov)
    return v[:, 1], float(np.sqrt(max(w[1], 0.0))), float(np.sqrt(max(w[0], 0.0)))


def kmeans2(pts: np.ndarray, seeds: np.ndarray, *, iterations: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """k-means with k = 2 from the given (2, 3) seeds.

    Returns the (2, 3) centres and the (N,) int labels (0 or 1). A cluster
    that empties keeps its seed.
    """
    centres = np.asarray(seeds, dtype=np.float64).copy()
    lab = np.zeros(len(pts), dtype=np.int64)
    for _ in range(iterations):
        d0 = sq_dist(pts, centres[0])
        d1 = sq_dist(pts, centres[1])
        new = (d1 < d0).astype(np.int64)
        for k in (0, 1):
            m = new == k
            if m.any():
                centres[k] = centroid(pts, m)[0]
        if np.array_equal(new, lab):
            lab = new
            break
        lab = new
    return centres, lab


def project_onto_plane(v: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Component of (3,) or (N, 3) ``v`` perpendicular to the unit ``normal``."""
    v = np.asarray(v, dtype=np.float64)
    return v - np.multiply.outer(v @ normal, normal) if v.ndim > 1 else v - (v @ normal) * normal


def perpendicular_in_plane(lateral: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """A unit vector along ``lateral`` made perpendicular to the unit ``axis``."""
    return unit(project_onto_plane(lateral, axis), fallback=np.array([1.0, 0.0, 0.0]))
