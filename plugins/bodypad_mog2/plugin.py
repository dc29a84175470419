"""Entry point ``mog2_foreground`` (group ``bodypad``): registers the ``mog2`` and ``clip_mode`` extractors."""

from __future__ import annotations

from typing import Callable

import cv2
import numpy as np

import bodypad
from bodypad.camera import Camera
from bodypad.models.config.segment import SegmentConfig
from bodypad.pipeline.kernel_choice import load_compiled
from bodypad_mog2.clip import ClipModeExtractor

__all__ = ["bodypad_register_foreground", "Mog2Extractor", "mog2_compiled"]


class Mog2Extractor:
    """OpenCV MOG2 for one camera, as a grid of independent tiles (``cv2.createBackgroundSubtractorMOG2``).

    MOG2 is a per-pixel model (no pixel's decision depends on its
    neighbours), so one model per ``roi.tile_px`` square tile gives exactly
    the masks of one whole-frame model, at the same cost, and lets the
    segmenter run (and teach) only the tiles it needs: the region of interest
    around the player, one band of tiles per frame for the slow update
    (:meth:`apply_region`, :meth:`background_region`).

    OpenCV's own shadow labelling is off: the segmenter's shadow test (the
    paper's, thresholds in ``SegmentConfig.shadow``) handles every extractor alike.
    """

    def __init__(self, camera: Camera | None, config: SegmentConfig) -> None:
        self.camera = camera
        self.config = config
        self.tile = int(config.roi.tile_px)
        self.compiled = mog2_compiled(config.kernels)
        self._size: tuple[int, int] | None = None    # (w, h) of the frames, set by the first apply
        self._models: list[list[cv2.BackgroundSubtractorMOG2]] = []
        self._gmm = None                             # the compiled models (bodypad_mog2.gmm.TiledGmm), if used
        self._bg: np.ndarray | None = None           # background image, refreshed per tile
        self._bg_ok: np.ndarray | None = None        # (rows, cols) bool: tile's background read

    @classmethod
    def prepare(cls, config: SegmentConfig) -> None:
        """Compile (or load) the compiled models when ``config`` will use them: called by the segmenter when it
        is made, so a camera's first frame does not pay for it."""
        mog2_compiled(config.kernels)

    def _make(self) -> cv2.BackgroundSubtractorMOG2:
        m = cv2.createBackgroundSubtractorMOG2(history=self.config.history, varThreshold=self.config.var_threshold,
                                               detectShadows=False)
        m.setNMixtures(int(self.config.mixtures))
        m.setVarMin(float(self.config.var_min))
        return m

    def _ensure(self, w: int, h: int) -> None:
        if self._size == (w, h):
            return
        t = self.tile
        self._size = (w, h)
        if self.compiled:
            from bodypad_mog2.gmm import TiledGmm

            c = self.config
            self._gmm = TiledGmm(w, h, t, history=c.history, var_threshold=c.var_threshold, mixtures=c.mixtures,
                                 var_min=c.var_min)
        else:
            self._models = [[self._make() for _ in range(0, w, t)] for _ in range(0, h, t)]
        self._bg = None
        self._bg_ok = np.zeros((-(-h // t), -(-w // t)), bool)

    def _tiles(self, x0: int, y0: int, x1: int, y1: int):
        t = self.tile
        if x0 % t or y0 % t:
            raise ValueError(f"region origin ({x0}, {y0}) is not on the {t}-px tile grid")
        w, h = self._size  # type: ignore[misc]
        if (x1 % t and x1 != w) or (y1 % t and y1 != h) or not (0 <= x0 < x1 <= w and 0 <= y0 < y1 <= h):
            raise ValueError(f"region ({x0}, {y0})–({x1}, {y1}) does not end on the tile grid of a {w}×{h} frame")
        for r in range(y0 // t, (y1 + t - 1) // t):
            for q in range(x0 // t, (x1 + t - 1) // t):
                yield r, q, q * t - x0, r * t - y0

    def apply(self, image: np.ndarray, *, learning_rate: float) -> np.ndarray:
        """(h, w, 3) uint8 → (h, w) uint8 0/255 foreground candidates (the whole frame)."""
        h, w = image.shape[:2]
        self._ensure(w, h)
        return self.apply_region(image, 0, 0, learning_rate=learning_rate)

    def apply_region(self, image: np.ndarray, x0: int, y0: int, *, learning_rate: float,
                     tiles: np.ndarray | None = None) -> np.ndarray:
        """Foreground of one tile-aligned region: ``image`` is the frame's crop whose top-left is (x0, y0).

        ``x0``, ``y0`` must be multiples of :attr:`tile`, and the crop must end
        on the grid or at the frame's edge. Only the region's tiles learn.
        ``tiles``: optional (rows, cols) bool over the region's tiles; the others
        are neither run nor taught (0 in the result).
        :return: (h, w) uint8 0/255, the crop's size.
        """
        if self._size is None:
            raise RuntimeError("Mog2Extractor.apply_region before the first whole-frame apply")
        h, w = image.shape[:2]
        t = self.tile
        out = np.zeros((h, w), np.uint8) if tiles is not None else np.empty((h, w), np.uint8)
        rate = float(learning_rate)
        next(self._tiles(x0, y0, x0 + w, y0 + h), None)  # checks the region is on the grid (before its first tile)
        r0, q0 = y0 // t, x0 // t
        rows, cols = -(-h // t), -(-w // t)
        if self._gmm is not None:
            sel = np.argwhere(tiles[:rows, :cols]) if tiles is not None else np.argwhere(np.ones((rows, cols), bool))
            sel += (r0, q0)
            self._gmm.apply(image, x0, y0, np.ascontiguousarray(sel, np.int64), rate, out)
            return out
        # Python ints (argwhere's rows are arrays, slow to index with), and MOG2 writes each tile's mask straight
        # into its part of ``out`` (``fgmask``: OpenCV fills a view of the right size and type in place)
        todo = np.argwhere(tiles[:rows, :cols]).tolist() if tiles is not None else np.ndindex(rows, cols)
        models = self._models
        for r, q in todo:
            y, x = r * t, q * t
            view = out[y:y + t, x:x + t]
            got = models[r0 + r][q0 + q].apply(image[y:y + t, x:x + t], fgmask=view, learningRate=rate)
            if got is not view:  # pragma: no cover - OpenCV made its own array after all
                view[...] = got
        if rate != 0:  # a negative rate is OpenCV's own schedule: it learns too
            if tiles is None:
                self._bg_ok[r0:r0 + rows, q0:q0 + cols] = False  # type: ignore[index]
            else:
                self._bg_ok[r0:r0 + rows, q0:q0 + cols][tiles[:rows, :cols]] = False  # type: ignore[index]
        return out

    def background(self) -> np.ndarray | None:
        """(h, w, 3) uint8 the model's most probable background colours (the whole frame)."""
        if self._size is None:
            return None
        w, h = self._size
        return self.background_region(0, 0, w, h)

    def background_region(self, x0: int, y0: int, x1: int, y1: int) -> np.ndarray | None:
        """The background of a tile-aligned region (a view into a buffer updated in place; copy to keep)."""
        if self._size is None:
            return None
        w, h = self._size
        if self._bg is None:
            self._bg = np.zeros((h, w, 3), np.uint8)
        if self._gmm is not None:
            self._gmm.background(x0, y0, x1, y1, self._bg[y0:y1, x0:x1])
            return self._bg[y0:y1, x0:x1]
        t = self.tile
        for r, q, _, _ in self._tiles(x0, y0, x1, y1):
            if not self._bg_ok[r, q]:  # type: ignore[index]
                try:
                    bg = self._models[r][q].getBackgroundImage()
                except cv2.error:
                    return None
                if bg is None or bg.ndim != 3:
                    return None
                self._bg[r * t:r * t + bg.shape[0], q * t:q * t + bg.shape[1]] = bg
                self._bg_ok[r, q] = True  # type: ignore[index]
        return self._bg[y0:y1, x0:x1]

    def reset(self) -> None:
        self._size = None
        self._models = []
        self._gmm = None
        self._bg = None
        self._bg_ok = None


def mog2_compiled(choice: str) -> bool:
    """Whether ``segment.kernels`` runs the compiled models (:mod:`bodypad_mog2.gmm`) or OpenCV's.

    ``"auto"``: compiled when numba imports, OpenCV's otherwise (with a warning); ``"compiled"`` without
    numba is a :class:`bodypad.errors.ConfigError` naming the field.
    """
    return load_compiled(choice, "bodypad_mog2.gmm", "MOG2 models", field="segment.kernels", plain="opencv") is not None


@bodypad.hookimpl
def bodypad_register_foreground(register: Callable[..., None]) -> None:
    register("mog2", Mog2Extractor)
    register("clip_mode", ClipModeExtractor)
