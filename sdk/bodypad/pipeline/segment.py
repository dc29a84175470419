"""Silhouettes (METHOD §2): camera images → one boolean player mask per view.

Per camera a :class:`ForegroundExtractor` (made by a plugin's foreground
factory, chosen by ``SegmentConfig.method``) proposes foreground pixels; the
:class:`Segmenter` then removes shadows (a shadow keeps the background's
chromaticity at lower brightness), cleans up, merges regions into the player
and drops distractors.

Lifecycle of the background model: the first ``learn_frames`` frames (the
empty scene) are learnt quickly; after that the model adapts slowly
(``adapt_rate``), and only every ``update_every`` frames from a copy of the
frame in which the player's surroundings are replaced by the background
(a selective update: detection runs with learning off), so a player
standing still is never absorbed.
:meth:`Segmenter.freeze` stops learning altogether; :meth:`Segmenter.relearn`
starts over (a game's "step out of view" moment). A sudden global lighting
change is compensated by a per-channel gain measured on the background, and
a view whose foreground still floods the frame relearns quickly.

Large images are processed at a working size of at most
``max_work_pixels`` (times ``model_scale``) and the masks are upsampled back
to the image's own size.

Example
-------
>>> seg = Segmenter(rig, SegmentConfig())            # doctest: +SKIP
>>> masks = seg.apply(images)                        # doctest: +SKIP
>>> masks[0].shape, masks[0].dtype                   # doctest: +SKIP
((480, 640), dtype('bool'))
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Any, Iterable, Protocol, Sequence, runtime_checkable

import cv2
import numpy as np

from bodypad.camera import Camera
from bodypad.errors import BodypadInputError
from bodypad.models.camera import Rig
from bodypad.models.config.segment import SegmentConfig
from bodypad.pipeline.segment_regions import image_scale, player_mask
from bodypad.pipeline.segment_shadow import shadow_mask

__all__ = ["ForegroundExtractor", "Segmenter", "work_size", "estimate_gain"]

log = logging.getLogger(__name__)


@runtime_checkable
class ForegroundExtractor(Protocol):
    """One camera's foreground proposer (what ``bodypad_register_foreground`` factories make).

    Images are (h, w, 3) uint8 BGR at the segmenter's working size (always the
    same size for one extractor, until :meth:`reset`).
    """

    def apply(self, image: np.ndarray, *, learning_rate: float) -> np.ndarray:
        """Foreground candidates of one frame: (h, w) uint8, 255 = foreground, 0 = background.

        Shadows may be included (the segmenter removes them). ``learning_rate``
        in [0, 1] says how fast to adapt the model to this frame (0 = not at all).
        """
        ...

    def background(self) -> np.ndarray | None:
        """(h, w, 3) uint8 current background estimate, or None when there is none yet."""
        ...

    def reset(self) -> None:
        """Forget the background model (relearn from the next frame)."""
        ...

    # Optional: ``learns = False`` for extractors that ignore ``learning_rate`` (no selective
    # update is attempted), and ``prime(images)`` for a background estimated from a clip.


def work_size(width: int, height: int, config: SegmentConfig) -> tuple[int, int]:
    """(w, h) the segmenter works at for an image of ``width`` × ``height`` pixels."""
    s = min(1.0, float(np.sqrt(config.max_work_pixels / float(width * height)))) * config.model_scale
    if s >= 0.999:
        return width, height
    return max(8, int(round(width * s))), max(8, int(round(height * s)))


def estimate_gain(image: np.ndarray, background: np.ndarray, exclude: np.ndarray | None, *,
                  step: int = 7, min_level: float = 12.0) -> np.ndarray | None:
    """Per-channel brightness gain of ``image`` over ``background``, from pixels away from the player.

    :param image: (h, w, 3) uint8.
    :param background: (h, w, 3) uint8, same size.
    :param exclude: (h, w) bool, pixels not to use (the player), or None.
    :param step: sample every ``step``-th pixel in each direction (speed).
    :return: (3,) float32 median ratio image / background, or None when too few usable pixels.
    """
    i = image[::step, ::step].reshape(-1, 3).astype(np.float32)
    b = background[::step, ::step].reshape(-1, 3).astype(np.float32)
    ok = (b.min(axis=1) >= min_level) & (i.max(axis=1) < 250)
    if exclude is not None:
        ok &= ~exclude[::step, ::step].reshape(-1)
    if ok.sum() < 50:
        return None
    return np.median(i[ok] / b[ok], axis=0).astype(np.float32)


@dataclass
class _View:
    """Per-camera state of the segmenter."""

    extractor: Any = None
    size: tuple[int, int] | None = None      # (w, h) of the images this view receives
    work: tuple[int, int] | None = None      # (w, h) it works at
    learned: int = 0                          # frames learnt since the last (re)start
    relight: int = 0                          # frames of fast relearning left
    background: np.ndarray | None = None      # cached background estimate at the working size
    background_age: int = 10 ** 9
    gain: np.ndarray = field(default_factory=lambda: np.ones(3, np.float32))
    last: np.ndarray | None = None            # last player mask at the working size (uint8)


class Segmenter:
    """One foreground extractor per camera, shadow removal, cleanup and region merging.

    Parameters
    ----------
    rig:
        The cameras, in the order images are given to :meth:`apply`.
    config:
        The stage's thresholds (:class:`SegmentConfig`).
    registry:
        A :class:`bodypad.plugins.Registry`; default: a fresh one from the
        installed plugins. ``config.method`` picks its foreground factory.
    """

    def __init__(self, rig: Rig, config: SegmentConfig | None = None, registry: Any = None) -> None:
        self.config = config if config is not None else SegmentConfig()
        if registry is None:
            from bodypad.plugins import make_plugin_manager

            registry = make_plugin_manager()
        self._factory = registry.foreground_factory(self.config.method)
        if self.config.threads > 0:
            cv2.setNumThreads(self.config.threads)  # process-wide: OpenCV has one thread pool
        self.cameras = [Camera.from_spec(c) for c in rig.cameras]
        self._views = [_View() for _ in self.cameras]
        self._frozen = False
        self.frame = 0

    # --- lifecycle ------------------------------------------------------------------------

    def freeze(self, flag: bool = True) -> None:
        """Stop (``True``) or resume (``False``) learning the background."""
        self._frozen = bool(flag)

    @property
    def frozen(self) -> bool:
        return self._frozen

    def relearn(self) -> None:
        """Forget every background model: the next frames are learnt quickly, as at start-up."""
        for v in self._views:
            if v.extractor is not None:
                v.extractor.reset()
            v.learned = 0
            v.relight = 0
            v.background = None
            v.background_age = 10 ** 9
            v.gain = np.ones(3, np.float32)
            v.last = None

    def prime(self, framesets: Iterable[Sequence[np.ndarray | None]]) -> int:
        """Give extractors that estimate their background from a clip (``clip_mode``) a sample of it.

        :param framesets: frame sets (one image or None per camera), e.g. evenly
            sampled from a recording. Extractors without a ``prime`` method ignore this.
        :return: number of frame sets used.
        """
        per_cam: list[list[np.ndarray]] = [[] for _ in self.cameras]
        n = 0
        for fs in framesets:
            self._check_count(fs)
            n += 1
            for c, img in enumerate(fs):
                if img is not None:
                    per_cam[c].append(self._blur(self._to_work(c, img)))
        for c, imgs in enumerate(per_cam):
            ext = self._views[c].extractor
            if imgs and ext is not None and hasattr(ext, "prime"):
                ext.prime(imgs)
                self._views[c].background_age = 10 ** 9
        return n

    # --- per frame ------------------------------------------------------------------------

    def apply(self, images: Sequence[np.ndarray | None]) -> list[np.ndarray | None]:
        """One frame set → masks.

        :param images: one (H, W, 3) uint8 BGR image per camera of the rig, or
            None for a camera that delivered nothing.
        :return: per camera an (H, W) bool mask (True = player) at that image's
            size, or None where the image was None.
        """
        self._check_count(images)
        out: list[np.ndarray | None] = []
        for c, img in enumerate(images):
            out.append(None if img is None else self._apply_one(c, img))
        self.frame += 1
        return out

    def _check_count(self, images: Sequence[Any]) -> None:
        if len(images) != len(self.cameras):
            raise BodypadInputError("wrong number of images for the rig", field="images",
                                    expected=f"{len(self.cameras)} (one per camera)", got=str(len(images)))

    def _to_work(self, c: int, img: np.ndarray) -> np.ndarray:
        if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
            raise BodypadInputError("camera image must be (H, W, 3) uint8 BGR", field=f"images[{c}]",
                                    expected="(H, W, 3) uint8", got=f"{img.shape} {img.dtype}")
        v = self._views[c]
        h, w = img.shape[:2]
        if v.size != (w, h):
            if v.size is not None:
                log.info("camera %s: image size changed %s → %s; relearning", self.cameras[c].name, v.size, (w, h))
            v.size = (w, h)
            v.work = work_size(w, h, self.config)
            v.extractor = self._factory(self.cameras[c], self.config)
            v.learned, v.relight, v.background, v.last = 0, 0, None, None
            v.background_age = 10 ** 9
        if v.work != v.size:
            return cv2.resize(img, v.work, interpolation=cv2.INTER_AREA)
        return img

    def _blur(self, img: np.ndarray) -> np.ndarray:
        k = self.config.blur_px
        return cv2.GaussianBlur(img, (k | 1, k | 1), 0) if k > 1 else img

    def _rate(self, v: _View) -> float:
        cfg = self.config
        if self._frozen:
            return 0.0
        if v.relight > 0:
            return cfg.relight_rate
        if v.learned < cfg.learn_frames:
            # Equal weight to every frame seen so far, then learn_rate: a clean average of the empty scene.
            return max(cfg.learn_rate, 1.0 / (v.learned + 1))
        return cfg.adapt_rate

    def _apply_one(self, c: int, img: np.ndarray) -> np.ndarray:
        cfg = self.config
        v = self._views[c]
        work = self._to_work(c, img)
        scale = image_scale(*v.work)  # type: ignore[misc]
        learning = v.learned < cfg.learn_frames or v.relight > 0
        feed = work
        protect = cv2.dilate(v.last, _disc(cfg.protect_px * scale)) > 0 if v.last is not None else None
        if cfg.gain_compensation and v.relight == 0 and v.background is not None:
            g = estimate_gain(work, v.background, protect)
            if g is not None:
                v.gain = g
            if np.any(np.abs(v.gain - 1.0) > cfg.gain_tolerance):
                feed = np.clip(work.astype(np.float32) / v.gain, 0, 255).astype(np.uint8)
        feed = self._blur(feed)
        rate = self._rate(v)
        selective = (not learning and rate > 0 and v.background is not None and cfg.update_every > 1
                     and getattr(v.extractor, "learns", True))
        fg = v.extractor.apply(feed, learning_rate=0.0 if selective else rate)
        if selective and self.frame % cfg.update_every == c % cfg.update_every:
            # Selective update: learn from this frame with the player's surroundings replaced by the
            # background, so a player standing still (and their colour) never becomes background.
            teach = feed
            if protect is not None and protect.any():
                teach = feed.copy()
                teach[protect] = v.background[protect]
            v.extractor.apply(teach, learning_rate=min(1.0, rate * cfg.update_every))
            v.background_age = 10 ** 9
        if fg.dtype != np.uint8:
            fg = fg.astype(np.uint8) * 255
        v.learned += 1
        if v.relight > 0:
            v.relight -= 1
        elif not learning and not self._frozen and cv2.countNonZero(fg) > cfg.relight_fraction * fg.size:
            log.info("camera %s: foreground floods the view; relearning for %d frames",
                     self.cameras[c].name, cfg.relight_frames)
            v.relight = cfg.relight_frames
            v.gain = np.ones(3, np.float32)
            v.background_age = 10 ** 9
        # Background estimate for the shadow test and the gain, refreshed now and then (it moves slowly).
        v.background_age += 1
        if v.background is None or v.background_age >= (1 if learning else cfg.background_refresh):
            bg = v.extractor.background()
            if bg is not None:
                v.background = bg
                v.background_age = 0
        if cfg.shadow.enabled and v.background is not None:
            sh = shadow_mask(feed, v.background, fg > 0, cfg.shadow)
            fg[sh] = 0
        mask = player_mask(fg, cfg.regions, scale)
        v.last = mask
        if v.work != v.size:
            mask = cv2.resize(mask, v.size, interpolation=cv2.INTER_LINEAR)  # type: ignore[arg-type]
        return mask > 127


def _disc(d: float) -> np.ndarray:
    k = max(3, int(round(d)) | 1)
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))
