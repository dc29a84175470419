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
def _select(a, k):
    """Reorder ``a`` (1-D, no NaN) in place so that ``a[k]`` is its k-th smallest value, everything before it
    ``<=`` and everything after it ``>=``; returns ``a[k]``. Hoare's quickselect with a median-of-three pivot
    (many equal values — ratios of small integers — are split evenly); after 64 rounds, numba's
    ``np.partition`` of what is left. The value is the order statistic, whatever the algorithm: numpy's."""
    lo = 0
    hi = a.shape[0] - 1
    rounds = 0
    while hi > lo:
        rounds += 1
        if rounds > 64:
            part = np.partition(a[lo:hi + 1], k - lo)
            a[lo:hi + 1] = part
            return a[k]
        mid = (lo + hi) >> 1
        if a[mid] < a[lo]:
            a[mid], a[lo] = a[lo], a[mid]
        if a[hi] < a[lo]:
            a[hi], a[lo] = a[lo], a[hi]
        if a[hi] < a[mid]:
            a[hi], a[mid] = a[mid], a[hi]
        pivot = a[mid]
        i = lo
        j = hi
        while i <= j:
            while a[i] < pivot:
                i += 1
            while a[j] > pivot:
                j -= 1
            if i <= j:
                a[i], a[j] = a[j], a[i]
                i += 1
                j -= 1
        if k <= j:
            hi = j
        elif k >= i:
            lo = i
        else:
            return a[k]
    return a[k]


@nb.njit(cache=True, nogil=True)
def _median_inplace(x):
    """``segment.median_of`` of ``x``, reordering ``x``: the middle element, or the two middle ones' float32
    mean (numpy's ``np.median``)."""
    n = len(x)
    h = n // 2
    m = _select(x, h)
    if n % 2:
        return m
    return (x[:h].max() + m) / f32(2.0)   # the (h-1)-th element is the largest of those before the h-th


def _ratio_tables() -> tuple[np.ndarray, np.ndarray]:
    """(rank, values): ``values`` the distinct float32 ratios ``f32(i) / f32(b)`` of uint8 ``i`` and ``b >= 1``,
    ascending; ``rank[i * 256 + b]`` the index of that pair's ratio in them (−1 for ``b = 0``). The order of
    a channel's ratios is then the order of their ranks, ties included (equal floats, equal ranks)."""
    i = np.repeat(np.arange(256, dtype=np.float32), 256)
    b = np.tile(np.arange(256, dtype=np.float32), 256)
    ok = b >= 1
    vals = np.zeros(65536, np.float32)
    vals[ok] = i[ok] / b[ok]
    values = np.unique(vals[ok])
    rank = np.full(65536, -1, np.int32)
    rank[ok] = np.searchsorted(values, vals[ok]).astype(np.int32)
    return rank, values


RATIO_RANK, RATIO_VALUE = _ratio_tables()


@nb.njit(cache=True, nogil=True)
def _rank_select(ranks, n, k, coarse, fine):
    """The ``k``-th smallest of ``ranks[:n]`` (int32, < 2¹⁶·…) by two histograms (rank >> 8, then the low
    8 bits within the coarse bin found): no comparison-dependent branches on the data."""
    coarse[:] = 0
    for j in range(n):
        coarse[ranks[j] >> 8] += 1
    acc = 0
    c = 0
    while acc + coarse[c] <= k:
        acc += coarse[c]
        c += 1
    fine[:] = 0
    for j in range(n):
        r = ranks[j]
        fine[r & 255] += (r >> 8) == c
    f = 0
    while acc + fine[f] <= k:
        acc += fine[f]
        f += 1
    return (c << 8) | f


@nb.njit(cache=True, nogil=True)
def gain_stats(image, background, exclude, use_ex, step, min_level, rank_tab, values):
    """``segment.estimate_gain`` in one pass: on every ``step``-th pixel in each direction not excluded (``exclude``
    is on that sample grid) whose background channels are all ``>= min_level`` (``>= 1``) and image channels all
    ``< 250``, the per-channel float32 ratio image / background; returns (median ratio per channel, samples
    used). The ratios are kept as their ranks among all uint8 ratios (:data:`RATIO_RANK`), so the medians are
    counted, not sorted: the same float32 order statistics as numpy's, and for an even count the two middle
    values' float32 mean."""
    h, w = image.shape[0], image.shape[1]
    gh = (h + step - 1) // step
    gw = (w + step - 1) // step
    rk = np.empty((3, gh * gw), np.int32)
    n = 0
    for gy in range(gh):
        y = gy * step
        for gx in range(gw):
            if use_ex and exclude[gy, gx]:
                continue
            x = gx * step
            b0 = background[y, x, 0]
            b1 = background[y, x, 1]
            b2 = background[y, x, 2]
            i0 = image[y, x, 0]
            i1 = image[y, x, 1]
            i2 = image[y, x, 2]
            if min(min(b0, b1), b2) >= min_level and max(max(i0, i1), i2) < 250:
                rk[0, n] = rank_tab[np.int64(i0) * 256 + b0]
                rk[1, n] = rank_tab[np.int64(i1) * 256 + b1]
                rk[2, n] = rank_tab[np.int64(i2) * 256 + b2]
                n += 1
    out = np.ones(3, np.float32)
    if n == 0:
        return out, n
    coarse = np.empty((values.shape[0] >> 8) + 1, np.int64)
    fine = np.empty(256, np.int64)
    h2 = n // 2
    for k in range(3):
        m = values[_rank_select(rk[k], n, h2, coarse, fine)]
        if n % 2 == 0:
            m = (values[_rank_select(rk[k], n, h2 - 1, coarse, fine)] + m) / f32(2.0)
        out[k] = m
    return out, n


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
        ratio[k] = _median_inplace(r)
        for j in range(n):
            d[j] = f32(ip[seen[j], k]) - f32(bgp[seen[j], k]) * ratio[k]
        centre = _median_inplace(d)   # reorders d: the next pass and median do not depend on its order
        for j in range(n):
            d[j] = abs(d[j] - centre)
        sd[k] = f32(1.4826) * _median_inplace(d)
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
    none = np.zeros((1, 1), np.bool_)
    big = np.zeros((4, 4, 3), np.uint8)
    gain_stats(a, a, none, True, 7, 12.0, RATIO_RANK, RATIO_VALUE)                   # whole images
    gain_stats(big[::2, ::2], big[::2, ::2], none, True, 1, 12.0, RATIO_RANK, RATIO_VALUE)  # the segmenter's views
    m = np.zeros((2, 2), np.uint8)
    shadow_dark(a, a, np.ones(3, np.float32), True, m, m, m, 0, 0, f32(0.9), np.zeros((2, 2), np.bool_))
