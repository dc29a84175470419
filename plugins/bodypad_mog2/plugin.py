"""Entry point ``mog2_foreground`` (group ``bodypad``): registers the ``mog2`` and ``clip_mode`` extractors."""

from __future__ import annotations

from typing import Callable

import cv2
import numpy as np

import bodypad
from bodypad.camera import Camera
from bodypad.models.config.segment import SegmentConfig
from bodypad_mog2.clip import ClipModeExtractor

__all__ = ["bodypad_register_foreground", "Mog2Extractor"]


class Mog2Extractor:
    """OpenCV MOG2 for one camera (``cv2.createBackgroundSubtractorMOG2``).

    OpenCV's own shadow labelling is off: the segmenter's shadow test (the
    paper's, thresholds in ``SegmentConfig.shadow``) handles every extractor alike.
    """

    def __init__(self, camera: Camera | None, config: SegmentConfig) -> None:
        self.camera = camera
        self.config = config
        self._model = self._make()

    def _make(self) -> cv2.BackgroundSubtractorMOG2:
        m = cv2.createBackgroundSubtractorMOG2(history=self.config.history, varThreshold=self.config.var_threshold,
                                               detectShadows=False)
        return m

    def apply(self, image: np.ndarray, *, learning_rate: float) -> np.ndarray:
        """(h, w, 3) uint8 → (h, w) uint8 0/255 foreground candidates."""
        return self._model.apply(image, learningRate=float(learning_rate))

    def background(self) -> np.ndarray | None:
        """(h, w, 3) uint8 the model's most probable background colours."""
        try:
            bg = self._model.getBackgroundImage()
        except cv2.error:
            return None
        return bg if bg is not None and bg.ndim == 3 else None

    def reset(self) -> None:
        self._model = self._make()


@bodypad.hookimpl
def bodypad_register_foreground(register: Callable[..., None]) -> None:
    register("mog2", Mog2Extractor)
    register("clip_mode", ClipModeExtractor)
