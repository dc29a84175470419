"""Silhouettes (METHOD §2): camera images → one boolean player mask per view.

Per camera a :class:`ForegroundExtractor` (made by a plugin's foreground
factory, chosen by ``SegmentConfig.method``) proposes foreground pixels; the
:class:`Segmenter` then removes shadows (a shadow keeps the background's
chromaticity at lower brightness), cleans up, merges regions into the player
and drops distractors.

Lifecycle of the background model: the first ``learn_frames`` frames (the
empty scene) are learnt quickly; after that detection runs with learning
off, and the model adapts slowly (``adapt_rate``) from frames in which the
player's surroundings are replaced by the background (a selective update),
so a player standing still is never absorbed. :meth:`Segmenter.freeze`
stops learning altogether; :meth:`Segmenter.relearn` starts over (a game's
"step out of view" moment). A sudden global lighting change is compensated
by a per-channel gain measured on the background, and a view whose
foreground still floods the frame relearns quickly.

Work only where needed (``SegmentConfig.roi``): with an extractor that can
work on part of the frame (``mog2`` keeps one model per tile), every
per-pixel step runs inside a region of interest around the player's last
mask (or a box the caller gives, e.g. the projected hull), and the slow
update teaches one band of tiles per frame. Inside the region the masks are
those of the whole-frame path; the whole frame is used for (re-)acquisition.

Large images are processed at a working size of at most
``max_work_pixels`` (times ``model_scale``) and the masks are upsampled back
to the image's own size.

Example
-------
>>> seg = Segmenter(rig, SegmentConfig())            # doctest: +SKIP
>>> masks = seg.apply(images)                        # doctest: +SKIP
>>> masks[0].shape, masks[0].dtype                   # doctest: +SKIP
((480, 640), dtype('bool'))
>>> mask = seg.apply_one(2, image)                   # doctest: +SKIP  (one camera; thread-safe across cameras)
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Protocol, Sequence, runtime_checkable

import cv2
import numpy as np

from bodypad.camera import Camera
from bodypad.errors import BodypadInputError
from bodypad.models.camera import Rig
from bodypad.models.config.segment import SegmentConfig
from bodypad.pipeline.segment_compiled import compiled_loops
from bodypad.pipeline.segment_regions import image_scale, player_mask
from bodypad.pipeline.segment_roi import Box, active_tiles, bounding_box, grow_box, near_inactive
from bodypad.pipeline.segment_shadow import shadow_mask

__all__ = ["ForegroundExtractor", "RegionExtractor", "Segmenter", "work_size", "estimate_gain", "check_image",
           "check_image_count"]

log = logging.getLogger(__name__)

#: The gain is measured on every GAIN_STEP-th pixel in each direction (one number per channel; 16 was too
#: sparse: tests/reliability bystander scene lost tracking, 0.42 tracked).
GAIN_STEP = 7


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
    # update is attempted), ``prime(images)`` for a background estimated from a clip, the
    # RegionExtractor methods below for the region-of-interest path, and on the factory a
    # ``prepare(config)`` the segmenter calls when it is made (compile or load what the first frame
    # would otherwise wait for).


@runtime_checkable
class RegionExtractor(Protocol):
    """An extractor that can work on part of the frame (the region-of-interest path).

    Its decision must be per pixel (a pixel's result depends only on that
    pixel's history), so a region's result is the whole frame's, cropped.
    Regions start on the ``tile`` grid and end on it or at the frame's edge.
    """

    tile: int

    def apply_region(self, image: np.ndarray, x0: int, y0: int, *, learning_rate: float) -> np.ndarray:
        """(h, w, 3) crop whose top-left is (x0, y0) → (h, w) uint8 0/255; only that region learns."""
        ...

    def background_region(self, x0: int, y0: int, x1: int, y1: int) -> np.ndarray | None:
        """(y1 − y0, x1 − x0, 3) uint8 background of the region (may be a view: copy to keep)."""
        ...


def check_image_count(images: Sequence[Any], n_cameras: int) -> None:
    """:class:`BodypadInputError` unless there is one image (or None) per camera of the rig."""
    if len(images) != n_cameras:
        raise BodypadInputError("wrong number of images for the rig", field="images",
                                expected=f"{n_cameras} (one per camera)", got=str(len(images)))


def check_image(c: int, img: Any) -> None:
    """:class:`BodypadInputError` naming ``images[c]`` unless ``img`` is an (H, W, 3) uint8 array."""
    if not isinstance(img, np.ndarray) or img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        got = f"{img.shape} {img.dtype}" if isinstance(img, np.ndarray) else type(img).__name__
        raise BodypadInputError("camera image must be (H, W, 3) uint8 BGR", field=f"images[{c}]",
                                expected="(H, W, 3) uint8", got=got)


def work_size(width: int, height: int, config: SegmentConfig) -> tuple[int, int]:
    """(w, h) the segmenter works at for an image of ``width`` × ``height`` pixels."""
    s = min(1.0, float(np.sqrt(config.max_work_pixels / float(width * height)))) * config.model_scale
    if s >= 0.999:
        return width, height
    return max(8, int(round(width * s))), max(8, int(round(height * s)))


def estimate_gain(image: np.ndarray, background: np.ndarray, exclude: np.ndarray | None, *,
                  step: int = 7, min_level: float = 12.0, compiled: bool = False) -> np.ndarray | None:
    """Per-channel brightness gain of ``image`` over ``background``, from pixels away from the player.

    :param image: (h, w, 3) uint8.
    :param background: (h, w, 3) uint8, same size.
    :param exclude: (h, w) bool, pixels not to use (the player), or None.
    :param step: sample every ``step``-th pixel in each direction (speed).
    :param compiled: one compiled pass (``segment.kernels``; the same value).
    :return: (3,) float32 median ratio image / background, or None when too few usable pixels.
    """
    if compiled and min_level >= 1:   # (the compiled ranks know ratios of backgrounds >= 1 only)
        from bodypad.pipeline._segment_nb import RATIO_RANK, RATIO_VALUE, gain_stats

        # the images as they come (the segmenter's are strided views: a contiguous copy of one cost ~45 us,
        # most of what counting saves), sampled in the loop; the exclusion on the sample grid
        ex = np.zeros((1, 1), np.bool_) if exclude is None else np.ascontiguousarray(exclude[::step, ::step],
                                                                                   np.bool_)
        g, n = gain_stats(image, background, ex, exclude is not None, int(step), float(min_level), RATIO_RANK,
                          RATIO_VALUE)
        return g if n >= 50 else None
    # One contiguous plane per channel (numpy copies a strided (h, w, 3) view an element at a time, a plane
    # at once); the per-channel medians are those of the (N, 3) array's columns. 490 -> 120 us a frame.
    i = [image[::step, ::step, c].ravel() for c in range(3)]
    b = [background[::step, ::step, c].ravel() for c in range(3)]
    ok = (np.minimum(np.minimum(b[0], b[1]), b[2]) >= min_level) & (np.maximum(np.maximum(i[0], i[1]), i[2]) < 250)
    if exclude is not None:
        ok &= ~exclude[::step, ::step].reshape(-1)
    idx = np.flatnonzero(ok)
    if len(idx) < 50:
        return None
    return np.array([median_of(i[c].take(idx).astype(np.float32) / b[c].take(idx).astype(np.float32))
                     for c in range(3)], np.float32)


def median_of(x: np.ndarray) -> Any:
    """``np.median(x)`` of a 1-D array with no NaN, the same value (the two middle elements' mean for an even
    length, as numpy computes it), without ``np.median``'s overhead (~4x on a few thousand elements)."""
    n = len(x)
    if n == 0:
        return np.median(x)
    h = n // 2
    if n % 2:
        return np.partition(x, h)[h]
    p = np.partition(x, (h - 1, h))
    return np.mean(p[h - 1:h + 1])


@dataclass
class _View:
    """Per-camera state of the segmenter (nothing in it is shared with another camera)."""

    extractor: Any = None
    size: tuple[int, int] | None = None      # (w, h) of the images this view receives
    work: tuple[int, int] | None = None      # (w, h) it works at
    learned: int = 0                          # frames learnt since the last (re)start
    relight: int = 0                          # frames of fast relearning left
    background: np.ndarray | None = None      # background estimate at the working size
    background_age: int = 10 ** 9             # frames since it was read whole (10**9: read it now)
    gain: np.ndarray = field(default_factory=lambda: np.ones(3, np.float32))
    last: np.ndarray | None = None            # last player mask at the working size (uint8), None = none yet
    shadow: np.ndarray | None = None          # last frame's shadow-rejected candidates (image size, bool), if kept
    box: Box | None = None                    # its bounding box (x0, y0, x1, y1), None = no player
    frame: int = 0                            # frames this view has processed
    since_full: int = 0                       # frames since the last whole-frame detection
    regional: bool = False                    # the extractor can work on part of the frame
    stats: dict[str, int] = field(default_factory=lambda: {"roi": 0, "full": 0, "redo": 0})
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))  # hidden pixels' noise
    pending: Callable[[], None] | None = None  # the last frame's background teaching, if deferred


