"""numba kernels of the carver's compiled path (``carve.kernels``; imported only when numba is).

Each kernel applies the rule of :mod:`bodypad.pipeline.carve` to the very tables the numpy path reads, in
integers only, so its results are the numpy path's exactly (tests/carve/test_carve_compiled.py).
"""

from __future__ import annotations

import numba as nb
import numpy as np

_JIT = dict(cache=True, nogil=True)


@nb.njit(**_JIT)
def _reaches(integ, cor, act, cell, need):
    """Whether at least ``need`` active cameras' integral images have a foreground pixel in ``cell``'s rectangle
    (``_rect_hits``); stops at the first camera after which ``need`` is out of reach (``_cull``'s rule)."""
    n = 0
    left = act.shape[0]
    for c in act:
        left -= 1
        s = integ[cor[c, 0, cell]] - integ[cor[c, 1, cell]] - integ[cor[c, 2, cell]] + integ[cor[c, 3, cell]]
        if s > 0:
            n += 1
        if n >= need:
            return True
        if n + left < need:
            return False
    return n >= need


@nb.njit(**_JIT)
def _votes(stack, pix, cams, i, need):
    """Foreground votes of ``cams`` for voxel ``i``, or -1 as soon as ``need`` is out of reach (most voxels of a
    kept cell are outside the body in the first view already)."""
    v = 0
    left = cams.shape[0]
    for k in cams:
        left -= 1
        v += stack[pix[k, i]]
        if v + left < need:
            return -1
    return v


@nb.njit(**_JIT)
def full_hull(act, integ, cor4, cor3, cor2, thr4, thr3, thr2, thr, stack, pix, out_ids, out_votes):
    """``Carver._full`` for the levels (4, 3, 2), depth first: a cell of a level is kept when at least its
    smallest voxel threshold of cameras hits its rectangle, its eight children are tested in turn, and every
    voxel of a kept 4³ cell is voted exactly (``stack[pix[c, id]]`` over the active cameras).

    Writes the hull's ids (ascending: cells and voxels are visited in id order) and votes into ``out_ids`` /
    ``out_votes`` while they have room; returns (hull size, voxels voted). A hull size above the buffers'
    length means: call again with buffers at least that long.
    """
    cap = out_ids.shape[0]
    nh = 0
    nv = 0
    for a in range(thr4.shape[0]):
        if not _reaches(integ, cor4, act, a, thr4[a]):
            continue
        for b in range(a * 8, a * 8 + 8):
            if not _reaches(integ, cor3, act, b, thr3[b]):
                continue
            for c in range(b * 8, b * 8 + 8):
                if not _reaches(integ, cor2, act, c, thr2[c]):
                    continue
                nv += 64
                for i in range(c * 64, c * 64 + 64):
                    v = _votes(stack, pix, act, i, thr[i])
                    if v >= 0 and v >= thr[i]:
                        if nh < cap:
                            out_ids[nh] = i
                            out_votes[nh] = v
                        nh += 1
    return nh, nv


@nb.njit(**_JIT)
def rescue_view(mask, shadow, x0, y0, x1, y1, dy, dx, indptr, voxels, pix, stack, others, need, high, use_high,
                out):
    """The cross-view check of one view (``Carver.rescue_shadows``): the flat pixels, ascending, of the box
    (x0, y0)–(x1, y1) that are shadow-removed (``shadow``), outside ``mask``, within the band (a mask pixel at one
    of the disc's offsets ``dy``, ``dx``), and on whose ray some voxel (its CSR list ``indptr``/``voxels``) has
    at least ``need`` votes of the ``others`` cameras (and, with ``use_high``, ``high``). Returns their count,
    written into ``out``."""
    h, w = mask.shape
    nd = dy.shape[0]
    n = 0
    for y in range(y0, y1):
        for x in range(x0, x1):
            if shadow[y, x] == 0 or mask[y, x] != 0:
                continue
            near = False
            for k in range(nd):
                yy = y + dy[k]
                xx = x + dx[k]
                if 0 <= yy < h and 0 <= xx < w and mask[yy, xx] != 0:
                    near = True
                    break
            if not near:
                continue
            p = y * w + x
            for e in range(indptr[p], indptr[p + 1]):
                i = voxels[e]
                if use_high and not high[i]:
                    continue
                if _votes(stack, pix, others, i, need[i]) >= need[i]:
                    out[n] = p
                    n += 1
                    break
    return n


@nb.njit(**_JIT)
def ijk_and_centres(ids, org, loc, ax, ay, az):
    """``CarveLUT.ijk_and_centres``: per id its block's origin (``org`` (3, blocks)) plus its in-block offset
    (``loc`` (3, 512)), and the centres read from the per-axis tables — integer sums and table reads only."""
    n = ids.shape[0]
    ijk = np.empty((n, 3), np.int32)
    cen = np.empty((n, 3), np.float64)
    for j in range(n):
        b = ids[j] >> 9
        lo = ids[j] & 511
        i = org[0, b] + loc[0, lo]
        k = org[1, b] + loc[1, lo]
        m = org[2, b] + loc[2, lo]
        ijk[j, 0] = i
        ijk[j, 1] = k
        ijk[j, 2] = m
        cen[j, 0] = ax[i]
        cen[j, 1] = ay[k]
        cen[j, 2] = az[m]
    return ijk, cen


def warm_up() -> None:
    """Compile (or load from numba's cache) every kernel for the array types the carver passes."""
    act = np.arange(2, dtype=np.int64)
    integ = np.zeros(16, np.int32)
    cor4 = np.zeros((2, 4, 1), np.int32)
    cor3 = np.zeros((2, 4, 8), np.int32)
    cor2 = np.zeros((2, 4, 64), np.int32)
    thr = np.ones(4096, np.int8)
    stack = np.zeros(8, np.uint8)
    pix = np.zeros((2, 4096), np.uint32)
    full_hull(act, integ, cor4, cor3, cor2, thr[:1], thr[:8], thr[:64], thr, stack, pix,
              np.zeros(4, np.int64), np.zeros(4, np.uint8))
    org = np.zeros((3, 1), np.int32)
    loc = np.zeros((3, 512), np.int32)
    axis = np.zeros(1, np.float64)
    ijk_and_centres(np.zeros(1, np.int64), org, loc, axis, axis, axis)
    m = np.zeros((4, 4), np.uint8)
    d = np.zeros(1, np.int64)
    rescue_view(m, m, 0, 0, 4, 4, d, d, np.zeros(17, np.int32), np.zeros(0, np.uint32), pix, stack, act[:1],
                thr, np.zeros(4096, np.bool_), False, np.zeros(16, np.int64))
