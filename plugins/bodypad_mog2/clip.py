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

__all__ = ["ClipModeExtractor", "mode_background", "clip_background", "background_excluding"]

log = logging.getLogger(__name__)


def mode_background(stack: np.ndarray, *, tolerance: float, valid: np.ndarray | None = None,
                    chunk: int = 4096) -> tuple[np.ndarray, np.ndarray]:
    """Densest-mode background of a frame stack and its support.

    :param stack: (N, h, w, 3) uint8 frames of one static camera.
    :param tolerance: two samples agree when every channel differs by at most this (grey levels).
    :param valid: (N, h, w) bool, the samples that may be background (e.g. away
        from where the player is known to be), or None for all of them.
    :return: ``background`` (h, w, 3) float32: per pixel, the mean of the valid
        samples that agree with the valid sample most others agree with (NaN
        where no sample is valid); ``support`` (h, w) float32 in [0, 1]: the
        fraction of the valid samples in that mode (1 = never covered; 0 where none is valid).
    """
    n, h, w, c = stack.shape
    x_all = stack.reshape(n, h * w, c).astype(np.int16)
    v_all = None if valid is None else valid.reshape(n, h * w)
    out = np.empty((h * w, c), np.float32)
    support = np.empty(h * w, np.float32)
    tol = int(np.floor(tolerance))
    for s in range(0, h * w, chunk):
        x = x_all[:, s:s + chunk]
        agree = np.abs(x[:, None] - x[None]).max(axis=-1) <= tol          # (N, N, P)
        if v_all is not None:
            v = v_all[:, s:s + chunk]
            agree &= v[:, None] & v[None]
        best = agree.sum(axis=1).argmax(axis=0)                          # (P,)
        wgt = np.take_along_axis(agree, best[None, None, :], axis=0)[0]  # (N, P)
        cnt = wgt.sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            out[s:s + chunk] = (x * wgt[..., None]).sum(axis=0) / cnt[:, None]
            nv = n if v_all is None else v.sum(axis=0)
            support[s:s + chunk] = np.where(cnt > 0, cnt / np.maximum(nv, 1), 0.0)
    return out.reshape(h, w, c), support.reshape(h, w)


def background_excluding(stack: np.ndarray, exclude: np.ndarray, *, tolerance: float, min_samples: int = 3,
                         scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Background of a clip from the samples *outside* where the player is known to be.

    The densest mode of each pixel's samples not in ``exclude`` (e.g. the
    player's hull projected into the view, from a first pass); a pixel with
    fewer than ``min_samples`` such samples (the player covered it nearly
    all the time) is inpainted (OpenCV Telea) from its surroundings.

    :param stack: (N, h, w, 3) uint8 frames.
    :param exclude: (N, h, w) bool, True where the sample may be the player.
    :param scale: image size relative to 640×480 (inpainting radius scales with it).
    :return: ``background`` (h, w, 3) uint8 and ``hidden`` (h, w) bool (the inpainted pixels).
    """
    valid = ~exclude
    bg, _ = mode_background(stack, tolerance=tolerance, valid=valid)
    hidden = valid.sum(axis=0) < min_samples
    bg8 = np.clip(np.nan_to_num(bg) + 0.5, 0, 255).astype(np.uint8)
    if hidden.any():
        bg8 = cv2.inpaint(bg8, hidden.astype(np.uint8), max(3.0, 7 * scale), cv2.INPAINT_TELEA)
    return bg8, hidden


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

    def prime(self, images: Sequence[np.ndarray], exclude: Sequence[np.ndarray] | None = None) -> None:
        """Estimate the background from a sample of the clip: (h, w, 3) uint8 frames at the working size.

        ``exclude``: one bool mask per image (any size, resized) of where the
        player may be in it — e.g. the hull of a first pass projected into
        this view: the background then comes only from the samples outside
        (:func:`background_excluding`), and all given frames are used.
        """
        cfg = self.config.clip
        imgs = list(images)
        if exclude is not None:
            ex = list(exclude)
            if len(ex) != len(imgs):
                raise ValueError(f"exclude: expected one mask per image ({len(imgs)}), got {len(ex)}")
            self._estimate_excluding(imgs, ex)
        else:
            if len(imgs) > cfg.frames:
                idx = np.linspace(0, len(imgs) - 1, cfg.frames).round().astype(int)
                imgs = [imgs[i] for i in idx]
            self._estimate(imgs)
        self._primed = True
        self._buffer = []

    def _small(self, imgs: list[np.ndarray]) -> tuple[np.ndarray, tuple[int, int], tuple[int, int]]:
        cfg = self.config.clip
        h, w = imgs[0].shape[:2]
        sw, sh = max(8, int(round(w * cfg.scale))), max(8, int(round(h * cfg.scale)))
        small = np.stack([cv2.resize(im, (sw, sh), interpolation=cv2.INTER_AREA) for im in imgs])
        return small, (w, h), (sw, sh)

    def _estimate_excluding(self, imgs: list[np.ndarray], exclude: list[np.ndarray]) -> None:
        cfg = self.config.clip
        small, (w, h), (sw, sh) = self._small(imgs)
        ex = np.stack([cv2.resize(np.asarray(e, np.uint8), (sw, sh), interpolation=cv2.INTER_NEAREST) > 0
                       for e in exclude])
        bg, hidden = background_excluding(small, ex, tolerance=cfg.mode_tolerance,
                                          scale=float(np.sqrt(sw * sh / (640.0 * 480.0))))
        self._bg8 = bg if (sw, sh) == (w, h) else cv2.resize(bg, (w, h), interpolation=cv2.INTER_LINEAR)
        log.debug("clip background from %d frames outside the player (%.1f %% inpainted)",
                  len(imgs), 100.0 * hidden.mean())

    def _estimate(self, imgs: list[np.ndarray]) -> None:
        cfg = self.config.clip
        small, (w, h), (sw, sh) = self._small(imgs)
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
