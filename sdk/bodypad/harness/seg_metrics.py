"""Silhouette metrics: pure functions ``bodypad eval`` and ``bodypad bench`` call.

Synthetic world (per view, against the truth):
- ``iou``: |mask ∧ true| / |mask ∨ true|, over views where the player is in view;
- ``shadow_fraction``: true-shadow pixels labelled foreground (and not player),
  as a fraction of the true player area;
- ``lost_parts``: body parts (the truth's part labels) visible in a view but
  (almost) absent from its mask — one lost part in one view carves it away.

Real clip (no true masks): ``joint_hits`` (reference joints that fall inside
the mask) and ``body_area`` (the area of the reference skeleton's projected
body, capsules of given radii), for the "joints inside, area within 2.5×"
criterion.
"""

from __future__ import annotations

import time
from typing import Any, Callable, Sequence

import cv2
import numpy as np

__all__ = ["iou", "shadow_fraction", "lost_parts", "frame_scores", "iou_views", "summarise", "in_frame", "body_mask",
           "joint_hits", "body_area", "bench_segment", "MIN_VIEW_PX", "LOST_BELOW"]

#: A view counts as "player in view" when the true mask has at least this many pixels.
MIN_VIEW_PX = 200
#: A part visible with at least this many pixels in a view is checked for loss.
MIN_PART_PX = 30
#: A part is lost when less than this fraction of its visible pixels is in the mask.
LOST_BELOW = 0.1


def iou(mask: np.ndarray, truth: np.ndarray) -> float:
    """Intersection over union of two (H, W) bool masks (1.0 when both are empty)."""
    union = np.count_nonzero(mask | truth)
    if union == 0:
        return 1.0
    return float(np.count_nonzero(mask & truth) / union)


def shadow_fraction(mask: np.ndarray, shadow: np.ndarray, truth: np.ndarray) -> float:
    """Shadow pixels (not player) labelled foreground, over the true player area. (H, W) bool each."""
    area = np.count_nonzero(truth)
    if area == 0:
        return 0.0
    return float(np.count_nonzero(mask & shadow & ~truth) / area)


def lost_parts(mask: np.ndarray, part_labels: np.ndarray, *, min_px: int = MIN_PART_PX,
               lost_below: float = LOST_BELOW) -> list[int]:
    """Labels of body parts visible in this view (≥ ``min_px`` pixels) with less than ``lost_below`` of them in the mask.

    :param mask: (H, W) bool segmentation.
    :param part_labels: (H, W) int8 true part label per pixel, -1 = background.
    """
    lab = part_labels.astype(np.int16).ravel() + 1
    n = int(lab.max(initial=0)) + 1
    total = np.bincount(lab, minlength=n)
    inside = np.bincount(lab, weights=mask.ravel().astype(np.float64), minlength=n)
    out = []
    for k in range(1, n):
        if total[k] >= min_px and inside[k] < lost_below * total[k]:
            out.append(k - 1)
    return out


def frame_scores(masks: Sequence[np.ndarray | None], truth: Any) -> dict[str, Any]:
    """Scores of one frame set against the synthetic truth.

    :param masks: per view (H, W) bool or None (camera absent).
    :param truth: a ``bodypad.synthetic.Truth`` (player_masks, shadow_masks, part_labels per view).
    :return: ``{"iou": [per view in view], "shadow": [...], "lost": [[labels] per view in view],
        "views": [view indices scored]}``.
    """
    out: dict[str, Any] = {"iou": [], "shadow": [], "lost": [], "views": []}
    dark = tuple(getattr(truth, "camera_dark", ()) or ())
    for v, m in enumerate(masks):
        true = truth.player_masks[v]
        if np.count_nonzero(true) < MIN_VIEW_PX or (v < len(dark) and dark[v]):
            continue
        mm = np.zeros_like(true) if m is None else m
        out["views"].append(v)
        out["iou"].append(iou(mm, true))
        out["shadow"].append(shadow_fraction(mm, truth.shadow_masks[v], true))
        labels = truth.part_labels[v] if truth.part_labels else None
        out["lost"].append([] if labels is None else lost_parts(mm, labels))
    return out


def _limb_labels() -> set[int]:
    """Part labels of arms and legs (hands and feet included) in the synthetic world's PART_NAMES."""
    from bodypad.synthetic.actor import PART_NAMES

    return {i for i, n in enumerate(PART_NAMES) if n.endswith(("_arm", "_leg", "_hand", "_foot"))}


def iou_views(masks: Sequence[np.ndarray | None], truth: Any) -> float:
    """Mean IoU of one frame set over the views with the player in view (NaN when none)."""
    ious = frame_scores(masks, truth)["iou"]
    return float(np.mean(ious)) if ious else float("nan")


