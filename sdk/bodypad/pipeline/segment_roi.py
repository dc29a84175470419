"""Region-of-interest geometry for the silhouette stage: boxes around the player, on the model's tile grid.

Boxes are ``(x0, y0, x1, y1)`` integer pixels of the working image, ends
exclusive.

>>> roi_box((100, 50, 160, 300), 40, 48, (640, 480), 0.6)
(48, 0, 240, 384)
>>> import numpy as np
>>> m = np.zeros((10, 10), np.uint8); m[2:5, 3:9] = 255
>>> bounding_box(m, (100, 200))
(103, 202, 109, 205)
>>> touches_inner_edge(m, (0, 0, 10, 10), (640, 480), 2)   # the crop's right edge is inside the image
True
"""

from __future__ import annotations

import math

import cv2
import numpy as np

__all__ = ["Box", "grow_box", "roi_box", "bounding_box", "touches_inner_edge", "active_tiles", "near_inactive"]

Box = tuple[int, int, int, int]


def grow_box(box: Box, pad: float, size: tuple[int, int]) -> Box:
    """``box`` grown by ``pad`` px on every side, clipped to an image of ``size`` (w, h)."""
    p = int(math.ceil(pad))
    w, h = size
    return max(0, box[0] - p), max(0, box[1] - p), min(w, box[2] + p), min(h, box[3] + p)


def roi_box(box: Box, pad: float, tile: int, size: tuple[int, int], max_frac: float) -> Box | None:
    """The region to work in: ``box`` grown by ``pad``, rounded out to the ``tile`` grid, clipped.

    :return: the region, or None when it would cover more than ``max_frac`` of
        the image (the whole frame is as cheap then) or is empty.
    """
    w, h = size
    x0, y0, x1, y1 = grow_box(box, pad, size)
    if x1 <= x0 or y1 <= y0:
        return None
    x0, y0 = (x0 // tile) * tile, (y0 // tile) * tile
    x1, y1 = min(w, -(-x1 // tile) * tile), min(h, -(-y1 // tile) * tile)
    if (x1 - x0) * (y1 - y0) > max_frac * w * h:
        return None
    return x0, y0, x1, y1


def bounding_box(mask: np.ndarray, origin: tuple[int, int] = (0, 0)) -> Box | None:
    """Bounding box of a mask's nonzero pixels, shifted by ``origin`` (x, y); None when empty."""
    # boundingRect of a uint8 image is its nonzero pixels' rectangle (no point list: ~300x cheaper than
    # findNonZero + boundingRect on a full mask, the same rectangle)
    x, y, bw, bh = cv2.boundingRect(mask if mask.dtype == np.uint8 else mask.view(np.uint8))
    if bw == 0:
        return None
    return origin[0] + x, origin[1] + y, origin[0] + x + bw, origin[1] + y + bh


def touches_inner_edge(mask: np.ndarray, box: Box, size: tuple[int, int], edge: float) -> bool:
    """Whether ``mask`` (the crop ``box`` of an image of ``size``) has pixels within ``edge`` px of a
    crop border that is not also the image's border (there the crop may have cut the player off)."""
    e = max(1, int(math.ceil(edge)))
    x0, y0, x1, y1 = box
    w, h = size
    return bool((x0 > 0 and mask[:, :e].any()) or (y0 > 0 and mask[:e].any())
                or (x1 < w and mask[:, -e:].any()) or (y1 < h and mask[-e:].any()))


def active_tiles(last: np.ndarray | None, box: Box | None, hint: Box | None, pad: float, tile: int,
                 size: tuple[int, int], max_frac: float) -> tuple[Box, np.ndarray] | None:
    """The tiles to work on: those within ``pad`` px (a square neighbourhood) of a pixel of the last
    mask, and those meeting the ``hint`` box grown by ``pad``.

    :param last: (h, w) uint8 last player mask of the whole working image (or None).
    :param box: its bounding box (None: no last mask).
    :param hint: a box where the player is expected (e.g. the projected hull), or None.
    :return: ``(region, active)``: the region (on the tile grid) bounding the
        active tiles, and a (rows, cols) bool over its tiles; None when there
        is nothing to look at or the active tiles cover more than ``max_frac`` of the image.
    """
    w, h = size
    boxes = [b for b in (box if last is not None else None, hint) if b is not None]
    if not boxes:
        return None
    union = (min(b[0] for b in boxes), min(b[1] for b in boxes), max(b[2] for b in boxes), max(b[3] for b in boxes))
    reg = roi_box(union, pad, tile, size, 1.0)
    if reg is None:
        return None
    x0, y0, x1, y1 = reg
    rows, cols = -(-(y1 - y0) // tile), -(-(x1 - x0) // tile)
    act = np.zeros((rows, cols), bool)
    p = int(math.ceil(pad))
    if last is not None and box is not None:
        ii = cv2.integral(last[y0:y1, x0:x1])                  # (hh + 1, ww + 1) sums of the mask
        hh, ww = y1 - y0, x1 - x0
        r = np.arange(rows) * tile
        q = np.arange(cols) * tile
        ya, yb = np.clip(r - p, 0, hh), np.clip(r + tile + p, 0, hh)
        xa, xb = np.clip(q - p, 0, ww), np.clip(q + tile + p, 0, ww)
        s = ii[yb][:, xb] - ii[ya][:, xb] - ii[yb][:, xa] + ii[ya][:, xa]
        act |= s > 0
    if hint is not None:
        gx0, gy0, gx1, gy1 = grow_box(hint, pad, size)
        ra, rb = max(0, (gy0 - y0) // tile), min(rows, -(-(gy1 - y0) // tile))
        qa, qb = max(0, (gx0 - x0) // tile), min(cols, -(-(gx1 - x0) // tile))
        act[ra:rb, qa:qb] = True
    if not act.any():
        return None
    rr, qq = np.nonzero(act.any(axis=1))[0], np.nonzero(act.any(axis=0))[0]
    act = act[rr[0]:rr[-1] + 1, qq[0]:qq[-1] + 1]
    reg = (x0 + qq[0] * tile, y0 + rr[0] * tile, min(w, x0 + (qq[-1] + 1) * tile), min(h, y0 + (rr[-1] + 1) * tile))
    if int(act.sum()) * tile * tile > max_frac * w * h:
        return None
    return reg, act


def near_inactive(mask: np.ndarray, region: Box, active: np.ndarray, tile: int, size: tuple[int, int],
                  edge: float) -> bool:
    """Whether the mask (the crop ``region``) comes within ``edge`` px of a part of the image that was not
    looked at: the region's border inside the image, or one of its inactive tiles."""
    if touches_inner_edge(mask, region, size, edge):
        return True
    if active.all():
        return False
    h, w = mask.shape
    e = max(1, int(math.ceil(edge)))
    off = cv2.resize((~active).astype(np.uint8), (active.shape[1] * tile, active.shape[0] * tile),
                     interpolation=cv2.INTER_NEAREST)[:h, :w]
    near = cv2.dilate(off, cv2.getStructuringElement(cv2.MORPH_RECT, (2 * e + 1, 2 * e + 1)))
    return cv2.countNonZero(cv2.bitwise_and(near, mask)) > 0
