"""Shadow removal (METHOD §2): a shadow is a darker copy of the background.

A cast shadow lowers the light reaching a surface but keeps its colour, so a
shadowed pixel ``I`` is close to ``a·B`` for its background colour ``B`` and a
brightness ratio ``0 < a < 1``. The test is applied only to foreground
candidates, so it costs in proportion to the foreground's size.

Example
-------
>>> import numpy as np
>>> from bodypad.models.config.segment import ShadowConfig
>>> bg = np.full((2, 2, 3), (60, 120, 180), np.uint8)
>>> img = bg.copy(); img[0, 0] = (36, 72, 108); img[1, 1] = (200, 30, 30)
>>> shadow_mask(img, bg, np.ones((2, 2), bool), ShadowConfig())
array([[ True, False],
       [False, False]])
"""

from __future__ import annotations

import cv2
import numpy as np

from bodypad.models.config.segment import ShadowConfig

__all__ = ["shadow_mask", "shadow_scores"]


def shadow_scores(pixels: np.ndarray, background: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Brightness ratio and chromaticity distortion of pixels against their background.

    :param pixels: (N, 3) colours (any order of channels, same as ``background``).
    :param background: (N, 3) background colours.
    :return: ``ratio`` (N,) float32 ``a = (I·B)/(B·B)``; ``chroma`` (N,) float32
        ``|I − a·B| / |B|`` (0 = same colour, any brightness).
    """
    i = pixels.astype(np.float32)
    b = background.astype(np.float32)
    bb = np.maximum((b * b).sum(axis=1), 1.0)
    a = (i * b).sum(axis=1) / bb
    resid = i - a[:, None] * b
    chroma = np.sqrt((resid * resid).sum(axis=1) / bb)
    return a, chroma


def shadow_mask(image: np.ndarray, background: np.ndarray, candidates: np.ndarray, config: ShadowConfig, *,
                compiled: bool = False) -> np.ndarray:
    """Which foreground candidates are shadows.

    :param image: (H, W, 3) uint8 current frame.
    :param background: (H, W, 3) uint8 or float background estimate, same frame.
    :param candidates: (H, W) bool (or nonzero uint8) foreground candidates.
    :param config: thresholds (:class:`ShadowConfig`).
    :param compiled: run the test on the box as one compiled loop over the candidates
        (:mod:`bodypad.pipeline.segment_compiled`; uint8 images only; the same result to the bit).
    :return: (H, W) bool, True where a candidate pixel is a shadow (always a
        subset of ``candidates``).

    The same test as :func:`shadow_scores`, on whole planes with OpenCV (per-pixel
    dot products as a 1×3 ``cv2.transform``; the ratio and chromaticity bounds
    multiplied out, ``lo·B·B ≤ I·B ≤ hi·B·B`` and ``I·I·B·B − (I·B)² ≤ c²·(B·B)²``),
    restricted to the candidates' bounding box: about 3× faster than gathering the
    candidates into (N, 3) numpy arrays.
    """
    out = np.zeros(candidates.shape, bool)
    if not config.enabled:
        return out
    cand = candidates.view(np.uint8) if candidates.dtype == bool else candidates
    x, y, w, h = cv2.boundingRect(cand)   # the candidates' rectangle (a uint8 image: no point list)
    if w == 0:
        return out
    sl = (slice(y, y + h), slice(x, x + w))
    if w * h < 64:  # tiny: OpenCV would take a ≤ 4-element array for a scalar
        ys, xs = np.nonzero(cand)
        a, chroma = shadow_scores(image[ys, xs], background[ys, xs])
        bright = np.sqrt((background[ys, xs].astype(np.float32) ** 2).sum(axis=1) / 3.0)
        keep = (a >= config.min_ratio) & (a <= config.max_ratio) & (chroma <= config.max_chroma) & (
            bright >= config.min_background)
        out[ys[keep], xs[keep]] = True
        return out
    i = np.ascontiguousarray(image[sl])
    b = np.ascontiguousarray(background[sl])
    if compiled and i.dtype == np.uint8 and b.dtype == np.uint8:
        from bodypad.pipeline._segment_nb import shadow_box

        ok = np.empty((h, w), np.uint8)
        f = np.float32
        shadow_box(i, b, np.ascontiguousarray(cand[sl]), ok, f(config.min_ratio), f(config.max_ratio),
                   f(3.0 * float(config.min_background) ** 2), f(float(config.max_chroma) ** 2))
        out[sl] = ok > 0
        return out
    if b.dtype != i.dtype:
        b = b.astype(np.float32)
        i = i.astype(np.float32)
    bb = cv2.transform(cv2.multiply(b, b, dtype=cv2.CV_32F), _ONES)
    ib = cv2.transform(cv2.multiply(i, b, dtype=cv2.CV_32F), _ONES)
    ii = cv2.transform(cv2.multiply(i, i, dtype=cv2.CV_32F), _ONES)
    ok = cv2.compare(ib, cv2.multiply(bb, float(config.min_ratio)), cv2.CMP_GE)
    ok = cv2.bitwise_and(ok, cv2.compare(ib, cv2.multiply(bb, float(config.max_ratio)), cv2.CMP_LE))
    ok = cv2.bitwise_and(ok, cv2.compare(bb, 3.0 * float(config.min_background) ** 2, cv2.CMP_GE))
    resid = cv2.subtract(cv2.multiply(ii, bb), cv2.multiply(ib, ib))
    ok = cv2.bitwise_and(ok, cv2.compare(resid, cv2.multiply(cv2.multiply(bb, bb), float(config.max_chroma) ** 2),
                                         cv2.CMP_LE))
    ok = cv2.bitwise_and(ok, cv2.compare(np.ascontiguousarray(cand[sl]), 0, cv2.CMP_NE))
    out[sl] = ok > 0
    return out


_ONES = np.ones((1, 3), np.float32)
