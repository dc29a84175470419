"""Initialisation of the body model from an upright stance (METHOD §4, §5.2–5.3 init).

The paper initialises from a T-pose: stature = height of the voxel bounding
box, head = centroid of the top slab, neck and pelvis from slabs at fixed
fractions of the stature. Beyond the paper, any upright stance with the
head on top of the trunk (arms down, at the sides, a T, raised for balance,
standing on one leg, walking) is accepted, so a player who never makes a
T-pose is still picked up, and the same routine re-initialises the track
after it was lost: the head is the top of the column above the trunk
(:func:`_find_head`), not the top of the bounding box, and the stature is
measured from the floor to that head top.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bodypad.models.config.fit import FitConfig
from bodypad.pipeline.fit.geometry import centroid, cross3, in_cube, offsets, percentile, take_rows, unit, xy_dist
from bodypad.pipeline.fit.model import BodyModel

__all__ = ["InitGuess", "initial_guess", "head_apex", "facing_from_feet", "facing_from_arms"]

_HEAD_COLUMN_M = 0.13
"""Radius of the column above the trunk in which the head is looked for, metres."""
_MAX_RING_TO_HEAD = 1.5
"""At the head's height, voxels 13–35 cm from it may be at most this many times the head's own (two arms)."""


@dataclass
class InitGuess:
    """Where the body is at initialisation: stature (metres) and centres (3,) of head, torso, neck, pelvis."""

    stature: float
    floor_z: float
    head: np.ndarray
    torso_centre: np.ndarray
    neck: np.ndarray
    pelvis: np.ndarray


def initial_guess(pts: np.ndarray, config: FitConfig, model: BodyModel | None = None, *,
                  stature_tolerance: float = 0.1, voxel_m: float = 0.0) -> InitGuess | None:
    """An :class:`InitGuess` from the (M, 3) voxel centres, or None when the stance is not upright.

    ``model``: an already learnt body (re-initialisation) — its stature is
    kept when the bounding box agrees with it within ``stature_tolerance``
    (a fraction); with a smaller tolerance (the tracker's periodic check)
    a box of another height (an arm raised above the head, a bow) is no
    upright stance at all and gives None.

    The paper's test (head = top of the bounding box, a compact top slab)
    comes first; only for a first initialisation (no ``model``) that it
    rejects is the head looked for at the top of the trunk's column
    (:func:`_find_head`: arms raised for balance or above the head), with a
    free head at its height required. Re-initialisations and the tracker's
    periodic check stay with the paper's stricter test.

    ``voxel_m``: the voxels' size (``pts`` are their centres). With it the
    stature is measured to the voxel, not to the grid: from the floor (half a
    voxel below the lowest centres) to the top of the head found within the
    top voxel by :func:`head_apex`, less ``config.hair_m``; without it (0),
    from the lowest to the highest centre, as the paper's bounding box.
    """
    g = _guess(pts, config, model, stature_tolerance, column=False, voxel_m=voxel_m)
    if g is None and model is None:
        g = _guess(pts, config, model, stature_tolerance, column=True, voxel_m=voxel_m)
    return g


def head_apex(pts: np.ndarray, z: np.ndarray, top_z: float, top: np.ndarray, voxel_m: float) -> float:
    """The top of the head, to within the voxel: ``top_z`` (the highest voxel centre of the ``top`` voxels)
    plus how far above it the head reaches before the next centre, which is outside.

    Near its top a dome's cross-section grows about linearly with depth (π (2 R d − d²)), so the top layer's
    voxel count ``n1`` and the next layer's ``n2`` (within 15 cm of the top layer's centre) give the top
    layer's depth below the apex: ``voxel_m · n1 / (n2 − n1)``, held within [0, voxel_m] (half a voxel when
    the layers do not grow). On the synthetic subjects (20 mm voxels) this finds the top of the hair to 2–4
    mm on every frame of the first second, where the highest centre is 1–21 mm below it by the grid's phase
    alone.
    """
    layer1 = top & (z >= top_z - 0.5 * voxel_m)
    c, _ = centroid(pts, layer1)
    if c is None:
        return top_z
    near = xy_dist(pts, c) <= 0.15
    n2 = int(np.count_nonzero(near & (z >= top_z - 1.5 * voxel_m) & (z < top_z - 0.5 * voxel_m)))
    n1 = int(np.count_nonzero(near & layer1))
    d = voxel_m * n1 / (n2 - n1) if n2 > n1 else 0.5 * voxel_m
    return top_z + min(max(d, 0.0), voxel_m)


def _guess(pts: np.ndarray, config: FitConfig, model: BodyModel | None, stature_tolerance: float, *,
           column: bool, voxel_m: float = 0.0) -> InitGuess | None:
    """:func:`initial_guess` with the head at the top of the bounding box (the paper) or of the trunk's column."""
    z = pts[:, 2]
    zmin = float(z.min())
    if column:
        found = _find_head(pts, z, zmin, config)
        if found is None:
            return None
        top_z, top = found
    else:
        top_z, top = float(z.max()), np.ones(len(pts), bool)
    if voxel_m > 0 and config.stature_to_the_voxel:
        height = head_apex(pts, z, top_z, top, voxel_m) - (zmin - 0.5 * voxel_m) - config.hair_m
    else:
        height = top_z - zmin
    if not (config.min_stature_m <= height <= config.max_stature_m):
        return None
    L = height
    if model is not None:
        if abs(height - model.stature) < stature_tolerance * model.stature:
            L = model.stature
        elif stature_tolerance < 0.1:
            return None
    r_head = L / 16
    top = top & (z >= top_z - 2 * r_head)
    head, n = centroid(pts, top)
    if head is None or n < 5:
        return None
    spread = xy_dist(take_rows(pts, top), head)
    if percentile(spread, 95.0) > config.init_head_spread_m:
        return None
    if column:  # the head stands free at its height: around it (to 35 cm) only arms, not a mass (a flooded hull)
        slab = z >= float(head[2]) - r_head
        d_xy = xy_dist(pts, head)
        ring = int(np.count_nonzero(slab & (d_xy > _HEAD_COLUMN_M) & (d_xy <= 0.35)))
        if ring > _MAX_RING_TO_HEAD * max(int(np.count_nonzero(slab & (d_xy <= _HEAD_COLUMN_M))), 1):
            return None
    # The torso centre: the middle slab near the head's vertical line.
    near = (d_xy if column else xy_dist(pts, head)) <= 0.3
    mid = near & (z >= zmin + 0.5 * L) & (z <= zmin + 0.72 * L)
    cs, nm = centroid(pts, mid)
    if cs is None or nm < 20:
        return None
    # Neck: a cube of side 2 R_head at the head's xy, height L − 2 R_head.
    cube_c = np.array([head[0], head[1], zmin + L - 2 * r_head])
    neck, nn = centroid(pts, in_cube(pts, cube_c, r_head))
    if neck is None:
        return None
    from bodypad.pipeline.fit.model import PROPORTIONS

    prop = PROPORTIONS[config.proportions]
    torso_len = prop["torso"] * L
    calf_thigh = (prop["thigh"] + prop["calf"]) * L
    slab = near & (z >= zmin + calf_thigh) & (z <= zmin + calf_thigh + 0.5 * torso_len)
    pel_c, _ = centroid(pts, slab)
    vs = unit(neck - cs)
    pelvis = neck - vs * torso_len
    if pel_c is not None:
        pelvis = 0.5 * (pelvis + np.array([pel_c[0], pel_c[1], pelvis[2]]))
    return InitGuess(stature=L, floor_z=zmin, head=head, torso_centre=cs, neck=neck, pelvis=pelvis)


