"""The carving look-up tables (METHOD §3): every voxel centre projected once into every camera.

Voxel numbering
---------------
The grid is padded up to whole blocks of ``BLOCK``³ voxels (``BLOCK = 8``).
Inside the carver a voxel is named by an internal id: the block's C-order
index times ``BLOCK``³ plus the voxel's Morton (Z-order) code inside its
block. Every aligned cell of 2³, 4³ or 8³ voxels is then a contiguous run of
ids, and so is every run of 8 consecutive blocks (mostly a column along z):
a level-ℓ cell is ``id >> 3ℓ``, which is what the coarse-to-fine path walks.
The cells' tests are upper bounds over whatever voxels a run holds, so a run
that wraps a row of blocks is merely a looser test, never a wrong one.
Padding voxels (and ids rounded up to whole runs) lie outside the grid and
are seen by no camera.
:func:`ids_to_ijk` turns internal ids back into the grid's (i, j, k).

Tables
------
- ``pix`` (C, N) uint32: where each voxel centre falls in camera ``c``, as an
  index into the concatenation of all cameras' flattened images
  (``offset[c] + v * W + u``), rounded to the nearest pixel
  (``floor(x + 0.5)``), lens distortion included
  (:meth:`bodypad.camera.Camera.project`). A voxel outside the image or
  behind the camera gets ``sentinel`` (one past the last pixel, always
  background): that camera does not see it and abstains (docs/carving.md).
- per camera, ``indptr`` (W·H + 1,) int32 and ``voxels`` (n_seen,) uint32:
  the paper's per-pixel voxel lists in CSR form, ids ascending in a pixel.
- ``corners[ℓ]`` (C, 4, N >> 3ℓ) int32: for every level-ℓ cell the four
  corners, in the concatenation of the cameras' flattened integral images
  ((H + 1) × (W + 1) each), of the inclusive pixel rectangle holding the
  cell's seen voxel centres, ordered so that the rectangle's pixel sum is
  ``I[0] - I[1] - I[2] + I[3]`` (all four equal, sum 0, when the camera
  sees none of the cell).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bodypad.camera import Camera, CameraGroup
from bodypad.errors import ResourceLimitError
from bodypad.models.grid import VoxelGridSpec

__all__ = ["BLOCK", "LEVELS", "CameraTable", "CarveLUT", "build_lut", "estimate_lut_mb", "ids_to_ijk",
           "project_pixels", "padded_blocks"]

log = logging.getLogger(__name__)

BLOCK_BITS = 3
BLOCK = 1 << BLOCK_BITS  # voxels per block edge
LEVELS = (4, 3, 2)  # coarse-to-fine levels: runs of 8 blocks, blocks (8³), 4³ cells (measured best of 8³-4³, 8³-2³, 16³-8³-4³)
_CHUNK = 1 << 14  # voxels projected at a time: small enough for the temporaries to stay in cache (measured 10× faster than 2²⁰)


def _morton_table() -> np.ndarray:
    """(BLOCK³, 3) int32: Morton code inside a block → local (i, j, k)."""
    codes = np.arange(BLOCK**3)
    out = np.zeros((BLOCK**3, 3), np.int32)
    for b in range(BLOCK_BITS):
        for axis in range(3):  # bit order per level: i is the most significant of each triple
            out[:, axis] |= ((codes >> (3 * b + 2 - axis)) & 1) << b
    return out


_LOCAL = _morton_table()


def padded_blocks(shape: tuple[int, int, int]) -> tuple[int, int, int]:
    """Blocks along (x, y, z) covering a grid of ``shape`` voxels."""
    return tuple(-(-s // BLOCK) for s in shape)  # type: ignore[return-value]


def n_ids(shape: tuple[int, int, int]) -> int:
    """Internal ids for a grid of ``shape``: whole blocks, rounded up to whole coarsest cells."""
    top = 1 << (3 * max(LEVELS))
    return -(-int(np.prod(padded_blocks(shape))) * BLOCK**3 // top) * top


def ids_to_ijk(ids: np.ndarray, blocks: tuple[int, int, int]) -> np.ndarray:
    """(M,) internal voxel ids → (M, 3) int32 grid indices (i, j, k)."""
    ids = np.asarray(ids, np.int64)
    b = ids >> (3 * BLOCK_BITS)
    _, by, bz = blocks
    bi = b // (by * bz)
    rem = b - bi * (by * bz)
    bj = rem // bz
    bk = rem - bj * bz
    out = _LOCAL[ids & (BLOCK**3 - 1)].copy()
    out[:, 0] += (bi * BLOCK).astype(np.int32)
    out[:, 1] += (bj * BLOCK).astype(np.int32)
    out[:, 2] += (bk * BLOCK).astype(np.int32)
    return out


def _project_uv(cam: Camera, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(N, 3) world points → (seen (N,) bool, u (N,) int64, v (N,) int64): the one rounding rule."""
    uv = cam.project(centres)
    with np.errstate(invalid="ignore"):
        ok = cam.in_image(uv) & np.isfinite(uv).all(axis=1)
    uv = np.where(ok[:, None], uv, 0.0)
    u = np.floor(uv[:, 0] + 0.5).astype(np.int64)
    v = np.floor(uv[:, 1] + 0.5).astype(np.int64)
    return ok, u, v


