"""Silhouettes and hulls for a recording with no clean background plate (``bodypad track``).

Two passes over frames sampled from the whole recording, using only the
cameras and the images:

1. The background is estimated from the clip (``clip_mode``: each pixel's
   densest colour mode). Where the player stood most of the time, that mode
   is the player, and the masks get holes and ghosts.
2. Those masks are carved, the player's part of the hull kept
   (:func:`bodypad.pipeline.hull_clean.select_body`) and projected back into
   every view: that is where the player is in each sampled frame. The
   background is estimated again from the samples *outside* it
   (:meth:`ClipModeExtractor.prime` with ``exclude``).

Per frame, :class:`RecordingStages` then carves, keeps the player's part of
the hull and makes each mask agree with it (pixels whose rays meet none of
its voxels are dropped).
"""

from __future__ import annotations

import logging
from typing import Any, Sequence

import numpy as np

from bodypad.pipeline.hull_clean import BodySelector, consistent_masks, project_hull, select_body
from bodypad.pipeline.segment import Segmenter
from bodypad.pipeline.types import Hull

__all__ = ["RecordingSegmenter", "prime_from_clip", "RecordingStages", "recording_masks"]

log = logging.getLogger(__name__)


class RecordingSegmenter(Segmenter):
    """A :class:`Segmenter` whose clip background can be re-estimated away from where the player is."""

    def prime_excluding(self, framesets: Sequence[Sequence[np.ndarray | None]],
                        excludes: Sequence[Sequence[np.ndarray | None]]) -> int:
        """Like :meth:`Segmenter.prime`, with per frame set and camera a bool mask of where the player may be.

        Extractors whose ``prime`` takes no ``exclude`` are primed as usual.
        Returns the number of frame sets used.
        """
        per_cam: list[list[np.ndarray]] = [[] for _ in self.cameras]
        per_ex: list[list[np.ndarray]] = [[] for _ in self.cameras]
        for fs, ex in zip(framesets, excludes):
            self._check_count(fs)
            for c, (img, e) in enumerate(zip(fs, ex)):
                if img is not None:
                    per_cam[c].append(self._blur(self._to_work(c, img)))
                    per_ex[c].append(np.zeros(img.shape[:2], bool) if e is None else e)
        for c, imgs in enumerate(per_cam):
            ext = self._views[c].extractor
            if not imgs or ext is None or not hasattr(ext, "prime"):
                continue
            try:
                ext.prime(imgs, exclude=per_ex[c])
            except TypeError:
                ext.prime(imgs)
            self._views[c].background_age = 10 ** 9
        return len(framesets)


def _exclusion(body: Hull, cameras: Any, sizes: list[tuple[int, int]], margin_m: float) -> list[np.ndarray]:
    """Where the player may be in each view: the body's projection grown by ``margin_m`` (at its depth)."""
    grow = 1.0 + 2.0 * margin_m / body.voxel_m
    return project_hull(body.centres, body.voxel_m, cameras, sizes, grow=grow)


def prime_from_clip(segmenter: Segmenter, carver: Any, cameras: Any, framesets: list[Sequence[np.ndarray | None]],
                    *, passes: int = 1, margin_m: float = 0.06) -> dict[str, Any]:
    """Estimate a recording's background from ``framesets`` sampled over it (see the module doc).

    ``passes``: how many times the background is re-estimated outside the
    player's hull (0 = the plain clip background). Only a
    :class:`RecordingSegmenter` can re-estimate; another segmenter is primed once.
    Returns what was done (``frames``, ``passes``, voxels kept per pass).
    """
    segmenter.prime(framesets)
    info: dict[str, Any] = {"frames": len(framesets), "passes": 0, "body_voxels": []}
    if not isinstance(segmenter, RecordingSegmenter):
        return info
    for _ in range(passes):
        excludes, kept = [], []
        for fs in framesets:
            masks = segmenter.apply(list(fs))
            hull = carver.carve(masks)
            body, _ = select_body(hull, carver.grid.shape)
            sizes = [(im.shape[1], im.shape[0]) if im is not None else (8, 8) for im in fs]
            excludes.append(_exclusion(body, cameras, sizes, margin_m))
            kept.append(len(body))
        segmenter.prime_excluding(framesets, excludes)
        info["passes"] += 1
        info["body_voxels"].append(int(np.median(kept)) if kept else 0)
        log.info("clip background re-estimated outside the player's hull (median %d voxels kept)",
                 info["body_voxels"][-1])
    return info


class RecordingStages:
    """Per frame of a recording: masks → (the cross-view shadow check) → hull → the player's part → masks
    that agree with it.

    ``consistent``: replace each mask by its pixels inside the kept hull's projection.
    ``shadow``: a :class:`ShadowConfig` whose ``cross_view*`` settings the check uses when the call is
    given the segmenter's shadow-removed pixels (``Segmenter.last_shadow``); None = its defaults.
    """

    def __init__(self, carver: Any, cameras: Any, *, consistent: bool = True, attach_m: float = 0.15,
                 max_jump_m: float = 0.5, shadow: Any = None) -> None:
        self.carver = carver
        self.cameras = cameras
        self.consistent = consistent
        self.shadow = shadow
        self.select = BodySelector(carver.grid.shape, attach_m=attach_m, max_jump_m=max_jump_m)

    def __call__(self, masks: list[np.ndarray | None],
                 shadows: list[np.ndarray | None] | None = None) -> tuple[list[np.ndarray | None], Hull]:
        if shadows is not None:
            masks, _ = self.carver.rescue_shadows(masks, shadows, self.shadow)
        hull = self.carver.carve(masks)
        body = self.select(hull)
        if not self.consistent:
            return masks, body
        return consistent_masks(masks, body, self.cameras), body


def recording_masks(frames: Sequence[Sequence[np.ndarray]], rig: Any, ids: Sequence[int], *, segment: Any = None,
                    registry: Any = None, step: int = 4, passes: int = 1) -> tuple[list[list[np.ndarray | None]], list[Hull]]:
    """Masks and kept hulls of frames ``ids`` of a recording, as ``bodypad track`` makes them (for measuring).

    :param frames: all frame sets of the recording (one BGR image per camera).
    :param rig: its :class:`bodypad.models.camera.Rig` (adapted to the images' sizes here).
    :param segment: a :class:`SegmentConfig` (default ``SegmentConfig.for_recording()``, ``clip_mode``).
    :param step: the background is estimated from every ``step``-th frame set, re-estimated
        ``passes`` times outside the player's hull.
    :return: per frame of ``ids`` the masks (agreeing with the kept hull) and the kept hull.
    """
    from bodypad.camera import CameraGroup
    from bodypad.io.rigfile import adapt_rig
    from bodypad.models.config.carve import CarveConfig
    from bodypad.models.config.segment import SegmentConfig
    from bodypad.pipeline.carve import Carver, default_grid

    rig = adapt_rig(rig, [(f.shape[1], f.shape[0]) for f in frames[0]])
    cams = CameraGroup.from_rig(rig)
    carver = Carver(cams, default_grid(rig, CarveConfig()), CarveConfig())
    seg = RecordingSegmenter(rig, segment if segment is not None else SegmentConfig.for_recording(), registry)
    prime_from_clip(seg, carver, cams, list(frames[::step]), passes=passes)
    stages = RecordingStages(carver, cams, shadow=seg.config.shadow)
    masks, hulls = [], []
    for i in ids:
        m = seg.apply(list(frames[i]))
        m, body = stages(m, [seg.last_shadow(c) for c in range(len(m))])
        masks.append(m)
        hulls.append(body)
    return masks, hulls
