"""Cleanup and region merging (METHOD §2): many foreground blobs → one player mask.

The paper merges foreground regions by horizontal overlap, X-distance
between regions and the summed area of the merged regions. Here: drop
specks; the largest region seeds the player; any other region joins when its
x-range overlaps the player's (or lies within ``max_x_gap_px`` of it) and its
y-range is near (``max_y_gap_px``; only ``max_gap_below_px`` below the feet), while the summed area stays within ``max_merged_area_frac``
of the seed; repeat until nothing joins. What is left (a second person far
away, a reflection across the room) is dropped. Small enclosed holes are
filled; large ones (between arm and torso) are kept.

Continuity (issue 11, two people): one view cannot tell which of two people
is the player — the nearer one to the camera is the larger region. So a
region that could seed on its own (``seed_min_area_px2``) and *continues* the
previous frame's player mask (at least ``CONTINUE_FRACTION`` of its pixels were
in it) seeds a group of its own as well, with its own merging; the 3D
selection (:mod:`bodypad.pipeline.select`) decides between the people. Without
it, two people who had merged in a view split as one walks away, the larger
(the one walking out, nearer the camera) seeds, and the player standing still
vanishes from that view.

All functions take (H, W) uint8 masks (0 / 255) or bool and a ``scale`` that
converts the config's 640×480 pixel sizes to this image's (lengths ×scale,
areas ×scale²).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from bodypad.models.config.segment import RegionConfig

__all__ = ["Region", "clean", "regions", "merge_regions", "continuing", "fill_small_holes", "player_mask",
           "image_scale", "CONTINUE_FRACTION"]

CONTINUE_FRACTION = 0.5
"""A region continues the previous player mask when at least this fraction of its pixels were in it (a person
moves far less than half their width between frames)."""


def image_scale(width: int, height: int) -> float:
    """Size of this image relative to 640×480 (square root of the pixel-count ratio)."""
    return float(np.sqrt(width * height / (640.0 * 480.0)))


@dataclass(frozen=True)
class Region:
    """One connected foreground region: label, box (x0, y0, x1, y1) exclusive ends, area px²."""

    label: int
    x0: int
    y0: int
    x1: int
    y1: int
    area: int


def _kernel(d: float) -> np.ndarray | None:
    k = int(round(d))
    if k <= 1:
        return None
    k |= 1  # odd, centred: an even kernel shifts the mask by a pixel
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))


def clean(mask: np.ndarray, config: RegionConfig, scale: float = 1.0) -> np.ndarray:
    """Opening (speckle) then closing (cracks). (H, W) uint8 0/255 → same."""
    m = mask if mask.dtype == np.uint8 else mask.astype(np.uint8) * 255
    k = _kernel(config.open_px * scale)
    if k is not None:
        m = cv2.morphologyEx(m, cv2.MORPH_OPEN, k)
    k = _kernel(config.close_px * scale)
    if k is not None:
        m = cv2.morphologyEx(m, cv2.MORPH_CLOSE, k)
    return m


def regions(mask: np.ndarray, *, min_area: float = 0.0) -> tuple[np.ndarray, list[Region]]:
    """8-connected regions of a mask: (labels (H, W) int32, regions of at least ``min_area`` px², largest first)."""
    labels, out, _ = _regions(mask, min_area)
    return labels, out


def _regions(mask: np.ndarray, min_area: float) -> tuple[np.ndarray, list[Region], int]:
    """:func:`regions` and the largest label (``labels.max()``, without a pass over the labels)."""
    m = mask if mask.dtype == np.uint8 else mask.astype(np.uint8)
    # Grana's block-based algorithm (BBDT): the same labels and stats as OpenCV's default (Spaghetti) for
    # 8-connectivity, and with stats about 2.3x faster on the segmenter's crops (OpenCV 4.14 and 5.1).
    n, labels, stats, _ = cv2.connectedComponentsWithStatsWithAlgorithm(m, 8, cv2.CV_32S, cv2.CCL_GRANA)
    out = [Region(i, int(s[0]), int(s[1]), int(s[0] + s[2]), int(s[1] + s[3]), int(s[4]))
           for i, s in enumerate(stats) if i > 0 and s[4] >= min_area]
    out.sort(key=lambda r: -r.area)
    return labels, out, n - 1


def _gap(a0: int, a1: int, b0: int, b1: int) -> int:
    """Distance between intervals [a0, a1) and [b0, b1); 0 when they overlap."""
    return max(0, max(a0, b0) - min(a1, b1))


def _overlap(a0: int, a1: int, b0: int, b1: int) -> int:
    return max(0, min(a1, b1) - max(a0, b0))


def merge_regions(found: list[Region], config: RegionConfig, scale: float = 1.0, *,
                  also: frozenset[int] | set[int] = frozenset()) -> list[Region]:
    """The regions that make up the player, by the paper's merging criteria.

    :param found: regions, largest first (from :func:`regions`).
    :param also: labels of further regions that seed a group of their own
        (e.g. those :func:`continuing` the previous mask), if large enough to
        seed; each group merges its pieces as the largest region's does.
    :return: the merged regions (seeds first, then pieces, group by group);
        empty when the largest region is smaller than ``seed_min_area_px2``.
    """
    min_seed = config.seed_min_area_px2 * scale * scale
    if not found or found[0].area < min_seed:
        return []
    seeds = [found[0]] + [r for r in found[1:] if r.label in also and r.area >= min_seed]
    rest = [r for r in found if r not in seeds]
    kept: list[Region] = []
    for seed in seeds:
        kept.append(seed)
        kept.extend(_grow(seed, rest, config, scale))
    return kept


def _grow(seed: Region, rest: list[Region], config: RegionConfig, scale: float) -> list[Region]:
    """The pieces of ``rest`` that join ``seed`` (removed from ``rest``), repeated until nothing joins."""
    x0, y0, x1, y1 = seed.x0, seed.y0, seed.x1, seed.y1
    total = seed.area
    limit = config.max_merged_area_frac * seed.area
    max_x = config.max_x_gap_px * scale
    max_y = config.max_y_gap_px * scale
    max_below = config.max_gap_below_px * scale
    kept: list[Region] = []
    changed = True
    while changed and rest:
        changed = False
        for r in list(rest):
            w = max(r.x1 - r.x0, 1)
            overlaps = _overlap(x0, x1, r.x0, r.x1) >= config.overlap_frac * w
            near_x = _gap(x0, x1, r.x0, r.x1) <= max_x
            near_y = _gap(y0, y1, r.y0, r.y1) <= (max_below if r.y0 >= y1 else max_y)
            if (overlaps or near_x) and near_y and total + r.area <= limit:
                kept.append(r)
                rest.remove(r)
                total += r.area
                x0, y0, x1, y1 = min(x0, r.x0), min(y0, r.y0), max(x1, r.x1), max(y1, r.y1)
                changed = True
    return kept


def continuing(labels: np.ndarray, found: list[Region], previous: np.ndarray | None,
               fraction: float = CONTINUE_FRACTION, *, top: int | None = None) -> set[int]:
    """Labels of the regions at least ``fraction`` of whose pixels are set in ``previous``.

    :param labels: (H, W) int32 from :func:`regions`.
    :param previous: (H, W) uint8 / bool, the previous frame's player mask over the same pixels, or None.
    :param top: ``labels.max()`` when the caller knows it.
    """
    if previous is None or len(found) < 2:
        return set()
    on = labels[previous > 0]
    if on.size == 0:
        return set()
    hits = np.bincount(on.ravel(), minlength=(int(labels.max()) if top is None else top) + 1)
    return {r.label for r in found[1:] if hits[r.label] >= fraction * r.area}


def fill_small_holes(mask: np.ndarray, max_area: float) -> np.ndarray:
    """Fill enclosed background holes smaller than ``max_area`` px². (H, W) uint8 0/255 → same."""
    if max_area <= 0:
        return mask
    # Enclosed holes lie inside the foreground's bounding box: work on that crop only (speed).
    x, y, bw, bh = cv2.boundingRect(mask)   # the nonzero pixels' rectangle (a uint8 image: no point list)
    if bw == 0:
        return mask
    if bw < mask.shape[1] or bh < mask.shape[0]:
        x0, y0 = max(0, x - 1), max(0, y - 1)
        x1, y1 = min(mask.shape[1], x + bw + 1), min(mask.shape[0], y + bh + 1)
        out = mask.copy()
        out[y0:y1, x0:x1] = _fill_holes_full(mask[y0:y1, x0:x1], max_area)
        return out
    return _fill_holes_full(mask, max_area)


def _fill_holes_full(mask: np.ndarray, max_area: float) -> np.ndarray:
    # Holes are the inner contours of the (8-connected) foreground, i.e. the 4-connected background
    # components that do not reach the border; each small one's pixels are counted exactly by drawing
    # it into its own box (findContours is ~10× cheaper than labelling the whole background).
    contours, hierarchy = cv2.findContours(mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE)
    if hierarchy is None:
        return mask
    out = None
    for cnt, (_, _, _, parent) in zip(contours, hierarchy[0]):
        if parent < 0 or cv2.contourArea(cnt) > 2.0 * max_area + 4.0 * len(cnt) + 16.0:
            continue  # an outer boundary, or a hole far too big (the polygon runs through the ring pixels)
        x, y, w, h = cv2.boundingRect(cnt)
        box = np.zeros((h, w), np.uint8)
        cv2.drawContours(box, [cnt], -1, 255, thickness=-1, offset=(-x, -y))
        src = mask[y:y + h, x:x + w]
        hole = cv2.bitwise_and(box, cv2.bitwise_not(src))
        if cv2.countNonZero(hole) < max_area:
            if out is None:
                out = mask.copy()
            out[y:y + h, x:x + w] |= hole
    return mask if out is None else out


def player_mask(mask: np.ndarray, config: RegionConfig, scale: float = 1.0, *, cleaned: bool = False,
                previous: np.ndarray | None = None) -> np.ndarray:
    """Cleanup, region merging and hole filling: (H, W) uint8 candidates → (H, W) uint8 0/255 player mask.

    :param previous: the previous frame's player mask over the same pixels (uint8 / bool), or None: regions
        continuing it seed too (module doc, continuity).
    """
    m = mask if cleaned else clean(mask, config, scale)
    labels, found, top = _regions(m, config.min_area_px2 * scale * scale)
    kept = merge_regions(found, config, scale, also=continuing(labels, found, previous, top=top))
    if not kept:
        return np.zeros_like(m)
    if len(kept) == len(found) and len(found) == top:
        out = m
    else:
        lut = np.zeros(top + 1, np.uint8)
        for r in kept:
            lut[r.label] = 255
        out = lut.take(labels)   # = lut[labels], ~2.4x cheaper
    out = fill_small_holes(out, config.fill_holes_px2 * scale * scale)
    g = int(round(abs(config.grow_px)))  # pixels of this image, unscaled: the rim it fixes is one pixel at any size
    if g >= 1:
        k = cv2.getStructuringElement(cv2.MORPH_CROSS if g == 1 else cv2.MORPH_ELLIPSE, (2 * g + 1, 2 * g + 1))
        out = cv2.dilate(out, k) if config.grow_px > 0 else cv2.erode(out, k)
    return out
