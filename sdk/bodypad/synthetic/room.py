"""The room around the play area, and its background image per camera.

A 6.8 × 6.8 × 2.7 m living room (world frame, z up, floor z = 0, the play
area at the centre): a wooden plank floor with a patterned rug under the
play area, two beige and two grey walls with a door, a window, pictures and
a skirting board, a sofa, a bookshelf of coloured books, a sideboard and a
plant. Some colours are deliberately close to the subjects' clothes and skin
(the beige wall ≈ the woman's top, the grey wall ≈ the broad man's shirt,
the rug's blue ≈ the man's jeans).

:func:`render_background` ray-casts every pixel of a camera once (through
the camera model's back-projection, so lens distortion is exact) and
returns the lit background and, for floor pixels, their floor coordinates
(where the player's shadow can fall).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bodypad.camera import Camera

__all__ = ["ROOM_LO", "ROOM_HI", "LIGHT_POS", "render_background", "Background"]

ROOM_LO = np.array([-3.4, -3.4, 0.0])
ROOM_HI = np.array([3.4, 3.4, 2.7])
LIGHT_POS = np.array([0.3, -0.2, 2.6])
"""The ceiling lamp (metres, world) that lights the room and casts the player's shadow."""


@dataclass(frozen=True)
class _Box:
    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    kind: str
    colour: tuple[float, float, float]  # BGR albedo 0..255


_BOXES: tuple[_Box, ...] = (
    _Box((-1.1, 2.75, 0.0), (1.1, 3.4, 0.45), "fabric", (112, 84, 66)),      # sofa seat
    _Box((-1.1, 3.12, 0.0), (1.1, 3.4, 0.9), "fabric", (104, 78, 62)),       # sofa back
    _Box((-1.3, 2.75, 0.0), (-1.1, 3.4, 0.65), "fabric", (96, 72, 58)),      # sofa arms
    _Box((1.1, 2.75, 0.0), (1.3, 3.4, 0.65), "fabric", (96, 72, 58)),
    _Box((-3.4, -1.3, 0.0), (-3.02, 0.2, 2.05), "books", (60, 90, 120)),     # bookshelf
    _Box((2.95, -0.9, 0.0), (3.4, 0.9, 0.78), "wood", (70, 105, 140)),       # sideboard
    _Box((2.85, 2.55, 0.0), (3.25, 2.95, 0.45), "pot", (60, 80, 150)),       # plant pot
    _Box((2.8, 2.5, 0.45), (3.3, 3.0, 1.35), "leaves", (60, 120, 60)),       # plant
    _Box((-3.2, 2.7, 0.0), (-2.6, 3.3, 0.55), "wood", (50, 70, 95)),         # side table
)


def _hash(i: np.ndarray, j: np.ndarray | int = 0) -> np.ndarray:
    """Deterministic pseudo-random values in [0, 1) from integer grids."""
    h = (np.asarray(i, np.int64) * 73856093) ^ (np.asarray(j, np.int64) * 19349663)
    h = (h ^ (h >> 13)) * 1274126177
    return ((h ^ (h >> 16)) & 0xFFFF).astype(np.float64) / 65536.0


def _mottle(a: np.ndarray, b: np.ndarray, scale: float) -> np.ndarray:
    """Smooth low-frequency variation in about [-1, 1] of surface coordinates (metres)."""
    return (np.sin(a * 3.1 / scale + 1.3 * np.sin(b * 1.7 / scale)) * 0.5
            + np.sin(b * 2.3 / scale + 0.7 * np.cos(a * 2.9 / scale)) * 0.5)


