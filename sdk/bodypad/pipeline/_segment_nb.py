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


def warm_up() -> None:
    """Compile (or load from numba's cache) the kernels on a tiny input, so no frame pays for it."""
    a = np.zeros((2, 2, 3), np.uint8)
    shadow_box(a, a, np.ones((2, 2), np.uint8), np.empty((2, 2), np.uint8), f32(0.5), f32(0.95), f32(3.0), f32(0.01))