def summarise(scores: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Eval keys over many frames' :func:`frame_scores`.

    ``segmentation_iou``: mean IoU over (frame, view) pairs with the player in
    view; ``segmentation_iou_min``; ``segmentation_shadow_fraction``: mean shadow
    fraction; ``segmentation_lost_part_views``: (frame, view) pairs with a part lost
    (hair included); ``segmentation_lost_limb_views``: those where an arm or leg part is lost;
    ``segmentation_views``: pairs scored.
    """
    ious = [x for s in scores for x in s["iou"]]
    shadows = [x for s in scores for x in s["shadow"]]
    lost = [x for s in scores for x in s["lost"]]
    if not ious:
        return {"segmentation_views": 0}
    limbs = _limb_labels()
    return {
        "segmentation_lost_limb_views": int(sum(1 for x in lost if set(x) & limbs)),
        "segmentation_iou": float(np.mean(ious)),
        "segmentation_iou_min": float(np.min(ious)),
        "segmentation_shadow_fraction": float(np.mean(shadows)),
        "segmentation_lost_part_views": int(sum(1 for x in lost if x)),
        "segmentation_views": len(ious),
    }


def joint_hits(mask: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Which projected points fall inside a mask.

    :param mask: (H, W) bool.
    :param uv: (N, 2) pixels (NaN = not projected).
    :return: (N,) bool; points off the image (or NaN) are False. Use
        :func:`in_frame` to leave them out of a count.
    """
    h, w = mask.shape
    out = np.zeros(len(uv), bool)
    ok = np.isfinite(uv).all(axis=1)
    iu = np.round(np.nan_to_num(uv[:, 0])).astype(int)
    iv = np.round(np.nan_to_num(uv[:, 1])).astype(int)
    ok &= (iu >= 0) & (iu < w) & (iv >= 0) & (iv < h)
    out[ok] = mask[iv[ok], iu[ok]]
    return out


def in_frame(uv: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(N,) bool: finite pixels on a (width, height) image."""
    w, h = size
    with np.errstate(invalid="ignore"):
        return np.isfinite(uv).all(axis=1) & (uv[:, 0] >= 0) & (uv[:, 0] < w - 0.5) & (uv[:, 1] >= 0) & (uv[:, 1] < h - 0.5)


def body_mask(size: tuple[int, int], segments: Sequence[tuple[np.ndarray, np.ndarray, float, float]]) -> np.ndarray:
    """A projected stick body: (H, W) bool union of 2D capsules.

    :param size: (width, height) pixels.
    :param segments: (a (2,), b (2,), radius at a px, radius at b px) per bone;
        a point is a bone with a == b.
    """
    w, h = size
    img = np.zeros((h, w), np.uint8)
    for a, b, ra, rb in segments:
        if not (np.isfinite(a).all() and np.isfinite(b).all()):
            continue
        r = max(1, int(round(0.5 * (ra + rb))))
        pa = tuple(int(round(x)) for x in a)
        pb = tuple(int(round(x)) for x in b)
        cv2.line(img, pa, pb, 255, thickness=2 * r, lineType=cv2.LINE_8)
        cv2.circle(img, pa, max(1, int(round(ra))), 255, -1)
        cv2.circle(img, pb, max(1, int(round(rb))), 255, -1)
    return img > 0


def body_area(size: tuple[int, int], segments: Sequence[tuple[np.ndarray, np.ndarray, float, float]]) -> int:
    """Pixel area of :func:`body_mask`."""
    return int(np.count_nonzero(body_mask(size, segments)))


def bench_segment(make_segmenter: Callable[[], Any], frames: Sequence[Sequence[np.ndarray]], *,
                  warmup: int = 5, repeat: int = 1) -> dict[str, float]:
    """Median milliseconds per view of ``Segmenter.apply`` on given frame sets.

    :param make_segmenter: builds a fresh :class:`bodypad.pipeline.segment.Segmenter`.
    :param frames: frame sets (lists of (H, W, 3) uint8 views), played in order
        (``warmup`` first frames learn the background and are not timed).
    :return: ``{"segment_ms_per_view": median ms per view, "segment_ms_per_set": median ms per set,
        "views": views per set, "pixels": H·W of the first view}``.
    """
    seg = make_segmenter()
    ts = []
    for _ in range(repeat):
        for i, fs in enumerate(frames):
            t0 = time.perf_counter()
            seg.apply(list(fs))
            if i >= warmup:
                ts.append(time.perf_counter() - t0)
    n = len(frames[0])
    med = float(np.median(ts)) * 1e3 if ts else float("nan")
    h, w = frames[0][0].shape[:2]
    return {"segment_ms_per_set": med, "segment_ms_per_view": med / n, "views": n, "pixels": h * w}