def _floor_albedo(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    plank = np.floor((y + 10) / 0.16).astype(np.int64)
    seg = np.floor((x + 10 + 0.37 * plank) / 1.2).astype(np.int64)
    tone = 0.82 + 0.3 * _hash(plank, seg)
    grain = 1.0 + 0.06 * np.sin(x * 60.0 + 3.0 * np.sin(y * 25.0 + plank)) + 0.04 * np.sin(x * 170.0 + plank)
    gap = (np.abs(((y + 10) / 0.16) % 1.0 - 0.5) > 0.47) | (np.abs(((x + 10 + 0.37 * plank) / 1.2) % 1.0 - 0.5) > 0.496)
    base = np.array([62.0, 112.0, 160.0])
    out = base * (tone * grain)[..., None]
    out[gap] *= 0.55
    # the rug: a deep blue field with a cream border and a red diamond lattice
    rug = (np.abs(x) < 1.35) & (np.abs(y) < 1.05)
    if np.any(rug):
        xr, yr = x[rug], y[rug]
        col = np.tile(np.array([120.0, 70.0, 45.0]), (len(xr), 1))
        border = (np.abs(xr) > 1.2) | (np.abs(yr) > 0.9)
        lattice = (np.abs(((xr + yr) / 0.35) % 1.0 - 0.5) < 0.07) | (np.abs(((xr - yr) / 0.35) % 1.0 - 0.5) < 0.07)
        col[lattice] = (60, 60, 150)
        col[border] = (170, 200, 215)
        col *= (1.0 + 0.05 * _mottle(xr, yr, 0.05))[:, None]
        out[rug] = col
    return out


def _wall_albedo(a: np.ndarray, z: np.ndarray, wall: str) -> np.ndarray:
    """Albedo of a wall at horizontal coordinate ``a`` (metres along it) and height ``z``."""
    beige = wall in ("+y", "-x")
    base = np.array([150.0, 180.0, 200.0]) if beige else np.array([140.0, 138.0, 134.0])
    out = base * (1.0 + 0.06 * _mottle(a, z, 0.4))[..., None]
    skirting = z < 0.1
    out[skirting] = (205, 210, 215)
    feats = []
    if wall == "-y":
        feats.append(((0.8, 1.7), (0.0, 2.05), (80, 120, 150)))        # door
        feats.append(((-2.0, -0.9), (1.2, 1.9), (40, 40, 40)))        # a dark picture frame
        feats.append(((-1.92, -0.98), (1.28, 1.82), (60, 140, 200)))  # ... and its picture
    if wall == "+x":
        feats.append(((-1.5, 0.5), (1.0, 2.2), (235, 230, 222)))      # window (bright)
        feats.append(((-1.52, 0.52), (0.95, 1.0), (200, 205, 210)))   # sill
    if wall == "+y":
        feats.append(((1.6, 2.6), (1.3, 2.0), (30, 30, 30)))
        feats.append(((1.65, 2.55), (1.35, 1.95), (90, 160, 90)))
    if wall == "-x":
        feats.append(((1.0, 1.6), (1.4, 2.2), (130, 40, 40)))
        feats.append(((1.8, 2.5), (1.2, 1.9), (40, 90, 180)))
    for (a0, a1), (z0, z1), col in feats:
        m = (a >= a0) & (a <= a1) & (z >= z0) & (z <= z1)
        out[m] = col
    if wall == "-y":
        door = (a >= 0.8) & (a <= 1.7) & (z <= 2.05)
        panel = door & ((np.abs(a - 1.25) < 0.35) & (((z > 0.2) & (z < 0.9)) | ((z > 1.1) & (z < 1.9))))
        out[panel] *= 0.85
    return out


def _box_albedo(kind: str, colour: tuple[float, float, float], a: np.ndarray, b: np.ndarray) -> np.ndarray:
    base = np.asarray(colour, float)
    if kind == "books":
        shelf = np.floor(b / 0.4).astype(np.int64)
        book = np.floor((a + 5) / 0.035 + 3.7 * shelf).astype(np.int64)
        hsh = _hash(book, shelf)
        palette = np.array([[40, 40, 160], [150, 70, 40], [50, 140, 60], [40, 160, 200], [170, 170, 170],
                            [90, 50, 110], [30, 30, 30], [200, 200, 190]], float)
        out = palette[(hsh * len(palette)).astype(int) % len(palette)]
        top = (b % 0.4) > (0.26 + 0.1 * _hash(book, 7))
        out[top] = (30, 45, 60)
        out[(b % 0.4) < 0.025] = (70, 100, 130)
        return out
    if kind == "wood":
        return base * (1 + 0.1 * np.sin(a * 40 + 2 * np.sin(b * 9)))[..., None]
    if kind == "leaves":
        h = _hash(np.floor(a / 0.06).astype(np.int64), np.floor(b / 0.06).astype(np.int64))
        return base * (0.6 + 0.8 * h)[..., None]
    if kind == "fabric":
        return base * (1 + 0.05 * np.sin(a * 120) * np.sin(b * 120) + 0.05 * _mottle(a, b, 0.1))[..., None]
    return base * (1 + 0.04 * _mottle(a, b, 0.1))[..., None]


@dataclass(frozen=True)
class Background:
    """One camera's background: ``image`` (H, W, 3) float32 BGR 0..255 (lit, noise-free);
    ``floor_xy`` (H, W, 2) float32 floor coordinates (metres) of pixels that see the floor, NaN elsewhere;
    ``depth`` (H, W) float32 distance along the ray to the first surface, metres."""

    image: np.ndarray
    floor_xy: np.ndarray
    depth: np.ndarray


def render_background(camera: Camera) -> Background:
    """Ray-cast the room for every pixel of ``camera`` (once per camera; ~0.2 s at 640×480)."""
    w, h = camera.size
    vv, uu = np.mgrid[0:h, 0:w]
    uv = np.stack([uu.ravel(), vv.ravel()], axis=1).astype(np.float64)
    o, d = camera.rays(uv)
    n = len(d)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = [1.0 / d[:, k] for k in range(3)]
        slabs = [((ROOM_LO[k] - o[k]) * inv[k], (ROOM_HI[k] - o[k]) * inv[k]) for k in range(3)]
    far = [np.maximum(a, b) for a, b in slabs]
    t_best = np.minimum(np.minimum(far[0], far[1]), far[2])
    axis = np.where(far[0] == t_best, 0, np.where(far[1] == t_best, 1, 2))
    dsel = np.where(axis == 0, d[:, 0], np.where(axis == 1, d[:, 1], d[:, 2]))
    sign = np.where(dsel >= 0, 1, -1)
    hit_kind = np.full(n, -1)  # -1 room surface, else box index
    box_axis = np.zeros(n, int)
    for k, bx in enumerate(_BOXES):
        with np.errstate(divide="ignore", invalid="ignore"):
            near = []
            tmax = None
            for a in range(3):
                b1 = (bx.lo[a] - o[a]) * inv[a]
                b2 = (bx.hi[a] - o[a]) * inv[a]
                near.append(np.minimum(b1, b2))
                mx = np.maximum(b1, b2)
                tmax = mx if tmax is None else np.minimum(tmax, mx)
        tmin = np.maximum(np.maximum(near[0], near[1]), near[2])
        hit = (tmax >= tmin) & (tmin > 0) & (tmin < t_best)
        if not np.any(hit):
            continue
        t_best = np.where(hit, tmin, t_best)
        hit_kind[hit] = k
        box_axis[hit] = np.where(near[0][hit] == tmin[hit], 0, np.where(near[1][hit] == tmin[hit], 1, 2))
    X = o + d * t_best[:, None]
    alb = np.zeros((n, 3))
    normal = np.zeros((n, 3))
    room = hit_kind < 0
    floor = room & (axis == 2) & (sign < 0)
    ceil = room & (axis == 2) & (sign > 0)
    alb[floor] = _floor_albedo(X[floor, 0], X[floor, 1])
    normal[floor] = (0, 0, 1)
    alb[ceil] = np.array([225.0, 228.0, 230.0]) * (1 + 0.02 * _mottle(X[ceil, 0], X[ceil, 1], 0.5))[:, None]
    normal[ceil] = (0, 0, -1)
    for ax, sg, name, acoord in ((0, 1, "+x", 1), (0, -1, "-x", 1), (1, 1, "+y", 0), (1, -1, "-y", 0)):
        m = room & (axis == ax) & (sign == sg)
        if np.any(m):
            alb[m] = _wall_albedo(X[m, acoord], X[m, 2], name)
            nv = np.zeros(3)
            nv[ax] = -sg
            normal[m] = nv
    for k, bx in enumerate(_BOXES):
        m = hit_kind == k
        if not np.any(m):
            continue
        ax = box_axis[m]
        # surface coordinates: the two axes other than the face's normal
        a = np.where(ax == 0, X[m, 1], X[m, 0])
        b = np.where(ax == 2, X[m, 1], X[m, 2])
        alb[m] = _box_albedo(bx.kind, bx.colour, a, b)
        nv = np.zeros((int(m.sum()), 3))
        centre = (np.asarray(bx.lo) + np.asarray(bx.hi)) / 2
        nv[np.arange(len(ax)), ax] = np.sign(X[m][np.arange(len(ax)), ax] - centre[ax])
        normal[m] = nv
    # lighting: ambient + the ceiling lamp (cosine, soft distance fall-off)
    to_l = LIGHT_POS - X
    dist = np.linalg.norm(to_l, axis=1)
    cos = np.clip(np.sum(normal * to_l, axis=1) / np.maximum(dist, 1e-6), 0, 1)
    light = 0.45 + 0.75 * cos / (1.0 + 0.12 * dist * dist)
    light[ceil] = 0.75 + 0.1 * cos[ceil]
    img = np.clip(alb * light[:, None], 12, 240).astype(np.float32)
    fxy = np.full((n, 2), np.nan, np.float32)
    fxy[floor] = X[floor, :2]
    return Background(image=img.reshape(h, w, 3), floor_xy=fxy.reshape(h, w, 2),
                      depth=t_best.astype(np.float32).reshape(h, w))
