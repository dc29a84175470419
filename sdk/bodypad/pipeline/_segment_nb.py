"""numba kernels of :mod:`bodypad.pipeline.segment_compiled` (imported only when numba is)."""

from __future__ import annotations

import numba as nb
import numpy as np

f32 = np.float32


@nb.njit(cache=True, nogil=True)
def shadow_box(image, background, cand, out, lo, hi, min_bb, chroma2):
    """``out[y, x] = 255`` where candidate ``cand[y, x]`` passes the shadow test, else 0 (all (h, w) arrays of
    the box; image and background uint8 (h, w, 3)); ``lo``, ``hi``, ``min_bb``, ``chroma2`` float32: the
    ratio bounds, 3·min_background² and max_chroma²."""
    h, w = cand.shape
    for y in range(h):
        for x in range(w):
            out[y, x] = 0
            if cand[y, x] == 0:
                continue
            b0 = f32(background[y, x, 0])
            b1 = f32(background[y, x, 1])
            b2 = f32(background[y, x, 2])
            i0 = f32(image[y, x, 0])
            i1 = f32(image[y, x, 1])
            i2 = f32(image[y, x, 2])
            bb = b0 * b0 + b1 * b1 + b2 * b2
            ib = i0 * b0 + i1 * b1 + i2 * b2
            ii = i0 * i0 + i1 * i1 + i2 * i2
            if ib >= bb * lo and ib <= bb * hi and bb >= min_bb and ii * bb - ib * ib <= (bb * bb) * chroma2:
                out[y, x] = 255


@nb.njit(cache=True, nogil=True)
def _median(x):
    """``segment.median_of``: the middle element, or the two middle ones' float32 mean (numpy's ``np.median``)."""
    n = len(x)
    h = n // 2
    p = np.partition(x, h)          # numba's np.sort is ~12x slower than its partition on a few thousand
    if n % 2:
        return p[h]
    return (p[:h].max() + p[h]) / f32(2.0)   # the (h-1)-th element is the largest of those before the h-th


@nb.njit(cache=True, nogil=True)
def hide_stats(ip, bgp, seen):
    """``segment._hide``'s per-channel brightness ratio and noise scale from the visible sample ``seen`` (flat
    pixel indices into the (N, 3) uint8 rows ``ip`` and ``bgp``): (ratio, sd), float32 (3,) each."""
    n = len(seen)
    ratio = np.empty(3, np.float32)
    sd = np.empty(3, np.float32)
    r = np.empty(n, np.float32)
    d = np.empty(n, np.float32)
    for k in range(3):
        for j in range(n):
            r[j] = f32(ip[seen[j], k]) / max(f32(bgp[seen[j], k]), f32(1.0))
        ratio[k] = _median(r)
        for j in range(n):
            d[j] = f32(ip[seen[j], k]) - f32(bgp[seen[j], k]) * ratio[k]
        centre = _median(d)
        for j in range(n):
            d[j] = abs(d[j] - centre)
        sd[k] = f32(1.4826) * _median(d)
    return ratio, sd


@nb.njit(cache=True, nogil=True)
def hide_put(o, bgp, hid, noise, ratio, sd):
    """``o[hid, k] = clip(rint(bgp[hid, k]·ratio[k] + noise[:, k]·sd[k]), 0, 255)`` in float32, as ``_hide``."""
    for j in range(len(hid)):
        p = hid[j]
        for k in range(3):
            v = f32(bgp[p, k]) * ratio[k] + noise[j, k] * sd[k]
            o[p, k] = np.uint8(min(max(np.rint(v), f32(0.0)), f32(255.0)))


@nb.njit(cache=True, nogil=True)
def shadow_dark(work, background, gain, use_gain, sh, band, mask, x0, y0, max_ratio, full):
    """``Segmenter._shadow_full``'s test over the box at (x0, y0): ``full[y0 + y, x0 + x] = True`` where the box's
    shadow-removed candidate ``sh`` lies in ``band``, outside ``mask``, and its colour (divided by ``gain`` with
    ``use_gain``; float32) is darker than the background's: ``(i·b) <= max_ratio · max(b·b, 1)``, the dot
    products summed left to right in float32 (numpy's ``sum(axis=1)`` of three). Returns how many were set."""
    h, w = sh.shape
    n = 0
    for y in range(h):
        for x in range(w):
            if sh[y, x] == 0 or band[y, x] == 0 or mask[y, x] != 0:
                continue
            yy = y0 + y
            xx = x0 + x
            i0 = f32(work[yy, xx, 0])
            i1 = f32(work[yy, xx, 1])
            i2 = f32(work[yy, xx, 2])
            if use_gain:
                i0 = i0 / gain[0]
                i1 = i1 / gain[1]
                i2 = i2 / gain[2]
            b0 = f32(background[yy, xx, 0])
            b1 = f32(background[yy, xx, 1])
            b2 = f32(background[yy, xx, 2])
            ib = (i0 * b0 + i1 * b1) + i2 * b2
            bb = (b0 * b0 + b1 * b1) + b2 * b2
            if ib <= max_ratio * max(bb, f32(1.0)):
                full[yy, xx] = True
                n += 1
    return n


def warm_up() -> None:
    """Compile (or load from numba's cache) the kernels on a tiny input, so no frame pays for it."""
    a = np.zeros((2, 2, 3), np.uint8)
    shadow_box(a, a, np.ones((2, 2), np.uint8), np.empty((2, 2), np.uint8), f32(0.5), f32(0.95), f32(3.0), f32(0.01))
    rows = np.zeros((4, 3), np.uint8)
    ratio, sd = hide_stats(rows, rows, np.arange(3, dtype=np.int64))
    hide_put(rows.copy(), rows, np.arange(2, dtype=np.int64), np.zeros((2, 3), np.float32), ratio, sd)
    m = np.zeros((2, 2), np.uint8)
    shadow_dark(a, a, np.ones(3, np.float32), True, m, m, m, 0, 0, f32(0.9), np.zeros((2, 2), np.bool_))
