"""Shoulders, hips and the limb chains: elbows and hands, knees and feet (METHOD §5.4).

Pure functions on ``pts`` (M, 3) float64 voxel centres (metres, world, z up)
and boolean masks of the voxels each step may use.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bodypad.pipeline.fit.geometry import (axis_coords, centroid, dot_rows, in_cube, in_sphere, kmeans2, offsets, project_onto_plane,
                                            sq_dist, sq_norms, take_rows, unit)
from bodypad.pipeline.fit.geometry import percentile as percentile_  # two functions have an argument "percentile"

__all__ = ["Kernels", "NUMPY", "segment_dist2", "assign_to_limbs", "init_shoulder", "kmeans_roots", "validate_roots", "outer_edge_shift",
           "cross_section_radius", "slab_offset", "LimbFit", "fit_limb", "two_bone", "extremity", "takes_retry"]


def segment_dist2(pts: np.ndarray, a: np.ndarray, b: np.ndarray, *, from_a: list | None = None) -> np.ndarray:
    """(M,) squared distance of each point to the segment a→b (3,).

    ``from_a``: a list that gets the (M,) squared distances to ``a`` appended (``sq_dist(pts, a)``, bit for bit).
    """
    ab = b - a
    l2 = float(ab @ ab)
    d = offsets(pts, a)
    out = sq_norms(d)
    if from_a is not None:
        from_a.append(out.copy())
    if l2 < 1e-12:
        return out
    s = dot_rows(d, ab)
    t = s / l2
    np.maximum(t, 0.0, out=t)  # np.clip(t, 0, 1), without its wrapper
    np.minimum(t, 1.0, out=t)
    # dd − 2·t·s + t²·l2, the operations (and roundings) in the order of that expression
    s *= 2 * t
    out -= s
    t *= t
    t *= l2
    out += t
    return out


def assign_to_limbs(pts: np.ndarray, chains: list[np.ndarray], *,
                    root_d2: list | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Nearest limb of each point, by distance to each chain's two segments.

    ``chains``: list of (3, 3) arrays (root, middle, end). Returns (M,) int
    index into ``chains`` and (M,) the squared distance to it. ``root_d2``: a list that gets, per chain, the
    (M,) squared distances to its root appended (``sq_dist(pts, root)``, bit for bit, computed on the way).
    """
    d = np.empty((len(chains), len(pts)))
    for k, c in enumerate(chains):
        np.minimum(segment_dist2(pts, c[0], c[1], from_a=root_d2), segment_dist2(pts, c[1], c[2]), out=d[k])
    if len(chains) == 0 or np.isnan(d).any():
        idx = np.argmin(d, axis=0)
        return idx, d[idx, np.arange(len(pts))]
    # np.argmin over axis 0 (the first of equal minima), a row at a time: a strided argmin is slow
    idx = np.zeros(len(pts), np.intp)
    best = d[0].copy()
    for k in range(1, len(chains)):
        closer = d[k] < best
        idx[closer] = k
        np.minimum(best, d[k], out=best)
    return idx, best


def init_shoulder(pts: np.ndarray, torso: np.ndarray, free: np.ndarray, estimate: np.ndarray,
                  radius: float) -> np.ndarray:
    """Shoulder initialisation (METHOD §5.4): midpoint of the torso-marked and unmarked centroids in a sphere."""
    s = in_sphere(pts, estimate, radius)
    ct, nt = centroid(pts, s & torso)
    cu, nu = centroid(pts, s & free)
    if ct is None or cu is None:
        return estimate
    return 0.5 * (ct + cu)


def kmeans_roots(pts: np.ndarray, arm_voxels: np.ndarray, neck: np.ndarray, axis_down: np.ndarray,
                 prev: np.ndarray, *, distance: float, drop: float, min_voxels: int) -> np.ndarray | None:
    """Shoulder tracking by k-means (k = 2) in the outer cylinder (METHOD §5.4).

    ``arm_voxels`` (M,) bool: the unmarked voxels inside the outer cylinder.
    The two neck→cluster vectors are projected onto the neck plane and the
    shoulders placed ``distance`` out along them (``drop`` down the spine).
    Identity is by distance to ``prev`` (2, 3) (left, right). Returns (2, 3)
    or None when a cluster has fewer than ``min_voxels``.
    """
    sel = pts[arm_voxels]
    if len(sel) < 2 * min_voxels:
        return None
    centres, lab = kmeans2(sel, prev)
    counts = np.bincount(lab, minlength=2)
    if counts.min() < min_voxels:
        return None
    out = np.empty((2, 3))
    for k in range(2):
        v = project_onto_plane(centres[k] - neck, axis_down)
        out[k] = neck + unit(v) * distance + axis_down * drop
    d_same = np.linalg.norm(out - prev, axis=1).sum()
    d_swap = np.linalg.norm(out[::-1] - prev, axis=1).sum()
    return out if d_same <= d_swap else out[::-1].copy()