def _hide(image: np.ndarray, background: np.ndarray, hidden: np.ndarray, rng: np.random.Generator | None,
          sample: int = 1000, *, compiled: bool = False) -> np.ndarray:
    """A copy of ``image`` whose ``hidden`` pixels show the background (what the model is taught there).

    With ``rng``, the background as the visible pixels show it on this frame:
    scaled by their per-channel brightness ratio to the background (the
    flicker the gain leaves) plus Gaussian noise of the scale of what is left
    (robust estimates: medians, on ``sample`` to 2 × ``sample`` visible pixels). The bare
    background is the model's mean, with neither: taught it for minutes, a
    pixel's variance shrinks to MOG2's floor and the flicker there becomes
    foreground (a margin round a still player; docs/segmentation.md, *Long sessions*).
    """
    # A channel at a time on flat pixel indices: numpy's boolean row selection and assignment on (N, 3) rows
    # copy three values per row in an inner loop (~60 % of this function's time at 640 × 32); the values, the
    # noise drawn and its order are those of the (N, 3) expressions, bit for bit (tests/segment/test_hide.py).
    out = image.copy()
    nc = image.shape[-1]
    flat = hidden.reshape(-1)
    hid = np.flatnonzero(flat)
    o = out.reshape(-1, nc)  # a view: ``out`` is a fresh C-ordered copy
    bgp = background.reshape(-1, nc)
    seen = np.flatnonzero(~flat) if rng is not None else None
    if seen is None or len(seen) < 50:  # the bare background (too few visible pixels to measure the frame by)
        for k in range(nc):
            o[hid, k] = bgp[:, k].take(hid)
        return out
    seen = seen[::max(1, len(seen) // sample)]   # gather only the sample, not every visible pixel
    ip = image.reshape(-1, nc)
    if compiled and nc == 3:   # segment.kernels: the same statistics and pixels in two compiled passes
        from bodypad.pipeline._segment_nb import hide_put, hide_stats

        ratio, sd = hide_stats(ip, bgp, np.ascontiguousarray(seen))   # (a strided view: another numba type)
        hide_put(o, bgp, hid, rng.standard_normal((len(hid), nc), dtype=np.float32), ratio, sd)
        return out
    i_s = [ip[:, k].take(seen).astype(np.float32) for k in range(nc)]
    b_s = [bgp[:, k].take(seen).astype(np.float32) for k in range(nc)]
    ratio = np.array([median_of(i / np.maximum(b, 1.0)) for i, b in zip(i_s, b_s)], np.float32)
    d = [i - b * r for i, b, r in zip(i_s, b_s, ratio)]
    centre = np.array([median_of(x) for x in d], np.float32)
    sd = (1.4826 * np.array([median_of(np.abs(x - m)) for x, m in zip(d, centre)], np.float32)).astype(np.float32)
    noise = rng.standard_normal((len(hid), nc), dtype=np.float32)
    for k in range(nc):
        v = bgp[:, k].take(hid).astype(np.float32) * ratio[k] + noise[:, k] * sd[k]
        o[hid, k] = np.clip(np.rint(v), 0, 255).astype(np.uint8)
    return out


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
    defer_teaching:
        Leave each frame's slow background update (one band of tiles) for
        :meth:`finish_teaching` or the camera's next frame, so the mask is
        ready ~1 ms sooner (the worker processes hand the mask on first). The
        masks and shadow pixels are the same either way.

    Threads: :meth:`apply_one` keeps all its state per camera, so calls for
    *different* cameras may run concurrently; calls for the same camera must
    be in frame order, one at a time. :meth:`freeze`, :meth:`relearn` and
    :meth:`prime` are not to be called while frames are being processed.
    """

    def __init__(self, rig: Rig, config: SegmentConfig | None = None, registry: Any = None, *,
                 defer_teaching: bool = False) -> None:
        self.config = config if config is not None else SegmentConfig()
        self.defer_teaching = bool(defer_teaching)
        if registry is None:
            from bodypad.plugins import make_plugin_manager

            registry = make_plugin_manager()
        self._factory = registry.foreground_factory(self.config.method)
        prepare = getattr(self._factory, "prepare", None)   # optional: compile / load before the first frame
        if callable(prepare):
            prepare(self.config)
        if self.config.threads > 0:
            cv2.setNumThreads(self.config.threads)  # process-wide: OpenCV has one thread pool
        self.cameras = [Camera.from_spec(c) for c in rig.cameras]
        self._views = [_View(rng=np.random.default_rng(c)) for c in range(len(self.cameras))]
        self._frozen = False
        self._compiled = compiled_loops(self.config.kernels)   # segment.kernels: the shadow test's loop
        self.frame = 0
        self._stagger()

    def _stagger(self) -> None:
        # Cameras take their periodic whole-frame pass on different frames.
        n, every = len(self._views), self.config.roi.full_every
        for c, v in enumerate(self._views):
            v.since_full = (c * every) // max(n, 1)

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
            v.pending = None  # a model about to be forgotten needs no teaching
            if v.extractor is not None:
                v.extractor.reset()
            v.learned = 0
            v.relight = 0
            v.background = None
            v.background_age = 10 ** 9
            v.gain = np.ones(3, np.float32)
            v.last, v.box = None, None
        self._stagger()

    def prime(self, framesets: Iterable[Sequence[np.ndarray | None]]) -> int:
        """Give extractors that estimate their background from a clip (``clip_mode``) a sample of it.

        :param framesets: frame sets (one image or None per camera), e.g. evenly
            sampled from a recording. Extractors without a ``prime`` method ignore this.
        :return: number of frame sets used.
        """
        self.finish_teaching()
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

    def last_shadow(self, c: int) -> np.ndarray | None:
        """Camera ``c``'s last frame: the foreground candidates the shadow test removed near the mask (within
        a little more than ``shadow.cross_view_band_px``: the only ones the check may give back), (H, W) bool
        at the image's size, or None (none, or ``shadow.cross_view`` off). The pipeline's cross-view check
        (:meth:`bodypad.pipeline.carve.Carver.rescue_shadows`) gives back those the other views see body behind."""
        return self._views[c].shadow

    def path_counts(self, c: int) -> dict[str, int]:
        """How camera ``c``'s frames were detected: ``roi``, ``full`` (whole frame), ``redo`` (ROI, then whole)."""
        return dict(self._views[c].stats)

    # --- per frame ------------------------------------------------------------------------

    def apply(self, images: Sequence[np.ndarray | None], *,
              run: Callable[[Callable[[int], None], Sequence[int]], None] | None = None) -> list[np.ndarray | None]:
        """One frame set → masks.

        :param images: one (H, W, 3) uint8 BGR image per camera of the rig, or
            None for a camera that delivered nothing.
        :param run: optional ``run(work_one, cameras)`` that calls ``work_one(c)``
            once for each camera, e.g. on several threads (each camera's state
            is its own, see :meth:`apply_one`); default: in turn on this thread.
        :return: per camera an (H, W) bool mask (True = player) at that image's
            size, or None where the image was None.
        """
        self._check_count(images)
        out: list[np.ndarray | None] = [None] * len(images)

        def work_one(c: int) -> None:
            out[c] = self.apply_one(c, images[c])

        live = [c for c, img in enumerate(images) if img is not None]
        if run is None:
            for c in live:
                work_one(c)
        else:
            run(work_one, live)
        self.frame += 1
        return out

    def apply_one(self, c: int, image: np.ndarray, roi: tuple[float, float, float, float] | None = None) -> np.ndarray:
        """One camera's image → its (H, W) bool player mask.

        Safe to call concurrently for different cameras ``c`` (each camera's
        state is its own); for one camera, call in frame order.

        :param c: camera index in the rig.
        :param image: (H, W, 3) uint8 BGR.
        :param roi: optional (x0, y0, x1, y1) box in this image's pixels where
            the player is expected (e.g. the previous hull projected into this
            view); joined with the last mask's box. Without it the last mask's
            box is used.
        """
        if not 0 <= c < len(self._views):
            raise BodypadInputError("camera index out of range", field="c",
                                    expected=f"0..{len(self._views) - 1}", got=str(c))
        return self._apply_one(c, image, roi)

    def _check_count(self, images: Sequence[Any]) -> None:
        check_image_count(images, len(self.cameras))

    def _to_work(self, c: int, img: np.ndarray) -> np.ndarray:
        check_image(c, img)
        v = self._views[c]
        h, w = img.shape[:2]
        if v.size != (w, h):
            if v.size is not None:
                log.info("camera %s: image size changed %s → %s; relearning", self.cameras[c].name, v.size, (w, h))
            v.size = (w, h)
            v.work = work_size(w, h, self.config)
            v.extractor = self._factory(self.cameras[c], self.config)
            v.regional = (isinstance(v.extractor, RegionExtractor) and getattr(v.extractor, "learns", True)
                          and int(getattr(v.extractor, "tile", 0)) > 0)
            v.learned, v.relight, v.background, v.last, v.box = 0, 0, None, None, None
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

    # --- the steps ----------------------------------------------------------------------------

    def _feed(self, v: _View, work: np.ndarray, box: Box) -> np.ndarray:
        """Gain-corrected, pre-blurred crop ``box`` of the working image (neighbours read for the blur,
        so the crop equals the same crop of the whole frame treated at once)."""
        x0, y0, x1, y1 = box
        k = self.config.blur_px
        m = (k | 1) // 2 if k > 1 else 0
        h, w = work.shape[:2]
        ex0, ey0, ex1, ey1 = max(0, x0 - m), max(0, y0 - m), min(w, x1 + m), min(h, y1 + m)
        crop = work[ey0:ey1, ex0:ex1]
        if self.config.gain_compensation and np.any(np.abs(v.gain - 1.0) > self.config.gain_tolerance):
            crop = cv2.transform(crop, np.diag(1.0 / v.gain.astype(np.float64)))
        crop = self._blur(crop)
        return crop[y0 - ey0:y0 - ey0 + (y1 - y0), x0 - ex0:x0 - ex0 + (x1 - x0)]

    def _update_gain(self, v: _View, work: np.ndarray, scale: float) -> None:
        if not (self.config.gain_compensation and v.relight == 0 and v.background is not None):
            return
        s = GAIN_STEP
        exclude = None
        if v.last is not None and v.box is not None:
            # Samples on or near the player are not background: drop the last mask grown by protect_px
            # (on the sample grid). Not the mask's bounding box: a player with arms out close to a camera
            # has a box as big as the view, no sample was left, the gain froze, and under flicker the
            # mask then grew frame by frame (the soak run's collapse after ~9000 frames).
            r = max(1, int(round(self.config.protect_px * scale / s)))
            exclude = cv2.dilate(v.last[::s, ::s], _disc(2 * r + 1)) > 0
        g = estimate_gain(work[::s, ::s], v.background[::s, ::s], exclude, step=1, compiled=self._compiled)
        if g is not None:
            v.gain = g

    def _detect(self, c: int, v: _View, work: np.ndarray, box: Box, rate: float, scale: float, *,
                whole: bool, tiles: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Candidates → shadow test → cleanup and merging inside ``box``: (player mask crop, feed crop,
        shadow-rejected candidates crop (bool) or None when the shadow test did not run)."""
        cfg = self.config
        x0, y0, x1, y1 = box
        feed = self._feed(v, work, box)
        if v.regional and not whole:
            fg = v.extractor.apply_region(feed, x0, y0, learning_rate=rate, tiles=tiles)
        else:
            fg = v.extractor.apply(feed, learning_rate=rate)
        if fg.dtype != np.uint8:
            fg = fg.astype(np.uint8) * 255
        elif not whole:
            fg = fg.copy() if not fg.flags.writeable else fg
        if whole and v.learned >= cfg.learn_frames and v.relight == 0 and not self._frozen \
                and cv2.countNonZero(fg) > cfg.relight_fraction * fg.size:
            log.info("camera %s: foreground floods the view; relearning for %d frames", self.cameras[c].name,
                     cfg.relight_frames)
            v.relight = cfg.relight_frames + 1  # counted down at the end of this frame
            v.gain = np.ones(3, np.float32)
            v.background_age = 10 ** 9
        sh = None
        if cfg.shadow.enabled and v.background is not None:
            sh = shadow_mask(feed, v.background[y0:y1, x0:x1], fg > 0, cfg.shadow, compiled=self._compiled)
            fg[sh] = 0
        prev = v.last[y0:y1, x0:x1] if v.last is not None else None  # continuity: regions continuing it seed too
        return player_mask(fg, cfg.regions, scale, previous=prev), feed, sh

    def _teach_bands(self, v: _View, c: int, work: np.ndarray, rate: float, scale: float) -> Callable[[], None] | None:
        """Selective update, one band of tile rows per frame: every row learns every ``update_every``
        frames, at ``adapt_rate × update_every``, with the player's surroundings (the last mask, grown)
        replaced by the background. Returns the teaching as a job to run once this frame's mask and
        shadow pixels are done (None: no band this frame): it reads only what is captured here — the
        band's pre-processed rows (copies, never the caller's image) and the last mask — so it may run
        after the mask has been handed on (:meth:`finish_teaching`)."""
        cfg = self.config
        t = int(v.extractor.tile)
        w, h = v.work  # type: ignore[misc]
        every = cfg.update_every
        slot = (v.frame + c) % every
        rows = [r for r in range((h + t - 1) // t) if r % every == slot]
        if not rows:
            return None
        lr = min(1.0, rate * every)
        protect = None
        if v.box is not None:
            protect = grow_box(v.box, cfg.protect_px * scale, v.work)  # type: ignore[arg-type]
        last = v.last
        bands = []
        for r in rows:
            y0, y1 = r * t, min(h, r * t + t)
            teach = self._feed(v, work, (0, y0, w, y1))
            if np.shares_memory(teach, work):  # no gain and no blur: a view of the image, which may be reused
                teach = teach.copy()
            bands.append((y0, y1, teach))

        def run() -> None:
            for y0, y1, teach in bands:
                if protect is not None and protect[1] < y1 and protect[3] > y0 and last is not None:
                    d = _disc(cfg.protect_px * scale)
                    m = d.shape[0] // 2
                    a0, a1 = max(0, y0 - m), min(h, y1 + m)
                    near = cv2.dilate(last[a0:a1], d)[y0 - a0:y0 - a0 + (y1 - y0)] > 0
                    if near.any():
                        teach = _hide(teach, v.background[y0:y1], near, v.rng if cfg.hidden_noise else None,  # type: ignore[index]
                                      cfg.hidden_sample, compiled=self._compiled)
                v.extractor.apply_region(teach, 0, y0, learning_rate=lr)
                bg = v.extractor.background_region(0, y0, w, y1)   # the band's background moved a little
                if bg is not None and v.background is not None:
                    v.background[y0:y1] = bg

        return run

    def finish_teaching(self, c: int | None = None) -> None:
        """Run the background teaching that :meth:`apply_one` left for later (``defer_teaching``), for camera
        ``c`` or all of them. It also runs by itself before that camera's next frame, so the models are
        always taught before they are used; calling it early only moves the work off the mask's path."""
        for v in (self._views if c is None else [self._views[c]]):
            job, v.pending = v.pending, None
            if job is not None:
                job()

    def _teach_whole(self, v: _View, c: int, work: np.ndarray, feed: np.ndarray, rate: float, scale: float) -> None:
        """Selective update for extractors that only work on whole frames: every ``update_every`` frames."""
        cfg = self.config
        if v.frame % cfg.update_every != c % cfg.update_every:
            return
        teach = feed
        if v.last is not None and v.box is not None:
            protect = cv2.dilate(v.last, _disc(cfg.protect_px * scale)) > 0
            teach = _hide(feed, v.background, protect, v.rng if cfg.hidden_noise else None,  # type: ignore[arg-type]
                          cfg.hidden_sample, compiled=self._compiled)
        v.extractor.apply(teach, learning_rate=min(1.0, rate * cfg.update_every))
        v.background_age = 10 ** 9

    def _refresh_background(self, v: _View, learning: bool) -> None:
        v.background_age += 1
        if v.regional and not learning and v.background is not None:
            return  # refreshed band by band as it is taught
        if v.background is None or v.background_age >= (1 if learning else self.config.background_refresh):
            bg = v.extractor.background()
            if bg is not None:
                v.background = np.array(bg, np.uint8, copy=True)
                v.background_age = 0

    def _apply_one(self, c: int, img: np.ndarray, hint: tuple[float, float, float, float] | None = None) -> np.ndarray:
        cfg = self.config
        v = self._views[c]
        if v.pending is not None:  # the last frame's teaching, if nobody ran it yet
            self.finish_teaching(c)
        work = self._to_work(c, img)
        w, h = v.work  # type: ignore[misc]
        scale = image_scale(w, h)
        learning = v.learned < cfg.learn_frames or v.relight > 0
        rate = self._rate(v)
        selective = (not learning and rate > 0 and v.background is not None and cfg.update_every > 1
                     and getattr(v.extractor, "learns", True))
        detect_rate = 0.0 if (selective or (not learning and rate == 0)) else rate
        self._update_gain(v, work, scale)

        # Where to look: the tiles near the player's last mask (and the hint), or the whole frame.
        found = None
        if v.regional and cfg.roi.enabled and detect_rate == 0.0 and v.since_full < cfg.roi.full_every:
            hb = None
            if hint is not None:
                sx, sy = w / float(v.size[0]), h / float(v.size[1])  # type: ignore[index]
                hb = (max(0, int(np.floor(hint[0] * sx))), max(0, int(np.floor(hint[1] * sy))),
                      min(w, int(np.ceil(hint[2] * sx))), min(h, int(np.ceil(hint[3] * sy))))
                hb = hb if hb[2] > hb[0] and hb[3] > hb[1] else None
            found = active_tiles(v.last, v.box, hb, cfg.roi.pad_px * scale, int(v.extractor.tile), (w, h),
                                 cfg.roi.max_frac)
        whole_box: Box = (0, 0, w, h)
        mask = None
        box: Box | None = None
        if found is not None:
            box, tiles = found
            mask, feed, sh = self._detect(c, v, work, box, 0.0, scale, whole=False, tiles=tiles)
            if not mask.any() or near_inactive(mask, box, tiles, int(v.extractor.tile), (w, h),
                                               cfg.roi.edge_px * scale) \
                    or cv2.countNonZero(mask) > cfg.relight_fraction * mask.size:
                mask = None  # the player is lost, reaches a part not looked at, or the view floods
                v.stats["redo"] += 1
            else:
                v.stats["roi"] += 1
                v.since_full += 1
        if mask is None:
            box = whole_box
            mask, feed, sh = self._detect(c, v, work, box, detect_rate, scale, whole=True)
            v.stats["full"] += 1
            v.since_full = 0

        # Learn slowly (from the frame with the player's last mask masked out). The band job runs after this
        # frame's mask and shadow pixels (which therefore see the background as it was before this frame).
        job = None
        if selective and v.relight == 0:
            if v.regional:
                job = self._teach_bands(v, c, work, rate, scale)
            else:
                self._teach_whole(v, c, work, feed, rate, scale)
        v.learned += 1
        if v.relight > 0:
            v.relight -= 1
        v.frame += 1
        self._refresh_background(v, learning or v.relight > 0)

        full = np.zeros((h, w), np.uint8)
        x0, y0, x1, y1 = box  # type: ignore[misc]
        full[y0:y1, x0:x1] = mask
        v.last = full
        v.box = bounding_box(mask, (x0, y0))
        v.shadow = self._shadow_full(v, sh, mask, box, work) if cfg.shadow.cross_view else None
        if job is not None:
            if self.defer_teaching:
                v.pending = job
            else:
                job()
        if v.work == v.size:
            return full > 127
        out = cv2.resize(full, v.size, interpolation=cv2.INTER_LINEAR) > 127  # type: ignore[arg-type]
        if v.shadow is not None:
            v.shadow = cv2.resize(v.shadow.view(np.uint8), v.size, interpolation=cv2.INTER_NEAREST).view(np.bool_)  # type: ignore[arg-type]
            v.shadow &= ~out
        return out

    def _shadow_full(self, v: _View, sh: np.ndarray | None, mask: np.ndarray, box: Box,
                     work: np.ndarray) -> np.ndarray | None:
        """For the cross-view check: the shadow-removed candidates of ``box`` outside the player mask (cleanup
        can close over some) but within reach of the check's band round it, whose own colour, before the
        pre-blur, is darker than the background by ``shadow.cross_view_max_ratio`` — the pre-blur darkens
        the background next to a dark body, and the shadow test removes that rim, which is not body —, as a
        whole-frame bool mask at the working size; None if there are none."""
        if sh is None or v.background is None:
            return None
        x0, y0, x1, y1 = box
        # Only the pixels the check can give back: those within its band of the mask (a square of a slightly
        # larger reach, so a superset of the check's disc at the image's size; the check applies the exact band).
        r = int(np.ceil(self.config.shadow.cross_view_band_px * v.work[0] / 640.0)) + 2  # type: ignore[index]
        band = cv2.dilate(mask, cv2.getStructuringElement(cv2.MORPH_RECT, (2 * r + 1, 2 * r + 1)))
        if self._compiled:   # segment.kernels: the same pixels in one pass over the box
            from bodypad.pipeline._segment_nb import shadow_dark

            w, h = v.work  # type: ignore[misc]
            full = np.zeros((h, w), bool)
            n = shadow_dark(np.ascontiguousarray(work), v.background, v.gain.astype(np.float32),
                            bool(self.config.gain_compensation), np.ascontiguousarray(sh).view(np.uint8), band,
                            np.ascontiguousarray(mask), x0, y0, np.float32(self.config.shadow.cross_view_max_ratio),
                            full)
            return full if n else None
        pts = cv2.findNonZero(cv2.bitwise_and(cv2.bitwise_and(sh.view(np.uint8), band),
                                              cv2.compare(mask, 0, cv2.CMP_EQ)))
        if pts is None:
            return None
        pts = pts.reshape(-1, 2)
        xs, ys = pts[:, 0] + x0, pts[:, 1] + y0
        i = work[ys, xs].astype(np.float32)
        if self.config.gain_compensation:
            i /= v.gain
        b = v.background[ys, xs].astype(np.float32)
        dark = (i * b).sum(axis=1) <= self.config.shadow.cross_view_max_ratio * np.maximum((b * b).sum(axis=1), 1.0)
        if not dark.any():
            return None
        w, h = v.work  # type: ignore[misc]
        full = np.zeros((h, w), bool)
        full[ys[dark], xs[dark]] = True
        return full


def _disc(d: float) -> np.ndarray:
    k = max(3, int(round(d)) | 1)
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))
