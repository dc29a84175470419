"""Global tracking cube, head, neck, pelvis and the torso cylinder (METHOD §5.1–5.3).

Pure functions on ``pts`` (M, 3) float64 voxel centres (metres, world, z up)
and ``free`` (M,) bool masks of voxels not yet labelled this frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bodypad.pipeline.fit.geometry import (Nearby, axis_coords, centroid, cross3, dot_rows, in_sphere, line_fit_2d,
                                            median, offsets, row_sum, sq_norms, take_rows, unit)
from bodypad.pipeline.fit.geometry import percentile as percentile_  # anchor_head_top has an argument "percentile"
from bodypad.pipeline.fit.limbs import NUMPY, Kernels, segment_dist2

__all__ = [
    "mean_shift_cube", "track_head", "validate_head", "head_top_reach", "anchor_head_top", "refine_neck",
    "NeckCoords", "neck_coords", "refine_torso_axis", "torso_mask", "TorsoShape", "measure_torso",
]


def mean_shift_cube(pts: np.ndarray, centre: np.ndarray, half: float, *, iterations: int = 5,
                    tol: float = 1e-3, kern: Kernels = NUMPY) -> tuple[np.ndarray, int]:
    """Move a cube (half side ``half``) to the centre of mass of the voxels inside it (METHOD §5.1).

    Returns the new centre (3,) and how many voxels the cube held at the end. ``kern``: the per-voxel
    loops (:class:`~bodypad.pipeline.fit.limbs.Kernels`, or their compiled twin: the same bits).
    """
    c = np.asarray(centre, dtype=np.float64).copy()
    n = 0
    for _ in range(iterations):
        new, n = kern.cube_centroid(pts, c, half)
        if new is None:
            break
        shift = float(np.linalg.norm(new - c))
        c = new
        if shift < tol:
            break
    return c, n


def track_head(pts: np.ndarray, free: np.ndarray, prev: np.ndarray, radius: float, prev_count: int, *,
               mode: str = "centroid", iterations: int = 3) -> tuple[np.ndarray, int]:
    """Step the head sphere from the previous centre (METHOD §5.2).

    ``mode``: "centroid" steps to the centroid of the unlabelled voxels in
    the sphere (|V_d|); "count_ratio" scales that step by m_ul / m_hp
    (capped at 1); "paper" is the literal d_m = R_head · m_ul / m_hp
    (capped at |V_d|). Returns the head centre (3,) and the voxel count.
    """
    c = np.asarray(prev, dtype=np.float64).copy()
    n = 0
    near = Nearby(pts, c, 2 * radius)  # the steps are short: look among the voxels near the head
    for _ in range(iterations):
        if not near.holds(c, radius):
            near = Nearby(pts, c, 2 * radius)
        m = free[near.idx] & in_sphere(near.pts, c, radius)
        cul, n = centroid(near.pts, m)
        if cul is None:
            break
        vd = cul - c
        dist = float(np.linalg.norm(vd))
        if mode == "centroid":
            step = dist
        elif mode == "count_ratio":
            step = dist * min(1.0, n / max(prev_count, 1))
        else:
            step = min(dist, radius * n / max(prev_count, 1))
        c = c + unit(vd) * step
        if step < 1e-3:
            break
    return c, n


def validate_head(head: np.ndarray, prev_head: np.ndarray, cs: np.ndarray, prev_cs: np.ndarray, *,
                  mode: str = "keep_length", tolerance: float = 0.02) -> tuple[np.ndarray, bool]:
    """Spine-direction validation and relocation of the head (METHOD §5.2).

    V_s = C_h − C_s, V_sp the previous spine. If the head's displacement
    runs against V_s (negative dot product, the paper's test) by more than
    ``tolerance`` metres and the spine got shorter by more than that, the
    head sank into the torso: relocate it along V̂_s. (Without the
    tolerance on the displacement, the tracking cube's own slide up the
    spine — or its jitter on a subsampled hull — shortened the spine under
    a still head, and each relocation pushed the head up a little more.) ``mode`` "keep_length" uses
    d_rl = |V_sp|; "paper" uses the literal d_rl = d_s − d_c with
    d_s = V_sp·V̂_s and d_c = (V_s − V_sp)·V̂_s. Returns (head, relocated).
    """
    vs = head - cs
    vsp = prev_head - prev_cs
    disp = head - prev_head
    vhat = unit(vs)
    shorter = float(np.linalg.norm(vsp)) - float(np.linalg.norm(vs))
    sank = -float(np.dot(vhat, disp))
    if sank <= tolerance or shorter <= tolerance:
        return head, False
    if mode == "paper":
        ds = float(np.dot(vsp, vhat))
        drl = ds - float(np.dot(vs - vsp, vhat))
    else:
        drl = float(np.linalg.norm(vsp))
    return cs + vhat * drl, True


def head_top_reach(radius: float, *, column: float = 0.5) -> float:
    """How far from the head :func:`anchor_head_top` looks (its column's farthest corner), metres."""
    return radius * float(np.hypot(2.0, column))


def anchor_head_top(pts: np.ndarray, free: np.ndarray, head: np.ndarray, up: np.ndarray, radius: float, *,
                    column: float = 0.5, percentile: float = 98.0, min_voxels: int = 5) -> float:
    """Beyond the paper: the head centre one ``radius`` below the top of the body along the spine.

    The head sphere's mean shift is drawn towards the denser shoulders and
    torso below it (a sphere at the end of a body has all its extra voxels
    on one side), so it sinks; the top of the voxels in a thin column
    (``column``·radius) along ``up`` (unit, the spine direction) through the
    head does not. Returns how far (metres, signed) the head must move along
    ``up`` to lie ``radius`` below that top (the ``percentile`` of the
    column's heights, searched within 2·radius of the head); 0.0 when the
    column has too few voxels.
    """
    h, r2 = axis_coords(pts, head, up)
    m = free & (r2 <= (column * radius) ** 2) & (h >= -radius) & (h <= 2.0 * radius)
    if np.count_nonzero(m) < min_voxels:
        return 0.0
    return percentile_(h[m], percentile) - radius


def refine_neck(pts: np.ndarray, free: np.ndarray, estimate: np.ndarray, radius: float) -> tuple[np.ndarray, int]:
    """C_n refined as the centre of mass of the non-head voxels in a sphere of ``radius`` (METHOD §5.3)."""
    c, n = centroid(pts, free & in_sphere(pts, estimate, radius))
    return (estimate if c is None else c), n


@dataclass
class NeckCoords:
    """The voxels seen from the neck: ``d`` (M, 3) = pts − neck, ``dd`` (M,) = |d|², and along a unit
    spine axis ``s`` (M,) = d · axis and ``r2`` (M,) = dd − s², the squared distance from the axis
    (``s`` and ``r2`` None when no axis was given).

    The torso axis's refinement, the torso's measurement and mask, the neck sphere and the outer
    cylinder all look from the same neck: its offsets are computed once per frame.
    """

    d: np.ndarray
    dd: np.ndarray
    s: np.ndarray | None = None
    r2: np.ndarray | None = None


def neck_coords(pts: np.ndarray, neck: np.ndarray, axis_down: np.ndarray | None = None, *,
                like: NeckCoords | None = None, kern: Kernels = NUMPY) -> NeckCoords:
    """:class:`NeckCoords` of ``pts`` (M, 3) from ``neck`` (3,) along the unit ``axis_down`` (3,).

    ``like``: coordinates of the same ``pts`` from the same ``neck`` (any axis): their offsets are reused.
    ``s`` and ``r2`` are those of ``axis_coords(pts, neck, axis_down)``, bit for bit. ``kern``: the per-voxel
    loops (``Kernels.neck_coords`` computes all four arrays when there is no ``like``).
    """
    if like is None and axis_down is not None:
        return NeckCoords(*kern.neck_coords(pts, neck, axis_down))
    d, dd = (offsets(pts, neck), None) if like is None else (like.d, like.dd)
    if dd is None:
        dd = sq_norms(d)
    if axis_down is None:
        return NeckCoords(d, dd)
    s = dot_rows(d, axis_down)
    return NeckCoords(d, dd, s, dd - s * s)


def refine_torso_axis(pts: np.ndarray, free: np.ndarray, neck: np.ndarray, axis_down: np.ndarray,
                      length: float, radius: float, *, iterations: int = 6,
                      tol_rad: float = 0.005, coords: NeckCoords | None = None,
                      kern: Kernels = NUMPY) -> tuple[np.ndarray, int]:
    """Turn the torso cylinder about its neck cap onto the centre of mass C_t (METHOD §5.3).

    ``axis_down`` (3,) unit vector neck → pelvis. Repeats until the axis
    turns less than ``tol_rad``. Returns the refined unit axis and the
    voxel count in the final cylinder. ``coords``: :func:`neck_coords` of
    ``pts`` and ``neck`` when already computed (any axis).
    """
    a = unit(axis_down)
    n = 0
    d, dd = (None, None) if coords is None else (coords.d, coords.dd)
    if d is None and kern is NUMPY:
        base = neck_coords(pts, neck)
        d, dd = base.d, base.dd
    for _ in range(iterations):
        ct, n = kern.cylinder_centroid(pts, free, neck, a, length, radius, d, dd)
        if ct is None:
            break
        new = unit(ct - neck, fallback=a)
        turn = float(np.arccos(np.clip(np.dot(new, a), -1, 1)))
        a = new
        if turn < tol_rad:
            break
    return a, n


def centre_torso_line(pts: np.ndarray, free: np.ndarray, neck: np.ndarray, axis_down: np.ndarray,
                      length: float, radius: float, *, iterations: int = 2,
                      coords: NeckCoords | None = None, kern: Kernels = NUMPY) -> tuple[np.ndarray, np.ndarray]:
    """Move the torso's axis onto the line through its upper and lower halves' centroids (beyond the paper).

    The paper turns the cylinder about the neck (:func:`refine_torso_axis`), so a neck placed off the trunk's
    centre line (from a head that sits ahead of a bending spine) stays off it, and the pelvis, at the axis's
    other end, goes off by as much the other way (the BVH walk: neck 45 mm ahead, pelvis 36 mm behind).
    Here the halves' centroids inside the cylinder (``free`` voxels within ``radius`` of the axis) give the
    line; the neck moves onto it at the same height along it. Returns (neck, unit axis_down); unchanged when
    a half holds no voxel.
    """
    a = unit(axis_down)
    for _ in range(iterations):
        up, lo = kern.cylinder_halves(pts, free, neck, a, length, radius, *((coords.d, coords.dd) if coords else ()))
        if up is None or lo is None:
            break
        a = unit(lo - up, fallback=a)
        neck = up + a * float((neck - up) @ a)
        coords = None  # the offsets were from the old neck
    return neck, a


def torso_mask(pts: np.ndarray, neck: np.ndarray, axis_down: np.ndarray, length: float,
               lateral: np.ndarray, half_width: float, half_depth: float, *,
               top_margin: float = 0.0, bottom_margin: float = 0.0,
               coords: NeckCoords | None = None, kern: Kernels = NUMPY) -> np.ndarray:
    """(M,) bool: inside the torso's elliptic cylinder (left-right half axis ``half_width``).

    ``coords``: :func:`neck_coords` of ``pts``, ``neck`` and ``axis_down`` when already computed.
    """
    c = neck_coords(pts, neck, axis_down, kern=kern) if coords is None else coords
    fwd = cross3(lateral, -axis_down)
    return kern.elliptic_slab(c.d, c.s, lateral, fwd, half_width, half_depth, -top_margin, length + bottom_margin)


@dataclass
class TorsoShape:
    """One frame's torso measurement: lateral unit vector (3,), half width, half depth (metres)."""

    lateral: np.ndarray
    half_width: float | None
    half_depth: float | None
    elongation: float
    tangent_turn_deg: float | None = None
    """How far the tangents' direction is turned from the line's (signed, degrees, about the spine), where
    there are tangents and it is within ``tangent_turn_max_deg``; else None."""


def _projected(d: np.ndarray, axis_down: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal basis (e1, e2) of the plane ⟂ axis and (N, 2) coordinates in it of the offsets ``d`` (N, 3)."""
    e1 = unit(cross3(axis_down, [1.0, 0.0, 0.0]) if abs(axis_down[0]) < 0.9 else cross3(axis_down, [0.0, 1.0, 0.0]))
    e2 = cross3(axis_down, e1)
    return np.stack([e1, e2]), np.stack([d @ e1, d @ e2], axis=1)


def tangent_direction(xy: np.ndarray, cams: np.ndarray, pad: float, *, kern: Kernels = NUMPY) -> np.ndarray | None:
    """Major axis (2,) of the ellipse tangent to every camera's two outermost rays past the points (beyond the paper).

    ``xy`` (N, 2): a cross-section's voxel centres in a plane; ``cams`` (K, 2): the camera centres projected
    into that plane along the section's axis (a camera's silhouette edges of a prism along that axis are
    planes through the camera and the axis direction, so in the plane they are the two rays from the
    projected centre that graze the section). ``pad``: how far past the voxel centres the surface lies
    (half a voxel). A visual hull's section is the polygon those rays cut out; its least-squares line
    turns towards the polygon's corners (−6 to −11° on the synthetic sessions with 4 cameras, 0.6° with 8:
    docs/fitting.md), while the body's section is tangent to the rays themselves. Each ray is a line
    ``l`` with ``lᵀ C* l = 0`` for the ellipse's dual conic ``C*``: linear in its six entries, solved by
    SVD. Returns None with fewer than three cameras or when the fit is not an ellipse.
    """
    if len(cams) < 3 or len(xy) < 10:
        return None
    c0 = row_sum(xy) / len(xy)                             # xy.mean(axis=0), bit for bit
    cam = cams - c0                                        # (K, 2), the section's centre at the origin
    dist = np.hypot(cam[:, 0], cam[:, 1])
    if float(dist.min()) < 0.3:
        return None  # a camera inside the section: no silhouette edge to use
    w = -cam / dist[:, None]                               # each camera's unit direction to the centre
    tmin, tmax, along_min = kern.tangent_extremes(xy, c0, cam, w)
    if along_min <= 0.0:
        return None  # a point beside or behind a camera: no ray past the section from there
    ang = np.arctan(np.stack([tmin, tmax], axis=1)) + np.array([-1.0, 1.0]) * (pad / dist)[:, None]
    base = np.arctan2(w[:, 1], w[:, 0])[:, None] + ang     # (K, 2) the rays' directions
    u0, u1 = np.cos(base).ravel(), np.sin(base).ravel()
    cx, cy = np.repeat(cam[:, 0], 2), np.repeat(cam[:, 1], 2)
    l0, l1, l2 = -u1, u0, u1 * cx - u0 * cy               # each ray's line n·x + c = 0, n = (-u1, u0)
    rows = np.stack([l0 * l0, 2 * l0 * l1, l1 * l1, 2 * l0 * l2, 2 * l1 * l2, l2 * l2], axis=1)
    a, b, c, d, e, f = np.linalg.svd(rows)[2][-1]
    dual = np.array([[a, b, d], [b, c, e], [d, e, f]])
    if abs(np.linalg.det(dual)) < 1e-18:
        return None
    ev, v = np.linalg.eigh(np.linalg.inv(dual)[:2, :2])  # the point conic's quadratic part
    if ev[0] * ev[1] <= 0:
        return None  # a hyperbola or degenerate: the rays do not enclose an ellipse
    return v[:, int(np.argmin(np.abs(ev)))]  # the major axis: the smaller curvature


def measure_torso(pts: np.ndarray, free: np.ndarray, neck: np.ndarray, axis_down: np.ndarray, length: float,
                  *, gate_radius: float, bin_m: float, prev_lateral: np.ndarray | None = None,
                  upper: tuple[float, float] = (0.1, 0.5), lower: tuple[float, float] = (0.5, 0.95),
                  coords: NeckCoords | None = None,
                  exclude: list[tuple[np.ndarray, np.ndarray, float]] | None = None,
                  cameras: np.ndarray | None = None, tangent_max_deg: float = 10.0,
                  tangent_top: float = 0.1, tangent_centre_deg: float | None = None, tangent_band_deg: float = 4.0,
                  tangent_turn_max_deg: float = 20.0, kern: Kernels = NUMPY) -> TorsoShape:
    """Torso orientation and size from projected slices (METHOD §5.3).

    The non-head voxels of the slab between the neck and mid-torso (``upper``
    fractions of the torso length) are projected onto the plane ⟂ the spine;
    a least-squares line through them gives the left-right direction. The
    voxels between mid-torso and pelvis (``lower``) are projected and turned
    into that orientation; the central contiguous run of occupied ``bin_m``
    bins along each axis (so that arms beside the torso, separated by a gap,
    are not counted) gives the width and the depth.
    ``prev_lateral`` fixes the line's sign (continuity). ``coords``: :func:`neck_coords` of ``pts``,
    ``neck`` and ``axis_down`` when already computed. Beyond the paper: ``exclude`` (segment end points
    a, b and a radius, world) leaves the voxels near those segments out of the left-right fit (last
    frame's forearms); with ``cameras`` (K, 3) world centres, the left-right direction is the one of
    :func:`tangent_direction` on the slab's voxels from ``tangent_top`` of the length down, wherever it is
    within ``tangent_max_deg`` of the line's — or within ``tangent_band_deg`` of the line's turned by
    ``tangent_centre_deg`` (the tracker: the line's learnt turn from the tangents, docs/fitting.md) — and
    within ``tangent_turn_max_deg`` of the line's in any case.
    """
    c = neck_coords(pts, neck, axis_down) if coords is None else coords
    s, r2 = c.s, c.r2
    gate = free & (r2 <= gate_radius * gate_radius)
    up = gate & (s >= upper[0] * length) & (s <= upper[1] * length)
    d_up = take_rows(c.d, up)
    s_up = s[up] if cameras is not None else None
    if exclude:
        # beyond the paper: voxels near the given segments (last frame's forearms) are not torso
        keep = np.ones(len(d_up), bool)
        for a, b, r in exclude:
            keep &= segment_dist2(d_up, a - neck, b - neck) > r * r
        d_up = d_up[keep]
        s_up = s_up[keep] if s_up is not None else None
    basis, xy = _projected(d_up, axis_down)
    if len(xy) < 10:
        lat = prev_lateral if prev_lateral is not None else np.array([1.0, 0.0, 0.0])
        return TorsoShape(lat, None, None, 1.0)
    d2, sd_along, sd_across = line_fit_2d(xy)
    turn_deg = None
    if cameras is not None:
        # from ``tangent_top`` of the torso length down (default: the line's whole slab; 0.25 keeps arms held
        # out sideways, whose ends the gate cuts, out of it — a T-pose turned the tangents 10° — but measured
        # worse over the sessions: docs/fitting.md)
        t2 = tangent_direction(xy[s_up >= tangent_top * length], (cameras - neck) @ basis.T, 0.5 * bin_m, kern=kern)
        if t2 is not None:
            t2 = t2 if float(t2 @ d2) >= 0 else -t2
            turn = float(np.degrees(np.arctan2(d2[0] * t2[1] - d2[1] * t2[0], float(t2 @ d2))))
            if abs(turn) <= tangent_turn_max_deg:
                turn_deg = turn
                if abs(turn) <= tangent_max_deg or (tangent_centre_deg is not None
                                                    and abs(turn - tangent_centre_deg) <= tangent_band_deg):
                    d2 = t2  # within reach of the line's bias; further off (a bent trunk, arms in the slab): the line
    lat = unit(d2[0] * basis[0] + d2[1] * basis[1])
    if prev_lateral is not None and float(np.dot(lat, prev_lateral)) < 0:
        lat = -lat
    lo = gate & (s >= lower[0] * length) & (s <= lower[1] * length)
    d = take_rows(c.d, lo)
    if len(d) < 10:
        return TorsoShape(lat, None, None, sd_along / max(sd_across, 1e-6), turn_deg)
    fwd = cross3(lat, -axis_down)
    u = d @ lat
    v = d @ fwd
    width = _central_run(u - median(u), bin_m)
    depth = _central_run(v - median(v), bin_m)
    return TorsoShape(lat, 0.5 * width, 0.5 * depth, sd_along / max(sd_across, 1e-6), turn_deg)


def _central_run(x: np.ndarray, bin_m: float) -> float:
    """Length (metres) of the contiguous run of occupied bins of ``x`` (N,) that holds 0."""
    k = np.round(x / bin_m).astype(np.int64)
    first = int(k.min())
    occ = np.zeros(int(k.max()) - first + 1, bool)
    occ[k - first] = True
    zero = -first  # where bin 0 is in occ
    if not (0 <= zero < len(occ) and occ[zero]):
        return percentile_(x, 98.0) - percentile_(x, 2.0)
    gaps = np.flatnonzero(~occ)
    above, below = gaps[gaps > zero], gaps[gaps < zero]
    hi = (int(above[0]) if len(above) else len(occ)) - 1 - zero
    lo = (int(below[-1]) if len(below) else -1) + 1 - zero
    return float((hi - lo + 1) * bin_m)