def project_pixels(cam: Camera, centres: np.ndarray) -> np.ndarray:
    """(N, 3) world points, metres → (N,) int64 flat pixel ``v * W + u``, or ``W * H`` if unseen.

    The one rounding rule every path uses: nearest pixel, ``floor(x + 0.5)``;
    a point is seen when in front of the camera and its pixel is in the image.
    """
    w, h = cam.size
    ok, u, v = _project_uv(cam, centres)
    return np.where(ok, v * w + u, w * h)


@dataclass
class CameraTable:
    """One camera's per-pixel voxel lists and where it sits in the concatenated image buffers."""

    width: int
    height: int
    offset: int  # first pixel of this camera in the concatenated images
    integral_offset: int  # first element of its (H + 1) × (W + 1) integral image
    indptr: np.ndarray
    voxels: np.ndarray

    @property
    def nbytes(self) -> int:
        return self.indptr.nbytes + self.voxels.nbytes


@dataclass
class CarveLUT:
    """All cameras' tables for one grid (see the module docstring); ``build_s`` and ``mb`` are reported."""

    grid: VoxelGridSpec
    blocks: tuple[int, int, int]
    n_ids: int
    pix: np.ndarray
    sentinel: int
    integral_size: int
    tables: list[CameraTable]
    corners: dict[int, np.ndarray]
    build_s: float
    extra: dict[str, float] = field(default_factory=dict)
    _origin: tuple | None = field(default=None, repr=False)

    @property
    def nbytes(self) -> int:
        return self.pix.nbytes + sum(t.nbytes for t in self.tables) + sum(c.nbytes for c in self.corners.values())

    @property
    def mb(self) -> float:
        return self.nbytes / 1e6

    def z_at_least(self, height_m: float) -> np.ndarray:
        """(n_ids,) bool: the voxel's centre z (as :meth:`ijk_and_centres` gives it) is ``>= height_m``;
        False for the padding voxels outside the grid."""
        nb = int(np.prod(self.blocks))
        org = np.unravel_index(np.arange(nb), self.blocks)
        i, j, k = ((org[a].astype(np.int64) * BLOCK)[:, None] + _LOCAL[:, a] for a in range(3))
        sx, sy, sz = self.grid.shape
        zs = self.grid.lo[2] + (np.arange(sz) + 0.5) * self.grid.voxel_m  # the axis ijk_and_centres takes from
        ok = (i < sx) & (j < sy) & (k < sz)
        out = np.zeros(self.n_ids, bool)  # ids past the last block (whole coarsest cells) stay False
        out[:k.size][ok.reshape(-1)] = zs.take(k[ok]) >= height_m
        return out

    def ijk_and_centres(self, ids: np.ndarray, kernels: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """(M,) internal ids → ((M, 3) int32 grid indices, (M, 3) float64 centres, metres, world).

        From small tables (block origins, in-block offsets, per-axis centre
        coordinates) that stay in cache, written column by column (or, with ``kernels`` — the carver's
        compiled module, ``carve.kernels`` —, row by row in one compiled loop: the same integers and the
        same table values).
        """
        if self._origin is None:
            nb = int(np.prod(self.blocks))
            org = np.stack(np.unravel_index(np.arange(nb), self.blocks)).astype(np.int32) * BLOCK
            axes = tuple(self.grid.lo[a] + (np.arange(self.grid.shape[a]) + 0.5) * self.grid.voxel_m
                         for a in range(3))
            self._origin = (np.ascontiguousarray(org), np.ascontiguousarray(_LOCAL.T), axes)
        org, loc, axes = self._origin
        ids = np.asarray(ids)
        if kernels is not None and BLOCK_BITS == 3:
            return kernels.ijk_and_centres(np.ascontiguousarray(ids, np.int64), org, loc, *axes)
        b = ids >> (3 * BLOCK_BITS)
        lo = ids & (BLOCK**3 - 1)
        ijk = np.empty((len(ids), 3), np.int32)
        cen = np.empty((len(ids), 3), np.float64)
        for a in range(3):
            col = org[a].take(b)
            col += loc[a].take(lo)
            ijk[:, a] = col
            cen[:, a] = axes[a].take(col)
        return ijk, cen


def estimate_lut_mb(grid: VoxelGridSpec, sizes: list[tuple[int, int]]) -> float:
    """Upper bound of the tables' memory, MB, for cameras of ``sizes`` (width, height) — before building.

    Counts the tables (``pix`` and the CSR lists as if every camera saw every
    voxel, ``indptr``, rectangles) and the carver's per-voxel state
    (``count`` and ``thr``, int8). The build itself needs about 100 MB more
    while it runs (projection in small chunks).
    """
    n = n_ids(grid.shape)
    per_cam = [8 * n + 4 * (w * h + 1) + sum(16 * (n >> (3 * lv)) for lv in LEVELS) for w, h in sizes]
    state = 2 * n + sum(n >> (3 * lv) for lv in LEVELS)  # count and thr (int8), cell thresholds
    return (sum(per_cam) + state) / 1e6


def _cell_corners(u: np.ndarray, v: np.ndarray, seen: np.ndarray, w1: int, base: int,
                  out: dict[int, np.ndarray], c: int, first: int) -> None:
    """Write the integral-image corners of the cells of ids ``first …`` (one chunk) into ``out[lv][c]``."""
    big = 2**30
    u0, v0 = np.where(seen, u, big), np.where(seen, v, big)
    u1, v1 = np.where(seen, u, -1), np.where(seen, v, -1)
    done = 0
    for lv in sorted(LEVELS):
        g = 1 << (3 * (lv - done))
        u0, v0 = u0.reshape(-1, g).min(axis=1), v0.reshape(-1, g).min(axis=1)
        u1, v1 = u1.reshape(-1, g).max(axis=1), v1.reshape(-1, g).max(axis=1)
        done = lv
        none = u1 < 0
        b0, b1 = v0 * w1 + base, (v1 + 1) * w1 + base
        cor = np.stack([b1 + u1 + 1, b0 + u1 + 1, b1 + u0, b0 + u0])
        cor[:, none] = base
        k = first >> (3 * lv)
        out[lv][c, :, k:k + cor.shape[1]] = cor


def build_lut(cameras: CameraGroup, grid: VoxelGridSpec, *, max_memory_mb: float) -> CarveLUT:
    """Project every voxel centre into every camera once and build the tables.

    Raises :class:`bodypad.errors.ResourceLimitError` up front, naming the
    estimate and the limit, when the tables would not fit ``max_memory_mb``.
    """
    sizes = [tuple(c.size) for c in cameras]
    est = estimate_lut_mb(grid, sizes)  # type: ignore[arg-type]
    if est > max_memory_mb:
        raise ResourceLimitError(
            f"voxel grid {grid.shape} at {grid.voxel_m * 1000:.0f} mm for {len(cameras)} cameras would need "
            f"about {est:.0f} MB of carving tables",
            field="carve.max_memory_mb", expected=f"at most {max_memory_mb:.0f} MB", got=f"{est:.0f} MB")
    for w, h in sizes:
        if w * h >= 2**31 or w > 2**15 - 1 or h > 2**15 - 1:
            raise ResourceLimitError("camera image too large for the carving tables",
                                     expected="fewer than 32767 pixels a side", got=f"{w}×{h}")
    t0 = time.perf_counter()
    blocks = padded_blocks(grid.shape)
    n = n_ids(grid.shape)
    shape = np.asarray(grid.shape)
    offsets = np.cumsum([0] + [w * h for w, h in sizes])
    integral_offsets = np.cumsum([0] + [(w + 1) * (h + 1) for w, h in sizes])
    sentinel = int(offsets[-1])
    if sentinel >= 2**32 - 1 or integral_offsets[-1] >= 2**31:
        raise ResourceLimitError("cameras' images too large together for the carving tables",
                                 expected="fewer than 2³¹ pixels in all", got=f"{sentinel} pixels")
    pix = np.empty((len(cameras), n), np.uint32)
    corners = {lv: np.empty((len(cameras), 4, n >> (3 * lv)), np.int32) for lv in LEVELS}
    for s in range(0, n, _CHUNK):  # _CHUNK is a multiple of the largest cell: cells never straddle chunks
        ids = np.arange(s, min(n, s + _CHUNK), dtype=np.int64)
        ijk = ids_to_ijk(ids, blocks)
        inside = (ijk < shape).all(axis=1)
        centres = grid.index_to_centre(ijk)
        for c, cam in enumerate(cameras):
            ok, u, v = _project_uv(cam, centres)
            ok &= inside
            w, h = cam.size
            pix[c, s:s + len(ids)] = np.where(ok, v * w + u + offsets[c], sentinel)
            _cell_corners(u, v, ok, w + 1, int(integral_offsets[c]), corners, c, s)
    t_proj = time.perf_counter() - t0
    tables = []
    for c, cam in enumerate(cameras):
        w, h = cam.size
        p = pix[c]
        seen = p != sentinel
        local = p[seen] - np.uint32(offsets[c])
        key = (local.astype(np.uint64) << np.uint64(32)) | np.flatnonzero(seen).astype(np.uint64)
        key.sort()
        voxels = (key & np.uint64(0xFFFFFFFF)).astype(np.uint32)
        del key
        indptr = np.zeros(w * h + 1, np.int32)
        np.cumsum(np.bincount(local, minlength=w * h), out=indptr[1:])
        del local, seen
        tables.append(CameraTable(w, h, int(offsets[c]), int(integral_offsets[c]), indptr, voxels))
    build_s = time.perf_counter() - t0
    lut = CarveLUT(grid, blocks, n, pix, sentinel, int(integral_offsets[-1]), tables,
                   corners, build_s, {"project_s": t_proj})
    log.info("carving tables: %d voxels (%d padded ids), %d cameras, %.1f MB, built in %.2f s",
             grid.count, n, len(cameras), lut.mb, build_s)
    return lut
