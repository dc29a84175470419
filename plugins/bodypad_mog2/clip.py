"""``clip_mode``: foreground without a clean background plate, the background estimated from the clip.

For each pixel, among N sampled frames, the background is the colour that
most samples agree with (every channel within ``mode_tolerance``): the
densest mode, not the median. A still background gives a tight cluster of
samples; a moving person gives scattered ones, so the mode is the
background wherever the person uncovered the pixel in a fair share of the
frames. Where the player stood nearly all the time (the torso of someone
balancing in place) the mode is the player: those pixels are found as
"visited" (the mode holds few samples) with a mode unlike the background
inpainted from the unvisited surroundings, and get that inpainted
background instead (:func:`clip_background`).

Use :meth:`ClipModeExtractor.prime` with frames sampled over the whole
recording (``Segmenter.prime``); without it the extractor bootstraps from
the first frames it sees (re-estimating at 8, 16, 32, … frames).
"""

from __future__ import annotations

import logging
from typing import Sequence

import cv2
import numpy as np

from bodypad.camera import Camera
from bodypad.models.config.segment import SegmentConfig
from bodypad.pipeline.segment_regions import fill_small_holes, image_scale

__all__ = ["ClipModeExtractor", "mode_background", "clip_background"]

log = logging.getLogger(__name__)


def mode_background(stack: np.ndarray, *, tolerance: float, chunk: int = 4096) -> tuple[np.ndarray, np.ndarray]:
    """Densest-mode background of a frame stack and its support.

    :param stack: (N, h, w, 3) uint8 frames of one static camera.
    :param tolerance: two samples agree when every channel differs by at most this (grey levels).
    :return: ``background`` (h, w, 3) float32: per pixel, the mean of the samples
        that agree with the sample most others agree with; ``support`` (h, w)
        float32 in [0, 1]: the fraction of samples in that mode (1 = never covered).
    """
    n, h, w, c = stack.shape
    x_all = stack.reshape(n, h * w, c).astype(np.int16)
    out = np.empty((h * w, c), np.float32)
    support = np.empty(h * w, np.float32)
    tol = int(np.floor(tolerance))
    for s in range(0, h * w, chunk):
        x = x_all[:, s:s + chunk]
        agree = np.abs(x[:, None] - x[None]).max(axis=-1) <= tol          # (N, N, P)
        best = agree.sum(axis=1).argmax(axis=0)                          # (P,)
        wgt = np.take_along_axis(agree, best[None, None, :], axis=0)[0]  # (N, P)
        cnt = wgt.sum(axis=0)
        out[s:s + chunk] = (x * wgt[..., None]).sum(axis=0) / cnt[:, None]
        support[s:s + chunk] = cnt / n
    return out.reshape(h, w, c), support.reshape(h, w)