def _find_head(pts: np.ndarray, z: np.ndarray, zmin: float, config: FitConfig,
               *, radius: float = _HEAD_COLUMN_M, iterations: int = 4) -> tuple[float, np.ndarray] | None:
    """The top of the head and the voxels of the column above the trunk: ``(top_z, column mask)``, or None.

    The head is the top of the body's own vertical line, not of the whole
    hull: an arm raised above the head, or held out at head height, must not
    be taken for it. The line starts at the median (x, y) of the trunk band
    (half to three quarters of the bounding box's height, where arms are
    thin beside the trunk) and is re-centred ``iterations`` times on the
    top cap of the column of ``radius`` metres around it (the head and neck
    are on it; a raised arm starts at the shoulder, further out).
    """
    zmax = float(z.max())
    box = zmax - zmin
    if box < config.min_stature_m:
        return None
    band = (z >= zmin + 0.45 * box) & (z <= zmin + 0.75 * box)
    if band.sum() < 20:
        return None
    c = np.median(pts[band, :2], axis=0)
    col = np.zeros(len(pts), bool)
    top_z = zmax
    for _ in range(iterations):
        col = xy_dist(pts, c) <= radius
        if col.sum() < 20:
            return None
        top_z = float(z[col].max())
        r_head = (top_z - zmin) / 16
        cap = col & (z >= top_z - 2 * r_head)
        c = pts[cap, :2].mean(axis=0)
    return top_z, col


def facing_from_feet(pts: np.ndarray, floor_z: float, lateral: np.ndarray, pelvis: np.ndarray,
                     *, foot_slab_m: float = 0.05, shin_slab: tuple[float, float] = (0.1, 0.3),
                     min_offset_m: float = 0.01) -> float:
    """Which way the player faces, from the feet: +1 if forward is lateral × up, −1 if the opposite, 0 unknown.

    The feet reach forward of the ankles: the centroid of the voxels at the
    floor lies ahead of the shins' centroid. ``lateral`` (3,) the
    left-right direction found by the torso's line fit.
    """
    z = pts[:, 2] - floor_z
    near = xy_dist(pts, pelvis) <= 0.6
    foot, nf = centroid(pts, near & (z <= foot_slab_m))
    shin, ns = centroid(pts, near & (z >= shin_slab[0]) & (z <= shin_slab[1]))
    if foot is None or shin is None or nf < 5 or ns < 5:
        return 0.0
    fwd = cross3(lateral, [0.0, 0.0, 1.0])
    off = float(np.dot(foot - shin, fwd))
    if abs(off) < min_offset_m:
        return 0.0
    return 1.0 if off > 0 else -1.0


def facing_from_arms(pts: np.ndarray, lateral: np.ndarray, pelvis: np.ndarray, *, reach_m: float = 0.35,
                     min_offset_m: float = 0.03, min_voxels: int = 20) -> float:
    """Which way the player faces, from arms held out: +1 if forward is lateral × up, −1 if the opposite, 0 unknown.

    Arms held away from the body sideways (a T-pose) are carried a little in
    front of the shoulders' plane, never behind it: the centroid of the voxels
    further than ``reach_m`` from the pelvis along ``lateral`` lies ahead of the
    pelvis. The fallback when the feet say nothing (:func:`facing_from_feet`):
    the BVH actor's T-pose, feet turned out, had its feet cue within 1 cm and
    its arms 7.6 cm forward (docs/fitting.md, *Changes of 2026-12-18*).
    """
    d = offsets(pts, pelvis)
    out = np.abs(d @ lateral) > reach_m
    if int(out.sum()) < min_voxels:
        return 0.0
    fwd = cross3(lateral, [0.0, 0.0, 1.0])
    off = float(d[out].mean(axis=0) @ fwd)
    if abs(off) < min_offset_m:
        return 0.0
    return 1.0 if off > 0 else -1.0
