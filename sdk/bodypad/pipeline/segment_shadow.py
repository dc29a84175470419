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


def shadow_mask(image: np.ndarray, background: np.ndarray, candidates: np.ndarray, config: ShadowConfig) -> np.ndarray:
    """Which foreground candidates are shadows.

    :param image: (H, W, 3) uint8 current frame.
    :param background: (H, W, 3) uint8 or float background estimate, same frame.
    :param candidates: (H, W) bool (or nonzero uint8) foreground candidates.
    :param config: thresholds (:class:`ShadowConfig`).
    :return: (H, W) bool, True where a candidate pixel is a shadow (always a
        subset of ``candidates``).
    """
    out = np.zeros(candidates.shape, bool)
    if not config.enabled:
        return out
    ys, xs = np.nonzero(candidates)
    if len(ys) == 0:
        return out
    b = background[ys, xs]
    i = image[ys, xs]
    a, chroma = shadow_scores(i, b)
    bright = np.sqrt((b.astype(np.float32) ** 2).sum(axis=1) / 3.0)
    is_shadow = (a >= config.min_ratio) & (a <= config.max_ratio) & (chroma <= config.max_chroma) & (
        bright >= config.min_background)
    out[ys[is_shadow], xs[is_shadow]] = True
    return out