def clip_background(stack: np.ndarray, *, tolerance: float, support: float, threshold: float,
                    scale: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Background of a clip with no clean plate, and where the player hides it.

    1. Densest mode per pixel (:func:`mode_background`).
    2. The *visited* region: pixels whose mode holds less than ``support`` of
       the samples (something moved there).
    3. Inside it, a mode that differs by more than ``threshold`` from the
       background inpainted from the unvisited surroundings is taken to be the
       player (who stood there most of the time): there the background is the
       inpainted one.

    :param stack: (N, h, w, 3) uint8 frames.
    :param scale: image size relative to 640×480 (morphology sizes scale with it).
    :return: ``background`` (h, w, 3) uint8, ``visited`` (h, w) bool, ``hidden``
        (h, w) bool (pixels whose background was inpainted).
    """
    bg, sup = mode_background(stack, tolerance=tolerance)
    bg8 = np.clip(bg + 0.5, 0, 255).astype(np.uint8)
    visited = (sup < support).astype(np.uint8)
    visited = cv2.morphologyEx(visited, cv2.MORPH_OPEN, _disc(3 * scale))
    visited = cv2.dilate(visited, _disc(7 * scale))
    if not visited.any():
        z = np.zeros(visited.shape, bool)
        return bg8, z, z
    inpainted = cv2.inpaint(bg8, visited, max(3.0, 7 * scale), cv2.INPAINT_TELEA)
    hidden = (visited > 0) & (cv2.absdiff(bg8, inpainted).max(axis=2) > threshold)
    hidden = cv2.morphologyEx(hidden.astype(np.uint8), cv2.MORPH_OPEN, _disc(5 * scale)) > 0
    out = np.where(hidden[..., None], inpainted, bg8)
    return out, visited > 0, hidden


def _disc(d: float) -> np.ndarray:
    k = max(1, int(round(d))) | 1
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))


class ClipModeExtractor:
    """Foreground = colour far from the clip's densest-mode background (one camera).

    The model does not adapt per frame (``learning_rate`` is ignored): a
    recording is short and its background is what the clip shows.
    """

    learns = False  # ignores learning rates: the segmenter does no selective update for it

    def __init__(self, camera: Camera | None, config: SegmentConfig) -> None:
        self.camera = camera
        self.config = config
        self.reset()

    def reset(self) -> None:
        self._bg8: np.ndarray | None = None
        self._buffer: list[np.ndarray] = []
        self._primed = False
        self._next_estimate = 8

    def prime(self, images: Sequence[np.ndarray]) -> None:
        """Estimate the background from a sample of the clip: (h, w, 3) uint8 frames at the working size."""
        cfg = self.config.clip
        imgs = list(images)
        if len(imgs) > cfg.frames:
            idx = np.linspace(0, len(imgs) - 1, cfg.frames).round().astype(int)
            imgs = [imgs[i] for i in idx]
        self._estimate(imgs)
        self._primed = True
        self._buffer = []

    def _estimate(self, imgs: list[np.ndarray]) -> None:
        cfg = self.config.clip
        h, w = imgs[0].shape[:2]
        sw, sh = max(8, int(round(w * cfg.scale))), max(8, int(round(h * cfg.scale)))
        small = np.stack([cv2.resize(im, (sw, sh), interpolation=cv2.INTER_AREA) for im in imgs])
        bg, _, _ = clip_background(small, tolerance=cfg.mode_tolerance, support=cfg.support,
                                   threshold=cfg.threshold, scale=float(np.sqrt(sw * sh / (640.0 * 480.0))))
        self._bg8 = bg if (sw, sh) == (w, h) else cv2.resize(bg, (w, h), interpolation=cv2.INTER_LINEAR)
        log.debug("clip background estimated from %d frames at %dx%d", len(imgs), sw, sh)

    def apply(self, image: np.ndarray, *, learning_rate: float = 0.0) -> np.ndarray:
        """(h, w, 3) uint8 → (h, w) uint8 0/255: largest channel difference from the background over the threshold."""
        if not self._primed and len(self._buffer) < self.config.clip.frames:
            self._buffer.append(image.copy())
            if len(self._buffer) >= self._next_estimate or len(self._buffer) == self.config.clip.frames:
                self._estimate(self._buffer)
                self._next_estimate *= 2
        if self._bg8 is None:
            return np.zeros(image.shape[:2], np.uint8)
        cfg = self.config.clip
        diff = cv2.absdiff(image, self._bg8).max(axis=2)
        fg = np.where(diff > cfg.threshold, np.uint8(255), np.uint8(0))
        # The player often matches an imperfect background in patches (dark shorts over a dark inpainted
        # floor): close the cracks and fill what the silhouette encloses, before the segmenter's cleanup.
        scale = image_scale(image.shape[1], image.shape[0])
        k = _disc(cfg.close_px * scale)
        fg = cv2.morphologyEx(fg, cv2.MORPH_CLOSE, k) if cfg.close_px > 1 else fg
        return fill_small_holes(fg, cfg.fill_holes_px2 * scale * scale)

    def background(self) -> np.ndarray | None:
        return self._bg8