def validate_roots(new: np.ndarray, prev: np.ndarray, neck_disp: np.ndarray, *, max_jump: float,
                   min_separation: float, mode: str = "hold") -> tuple[np.ndarray, np.ndarray]:
    """Jump threshold and minimum separation of a root pair (METHOD §5.4).

    ``new``, ``prev`` (2, 3). A root that moved more than ``max_jump`` takes
    its previous position moved by the neck's displacement (``mode="hold"``,
    the paper's rule), or moves from there at most ``max_jump`` towards its
    new position (``"clamp"``: a held root catches up with a body that really
    turned, instead of staying behind for good); two roots closer than
    ``min_separation`` are pushed apart about their midpoint. Returns the
    roots and (2,) bool which were overridden.
    """
    out = new.copy()
    over = np.linalg.norm(new - prev, axis=1) > max_jump
    if mode == "clamp":
        held = prev + neck_disp
        step = new - held
        n = np.linalg.norm(step, axis=1, keepdims=True)
        out[over] = (held + step * np.minimum(1.0, max_jump / np.maximum(n, 1e-12)))[over]
    elif mode == "hold":
        out[over] = prev[over] + neck_disp
    else:
        raise ValueError(f"validate_roots: mode must be 'hold' or 'clamp', got {mode!r}")
    d = out[0] - out[1]
    sep = float(np.linalg.norm(d))
    if sep < min_separation:
        mid = 0.5 * (out[0] + out[1])
        half = 0.5 * min_separation * unit(d)
        out[0], out[1] = mid + half, mid - half
    return out, over


@dataclass
class LimbFit:
    """Result of one limb chain: middle joint and end (3,), voxel support counts, and the segment masks."""

    mid: np.ndarray
    end: np.ndarray
    n_mid: int
    n_end: int
    upper_mask: np.ndarray
    lower_mask: np.ndarray

    @property
    def support(self) -> int:
        """Voxels within the chain's two cylinders."""
        return np.count_nonzero(self.upper_mask) + np.count_nonzero(self.lower_mask)


def _ball(pts: np.ndarray, pool: np.ndarray | None, centre: np.ndarray, radius: float) -> np.ndarray:
    """(N,) bool: the ``pool`` voxels (None: all) within ``radius`` of ``centre``."""
    m = in_sphere(pts, centre, radius)
    return m if pool is None else m & pool


class Kernels:
    """The fitter's per-voxel loops (the limb step's and the torso steps'), as numpy: the definition.

    :func:`fit_limb`, the torso steps and the tracker call these, never the numpy expressions directly, so that
    :class:`bodypad.pipeline.fit.compiled.CompiledKernels` (the same loops compiled, the same bits) can stand
    in for them (``fit.kernels``). ``pts`` (N, 3) float64 voxel centres; ``pool`` (N,) bool or None (all).
    """

    name = "numpy"

    @staticmethod
    def ball_centroid(pts: np.ndarray, pool: np.ndarray | None, centre: np.ndarray,
                      radius: float) -> tuple[np.ndarray | None, int]:
        """Centroid and count of the ``pool`` voxels within ``radius`` of ``centre``; (None, 0) when none."""
        return centroid(pts, _ball(pts, pool, centre, radius))

    @staticmethod
    def sphere_steps(pts: np.ndarray, root: np.ndarray, r_out: np.ndarray,
                     prev_dirs: tuple[np.ndarray, np.ndarray] | None, *, paper: bool, L1: float, L2: float,
                     R1: float, R2: float, offset: float, sphere_margin: float, refine_fraction: float,
                     refine_iterations: int, end_sphere: bool, mid_recentre: float) -> tuple:
        """:func:`fit_limb`'s sphere steps (``_sphere_steps``): ``(mid, end, d_lo, n_mid, n_end, upper, pool)``."""
        return _sphere_steps(pts, root, r_out, prev_dirs, paper=paper, L1=L1, L2=L2, R1=R1, R2=R2, offset=offset,
                             sphere_margin=sphere_margin, refine_fraction=refine_fraction,
                             refine_iterations=refine_iterations, end_sphere=end_sphere, mid_recentre=mid_recentre,
                             kern=NUMPY)

    @staticmethod
    def seg_mask(pts: np.ndarray, a: np.ndarray, b: np.ndarray, radius: float,
                 pool: np.ndarray | None = None) -> np.ndarray:
        """(N,) bool: the ``pool`` voxels within ``radius`` of the segment a→b."""
        m = segment_dist2(pts, a, b) <= radius * radius
        return m if pool is None else pool & m

    @staticmethod
    def assign_to_limbs(pts: np.ndarray, chains: list[np.ndarray], *,
                        root_d2: list | None = None) -> tuple[np.ndarray, np.ndarray]:
        """:func:`assign_to_limbs`."""
        return assign_to_limbs(pts, chains, root_d2=root_d2)

    @staticmethod
    def extremity(pts: np.ndarray, pool: np.ndarray | None, origin: np.ndarray, direction: np.ndarray, *,
                  radius: float, max_reach: float, min_voxels: int = 3) -> float | None:
        """:func:`extremity` of the ``pool`` voxels."""
        return extremity(pts if pool is None else take_rows(pts, pool), origin, direction, radius=radius,
                         max_reach=max_reach, min_voxels=min_voxels)

    @staticmethod
    def outer_edge_shift(pts: np.ndarray, joint: np.ndarray, outward: np.ndarray, radius: float, *, pad: float,
                         reach: float = 2.0, percentile: float = 95.0,
                         limits: tuple[float, float] = (-0.02, 0.05)) -> float:
        """:func:`outer_edge_shift`."""
        return outer_edge_shift(pts, joint, outward, radius, pad=pad, reach=reach, percentile=percentile,
                                limits=limits)

    @staticmethod
    def slab_offset(pts: np.ndarray, joint: np.ndarray, bone: np.ndarray, radius: float, *,
                    along: tuple[float, float] = (-1.5, 0.0), reach: float = 2.5, min_voxels: int = 5) -> np.ndarray:
        """:func:`slab_offset`."""
        return slab_offset(pts, joint, bone, radius, along=along, reach=reach, min_voxels=min_voxels)

    @staticmethod
    def cross_section_radius(pts: np.ndarray, joint: np.ndarray, bone: np.ndarray, outward: np.ndarray,
                             prior: float, *, pad: float, along: tuple[float, float] = (-1.5, 0.0),
                             percentile: float = 95.0, min_voxels: int = 8) -> float | None:
        """:func:`cross_section_radius`."""
        return cross_section_radius(pts, joint, bone, outward, prior, pad=pad, along=along, percentile=percentile,
                                    min_voxels=min_voxels)

    # --- the torso's (METHOD §5.1, §5.3): whole-hull passes, a few a frame

    @staticmethod
    def cube_centroid(pts: np.ndarray, centre: np.ndarray, half: float) -> tuple[np.ndarray | None, int]:
        """Centroid and count of the voxels in the cube of half side ``half`` at ``centre``."""
        return centroid(pts, in_cube(pts, centre, half))

    @staticmethod
    def cylinder_centroid(pts: np.ndarray, free: np.ndarray, neck: np.ndarray, axis: np.ndarray, length: float,
                          radius: float, d: np.ndarray | None = None,
                          dd: np.ndarray | None = None) -> tuple[np.ndarray | None, int]:
        """Centroid and count of the ``free`` voxels in the cylinder from ``neck`` along unit ``axis``
        (0 ≤ s ≤ ``length``, within ``radius`` of it). ``d``, ``dd``: ``pts − neck`` and its squared norms,
        when already computed (the same values)."""
        s, r2 = _along(pts, neck, axis, d, dd)
        return centroid(pts, free & (s >= 0) & (s <= length) & (r2 <= radius * radius))

    @staticmethod
    def cylinder_halves(pts: np.ndarray, free: np.ndarray, neck: np.ndarray, axis: np.ndarray, length: float,
                        radius: float, d: np.ndarray | None = None,
                        dd: np.ndarray | None = None) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The centroids of that cylinder's upper half (0 ≤ s ≤ length/2) and lower half (length/2 < s ≤
        length), None where a half holds no voxel."""
        s, r2 = _along(pts, neck, axis, d, dd)
        inside = free & (r2 <= radius * radius)
        up, _ = centroid(pts, inside & (s >= 0) & (s <= 0.5 * length))
        lo, _ = centroid(pts, inside & (s > 0.5 * length) & (s <= length))
        return up, lo

    @staticmethod
    def neck_coords(pts: np.ndarray, neck: np.ndarray,
                    axis: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``torso.neck_coords``'s arrays: ``d = pts − neck`` (M, 3), ``dd = |d|²``, ``s = d · axis`` and
        ``r2 = dd − s²`` (M,)."""
        d = offsets(pts, neck)
        dd = sq_norms(d)
        return (d, dd) + _along(pts, neck, axis, d, dd)

    @staticmethod
    def elliptic_slab(d: np.ndarray, s: np.ndarray, lateral: np.ndarray, fwd: np.ndarray, half_width: float,
                      half_depth: float, s_lo: float, s_hi: float) -> np.ndarray:
        """(M,) bool: offsets ``d`` (M, 3) inside the ellipse of half axes ``half_width`` along unit ``lateral``
        and ``half_depth`` along unit ``fwd``, with ``s_lo`` ≤ ``s`` ≤ ``s_hi`` (``torso.torso_mask``)."""
        u = dot_rows(d, lateral)
        v = dot_rows(d, fwd)
        inside = (u / half_width) ** 2 + (v / half_depth) ** 2 <= 1.0
        return inside & (s >= s_lo) & (s <= s_hi)

    @staticmethod
    def tangent_extremes(xy: np.ndarray, c0: np.ndarray, cam: np.ndarray,
                         w: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """``torso.tangent_direction``'s per-point step: the points ``xy`` (N, 2) about ``c0`` (2,) seen from
        each camera ``cam`` (K, 2) looking along unit ``w`` (K, 2) — per camera the least and greatest
        tangent of a point's angle off that direction (K,), (K,), and the least distance along it."""
        vx = (xy[:, 0] - c0[0])[None, :] - cam[:, :1]          # (K, N) offsets of the points from each camera
        vy = (xy[:, 1] - c0[1])[None, :] - cam[:, 1:]
        along = w[:, :1] * vx + w[:, 1:] * vy
        tan = (w[:, :1] * vy - w[:, 1:] * vx) / along
        return tan.min(axis=1), tan.max(axis=1), float(along.min())

    @staticmethod
    def point_seg_dist2(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
        """Squared distance of one point (3,) to the segment a→b: :func:`segment_dist2` of that row."""
        return float(segment_dist2(p[None, :], a, b)[0])


NUMPY = Kernels()


def _along(pts: np.ndarray, neck: np.ndarray, axis: np.ndarray, d: np.ndarray | None,
           dd: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """``s = d · axis`` and ``r2 = dd − s²`` of the points' offsets ``d`` from ``neck`` (and their squared norms
    ``dd``), computed here when not given."""
    if d is None or dd is None:
        d = offsets(pts, neck)
        dd = sq_norms(d)
    s = dot_rows(d, axis)
    return s, dd - s * s


def _grow_centroid(pts: np.ndarray, mask: np.ndarray | None, centre: np.ndarray, radius: float,
                   max_radius: float, kern: Kernels = NUMPY) -> tuple[np.ndarray, int]:
    """Centroid of ``mask`` voxels in a sphere at ``centre``, growing the radius until some are found."""
    r = radius
    while r <= max_radius:
        c, n = kern.ball_centroid(pts, mask, centre, r)
        if c is not None:
            return c, n
        r *= 1.5
    return centre, 0


def _segment(pts: np.ndarray, pool: np.ndarray | None, root: np.ndarray, capture_c: np.ndarray,
             capture_r: float, length: float, fallback: np.ndarray, *, refine_r: float,
             refine_iterations: int, kern: Kernels = NUMPY) -> tuple[np.ndarray, int]:
    """Direction of one segment from ``root``: a capture sphere's centroid, then spheres at mid-segment.

    ``pool``: the voxels it may use (None: all).
    Returns the unit direction (3,) and the voxel count of the last sphere.
    """
    c, n = kern.ball_centroid(pts, pool, capture_c, capture_r)
    if c is None:
        return fallback, 0
    d = unit(c - root, fallback=fallback)
    for _ in range(refine_iterations):
        c2, n2 = kern.ball_centroid(pts, pool, root + d * (0.5 * length), refine_r)
        if c2 is None:
            break
        d, n = unit(c2 - root, fallback=d), n2
    return d, n


def fit_limb(pts: np.ndarray, root: np.ndarray, out_dir: np.ndarray, *,
             L1: float, L2: float, R1: float, R2: float, offset: float,
             prev_dirs: tuple[np.ndarray, np.ndarray] | None, mode: str = "tracked",
             sphere_margin: float = 1.3, refine_fraction: float = 0.35, refine_iterations: int = 2,
             end_sphere: bool = False, mid_recentre: float = 0.0, end_offset: float | None = None,
             extremity_radius: float = 0.07, kern: Kernels = NUMPY) -> LimbFit:
    """The sphere steps of METHOD §5.4 for one limb (arm or leg).

    ``pts`` (N, 3): the voxels this limb may use (the returned masks index
    them). ``root`` (3,) the shoulder or hip. ``out_dir`` (3,) the paper's
    initial direction (V_sr: neck → shoulder for arms; down the spine for
    legs) and ``offset`` the paper's distance (R_torso − R_arm) along it.
    ``prev_dirs``: last frame's unit directions of the two segments, or None.

    Upper segment (elbow / knee): a capture sphere — radius L1 at
    root + out_dir·offset (the paper; also whenever there is no previous
    frame) or radius ``sphere_margin``·L1/2 at root + prev_dir·L1/2
    ("tracked") — gives C_ed; spheres of ``refine_fraction``·L1 at the
    segment's middle refine the direction (the paper's second sphere);
    C_e = root + V̂·L1 (bone length held). With ``end_sphere`` a sphere of
    R1 at C_e re-centres it (grown until it finds voxels), as the paper's
    last step; ``mid_recentre`` > 0 re-centres the middle joint alone, with a
    sphere of ``mid_recentre``·R1 (beyond the paper: where the visual hull
    merges a segment with its neighbour — thighs joined by phantom volume —
    the clean joint region fixes the direction better than the segment's
    centroid). The lower segment (hand / foot) alike with L2, R2, its
    capture sphere continuing the upper direction (paper) or the previous
    lower direction (tracked), using only voxels off the upper segment.
    """
    r_out = unit(out_dir)
    if mode == "best":
        return _fit_limb_best(pts, root, r_out, L1=L1, L2=L2, R1=R1, R2=R2, offset=offset, prev_dirs=prev_dirs,
                              sphere_margin=sphere_margin, refine_fraction=refine_fraction,
                              refine_iterations=refine_iterations, kern=kern)
    mid, end, d_lo, n_mid, n_end, upper, pool = kern.sphere_steps(
        pts, root, r_out, prev_dirs, paper=mode == "paper", L1=L1, L2=L2, R1=R1, R2=R2, offset=offset,
        sphere_margin=sphere_margin, refine_fraction=refine_fraction, refine_iterations=refine_iterations,
        end_sphere=end_sphere, mid_recentre=mid_recentre)
    if end_offset is not None:
        # beyond the paper: the end from the extremity of the segment's voxels (the fingertips, the sole)
        # less the hand length / ankle height, then both joints by two-bone IK with the lengths held
        tip = kern.extremity(pts, pool, mid, d_lo, radius=extremity_radius, max_reach=L2 + end_offset + 0.1)
        if tip is not None and 0.6 * L2 <= tip - end_offset <= 1.3 * L2:
            mid, end = two_bone(root, mid + d_lo * (tip - end_offset), mid, L1, L2)
    lower = kern.seg_mask(pts, mid, end, 1.8 * R2, pool)
    return LimbFit(mid, end, n_mid, n_end, upper, lower)


def _sphere_steps(pts: np.ndarray, root: np.ndarray, r_out: np.ndarray,
                  prev_dirs: tuple[np.ndarray, np.ndarray] | None, *, paper: bool, L1: float, L2: float, R1: float,
                  R2: float, offset: float, sphere_margin: float, refine_fraction: float, refine_iterations: int,
                  end_sphere: bool, mid_recentre: float, kern: Kernels) -> tuple:
    """:func:`fit_limb`'s sphere steps (modes "paper" and "tracked"), up to the end joint: ``(mid, end, d_lo,
    n_mid, n_end, upper, pool)`` — the joints (3,), the lower bone's unit direction, the last spheres' voxel
    counts, the upper segment's mask and the voxels off it (``~upper``)."""
    first = paper or prev_dirs is None
    if first:
        c1, rad1 = root + r_out * offset, L1
        fb1 = r_out
    else:
        c1, rad1 = root + prev_dirs[0] * (0.5 * L1), sphere_margin * 0.5 * L1
        fb1 = prev_dirs[0]
    d_up, n1 = _segment(pts, None, root, c1, rad1, L1, fb1, refine_r=refine_fraction * L1,
                        refine_iterations=refine_iterations, kern=kern)
    mid = root + d_up * L1
    n_mid = n1
    if end_sphere or mid_recentre > 0:
        r = R1 if end_sphere else mid_recentre * R1
        mid_c, n_mid = _grow_centroid(pts, None, mid, r, 3 * r, kern)
        d_up = unit(mid_c - root, fallback=d_up)
        mid = root + d_up * L1
    upper = kern.seg_mask(pts, root, mid, 1.8 * R1)
    pool = ~upper
    if first:
        c2, rad2 = mid + d_up * (L1 - R2 if paper else 0.5 * L2), 0.5 * L2 * (1.0 if paper else sphere_margin)
        fb2 = d_up
    else:
        c2, rad2 = mid + prev_dirs[1] * (0.5 * L2), sphere_margin * 0.5 * L2
        fb2 = prev_dirs[1]
    d_lo, n_end = _segment(pts, pool, mid, c2, rad2, L2, fb2, refine_r=refine_fraction * L2,
                           refine_iterations=refine_iterations, kern=kern)
    end = mid + d_lo * L2
    if end_sphere:
        end_c, n_end = _grow_centroid(pts, pool, end, R2, 3 * R2, kern)
        d_lo = unit(end_c - mid, fallback=d_lo)
        end = mid + d_lo * L2
    return mid, end, d_lo, n_mid, n_end, upper, pool


def _fit_limb_best(pts: np.ndarray, root: np.ndarray, r_out: np.ndarray, *, L1: float, L2: float, R1: float,
                   R2: float, offset: float, prev_dirs: tuple[np.ndarray, np.ndarray] | None, sphere_margin: float,
                   refine_fraction: float, refine_iterations: int, kern: Kernels = NUMPY) -> LimbFit:
    """Mode "best" of :func:`fit_limb` (beyond the paper): several hypotheses, the best-supported chain kept.

    Upper segment: the paper's sphere, the tracked sphere (along last
    frame's direction) and one towards the limb's farthest voxel from the
    root (a straight limb). Lower segment, for each: the tracked sphere, the
    paper's (continuing the upper segment) and one towards the limb's
    farthest voxel from the middle joint (an arm flung out). Each chain is
    scored by how many of the limb's voxels lie within its two cylinders
    (radius 1.8 R); the tracked hypothesis wins ties. A tracked-only search
    kept a forearm folded back onto the shoulder once it had folded.
    """
    ups = [(root + r_out * offset, L1, r_out)]
    if prev_dirs is not None:
        ups.insert(0, (root + prev_dirs[0] * (0.5 * L1), sphere_margin * 0.5 * L1, prev_dirs[0]))
    if len(pts):
        far = pts[int(np.argmax(sq_dist(pts, root)))]
        fdir = unit(far - root, fallback=r_out)
        ups.append((root + fdir * (0.5 * L1), sphere_margin * 0.5 * L1, fdir))
    best, best_score = None, -1
    r1s, r2s = (1.8 * R1) ** 2, (1.8 * R2) ** 2
    for c1, rad1, fb1 in ups:
        d_up, n_mid = _segment(pts, None, root, c1, rad1, L1, fb1, refine_r=refine_fraction * L1,
                               refine_iterations=refine_iterations, kern=kern)
        mid = root + d_up * L1
        upper = segment_dist2(pts, root, mid) <= r1s
        pool = ~upper
        los = []
        if prev_dirs is not None:
            los.append((mid + prev_dirs[1] * (0.5 * L2), sphere_margin * 0.5 * L2, prev_dirs[1]))
        los.append((mid + d_up * (0.5 * L2), sphere_margin * 0.5 * L2, d_up))
        if pool.any():
            in_pool = take_rows(pts, pool)
            dd = sq_dist(in_pool, mid)
            dd[dd > (L2 + 2 * R1) ** 2] = -1.0  # beyond the hand's reach: another part
            far = in_pool[int(np.argmax(dd))]
            fdir = unit(far - mid, fallback=d_up)
            los.append((mid + fdir * (0.5 * L2), sphere_margin * 0.5 * L2, fdir))
        for c2, rad2, fb2 in los:
            d_lo, n_end = _segment(pts, pool, mid, c2, rad2, L2, fb2, refine_r=refine_fraction * L2,
                                   refine_iterations=refine_iterations, kern=kern)
            end = mid + d_lo * L2
            lower = pool & (segment_dist2(pts, mid, end) <= r2s)
            score = np.count_nonzero(upper) + np.count_nonzero(lower)
            if score > best_score:
                best, best_score = LimbFit(mid, end, n_mid, n_end, upper, lower), score
    assert best is not None
    return best


def takes_retry(support: int, retry_support: int, moved: float, *, margin: float) -> bool:
    """Whether a retried chain replaces the fitted one (beyond the paper).

    ``support``, ``retry_support``: voxels in each chain's cylinders; ``moved``: how far the retry's end
    lies from the fitted end, in limb lengths. The retry must hold more voxels, and more by
    ``margin`` × ``moved`` of them the further it goes: a straightened arm that goes elsewhere needs
    clearly more support than a fit that stays (the woman's raised arm at the top of a Y-pose: the
    retry went 0.55 m forward into the 4-view hull's phantom beside the head with 528 voxels against
    the fitted arm's 516, and the arm stayed folded there), while one that only refines the fitted
    chain (``moved`` ≈ 0) is kept as before whenever it holds more.
    """
    return retry_support > support * (1.0 + margin * moved)


def two_bone(root: np.ndarray, end: np.ndarray, hint_mid: np.ndarray, L1: float, L2: float) -> tuple[np.ndarray, np.ndarray]:
    """Two-bone inverse kinematics: (mid, end) with |root→mid| = L1, |mid→end| = L2.

    ``end`` is pulled onto the reachable shell; the middle joint bends
    towards ``hint_mid`` (the data's estimate) in the plane it makes with
    the root→end line.
    """
    d = end - root
    dist = float(np.linalg.norm(d))
    axis = unit(d, fallback=unit(hint_mid - root))
    dist = float(np.clip(dist, abs(L1 - L2) + 1e-3, L1 + L2 - 1e-4))
    e = root + axis * dist
    a = (L1 * L1 - L2 * L2 + dist * dist) / (2 * dist)
    h = float(np.sqrt(max(L1 * L1 - a * a, 0.0)))
    perp = project_onto_plane(hint_mid - root, axis)
    if float(np.linalg.norm(perp)) < 1e-6:
        return root + axis * L1, root + axis * (L1 + L2) if dist > L1 + L2 - 1e-3 else e
    return root + axis * a + unit(perp) * h, e


def extremity(pts: np.ndarray, origin: np.ndarray, direction: np.ndarray, *, radius: float,
              max_reach: float, min_voxels: int = 3) -> float | None:
    """How far the voxels reach from ``origin`` along unit ``direction`` (metres), within ``radius`` of that line.

    The 98th percentile of the projections, so a stray voxel does not count. None when too few.
    """
    s, r2 = axis_coords(pts, origin, direction)
    m = (s > 0) & (s <= max_reach) & (r2 <= radius * radius)
    if np.count_nonzero(m) < min_voxels:
        return None
    return percentile_(s[m], 98.0)


def outer_edge_shift(pts: np.ndarray, joint: np.ndarray, outward: np.ndarray, radius: float, *, pad: float,
                     reach: float = 2.0, percentile: float = 95.0, limits: tuple[float, float] = (-0.02, 0.05)) -> float:
    """How far to move a limb joint along ``outward`` so that the limb's outer surface is ``radius`` from it (metres).

    Beyond the paper. A 4-camera hull fills the space between the legs, and between an arm and the torso,
    with phantom volume (the cameras' rays cannot see into it), so every centroid the sphere steps take is
    pulled inwards: knees 24-31 mm, hands 9-11 mm on the man's session (docs/fitting.md, *Changes of
    2026-12-22*). The outer side of the limb is real surface. ``pts`` (N, 3): the limb's voxel centres;
    ``outward`` (3,) unit vector away from the body (the tracker: the lateral axis signed for the side and
    made perpendicular to the joint's bone); ``radius`` the
    joint's girth radius; ``pad`` how far past the voxel centres the surface lies (half a voxel). The
    ``percentile`` of the voxels' outward coordinates within ``reach`` × ``radius`` of the joint is the
    edge (a stray voxel does not count); the result is clipped to ``limits`` (a hull that is wider than
    the body on the outside too, e.g. loose clothes or a polygon's corner, moves the joint out by at most
    the upper limit), 0 with fewer than 5 voxels.
    """
    m = in_sphere(pts, joint, reach * radius)
    if np.count_nonzero(m) < 5:
        return 0.0
    u = dot_rows(offsets(take_rows(pts, m), joint), outward)
    return min(max(percentile_(u, percentile) + pad - radius, limits[0]), limits[1])  # np.clip of a float


def cross_section_radius(pts: np.ndarray, joint: np.ndarray, bone: np.ndarray, outward: np.ndarray, prior: float,
                         *, pad: float, along: tuple[float, float] = (-1.5, 0.0), percentile: float = 95.0,
                         min_voxels: int = 8) -> float | None:
    """Half the width of a limb across its bone at ``joint``, along ``outward`` (metres); None with too few voxels.

    Beyond the paper (the radius :func:`outer_edge_shift` needs, measured). ``pts`` (N, 3): the limb's voxel
    centres; ``bone`` (3,) unit direction of the bone that ends at the joint (from the shoulder or hip to the
    elbow or knee, from there to the hand or foot); ``outward`` (3,) unit, perpendicular to it; ``prior`` the
    expected radius (from the stature), which sizes the slab: the voxels whose position along the bone, from
    the joint, lies within ``along`` × ``prior`` — by default just before the joint, so that a bent forearm or
    shank, the palm or the foot beyond it do not widen it — and within 2.5 ``prior`` of the bone's line. The
    spread between the
    ``100 - percentile`` and ``percentile`` points of their ``outward`` coordinates, halved, plus ``pad`` (the
    surface lies half a voxel past the outermost centres). Only meaningful where both sides of the limb are
    real surface — the caller measures joints clear of the torso and the other limbs. It measures the hull,
    not the body: where the hull is wider than the limb (clothes, the 4 views' polygon around a round limb) it
    is wider, as the outer edge the shift is measured from is.
    """
    d, m = _section(pts, joint, bone, prior, along, 2.5)
    if np.count_nonzero(m) < min_voxels:
        return None
    u = dot_rows(take_rows(d, m), outward)
    lo, hi = percentile_(u, 100.0 - percentile), percentile_(u, percentile)
    return float(0.5 * (hi - lo) + pad)


def slab_offset(pts: np.ndarray, joint: np.ndarray, bone: np.ndarray, radius: float, *,
                along: tuple[float, float] = (-1.5, 0.0), reach: float = 2.5, min_voxels: int = 5) -> np.ndarray:
    """(3,) offset, perpendicular to ``bone``, from a limb joint to the centroid of its limb's cross-section
    just before it (metres); zeros with fewer than ``min_voxels`` voxels.

    The slab: the voxels whose position along unit ``bone`` (from the joint) lies within ``along`` × ``radius``
    and within ``reach`` × ``radius`` of the bone's line. Beyond the paper: the lower limb's sphere steps take the
    centroid of the whole shank or forearm, which a 4-camera hull's phantom volume behind a calf pulls off the
    bone (docs/fitting.md); the section just above the ankle or the wrist is narrow and rarely in the phantom.
    """
    d, m = _section(pts, joint, bone, radius, along, reach)
    if np.count_nonzero(m) < min_voxels:
        return np.zeros(3)
    c = take_rows(d, m).mean(axis=0)
    return c - bone * float(c @ bone)


def _section(pts: np.ndarray, joint: np.ndarray, bone: np.ndarray, radius: float, along: tuple[float, float],
             reach: float) -> tuple[np.ndarray, np.ndarray]:
    """Offsets (N, 3) of ``pts`` from ``joint`` and the mask of those whose position along unit ``bone`` lies
    within ``along`` × ``radius`` and within ``reach`` × ``radius`` of the bone's line (a limb's cross-section)."""
    d = offsets(pts, joint)
    s = dot_rows(d, bone)
    r2 = sq_norms(d) - s * s
    return d, (s >= along[0] * radius) & (s <= along[1] * radius) & (r2 <= (reach * radius) ** 2)

