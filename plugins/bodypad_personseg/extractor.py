"""The ``personseg`` foreground extractor: MediaPipe's person segmentation, with the clip background.

Per camera and frame (the segmenter's working image):

1. *Person*: MediaPipe Pose (legacy solution, ``enable_segmentation=True``,
   the bundled ``pose_landmark_full`` model) gives a per-pixel probability
   of "person"; above ``threshold`` is the person mask.
2. *Clip candidates*: the ``clip_mode`` extractor's foreground (the
   background estimated from the clip, :mod:`bodypad_mog2.clip`), primed
   like it (``prime(images, exclude=…)``).
3. *Combined* (``combine``):

   - ``"person"``: the person mask alone;
   - ``"and"``: the clip candidates inside the person mask grown by
     ``near_px`` (the ghost of a wrong background, away from the body, goes;
     the body's outline is the clip's);
   - ``"or"``: that, or the person mask (where the player matches the
     background, the person mask fills the hole).

   A frame in which MediaPipe finds nobody gives the clip candidates alone
   (an empty mask would carve the whole hull away).

The extractor does not learn per frame (``learns = False``). Its background
(for the segmenter's shadow test) is the clip's, except with ``"person"``,
which has none.
"""

from __future__ import annotations

import importlib.util
import logging
from typing import Any, Sequence

import cv2
import numpy as np

from bodypad.camera import Camera
from bodypad.errors import ConfigError
from bodypad.models.config.segment import SegmentConfig
from bodypad.pipeline.segment_regions import image_scale
from bodypad_mog2.clip import ClipModeExtractor

__all__ = ["PersonSegExtractor", "available", "INSTALL", "COMBINE"]

log = logging.getLogger(__name__)

#: How to install what ``personseg`` needs (MediaPipe without its opencv-contrib / jax dependencies,
#: which would clash with opencv-python-headless; then the few it imports at run time).
INSTALL = ("pip install --no-deps mediapipe==0.10.14 && "
           "pip install absl-py attrs flatbuffers 'protobuf>=4.25.3,<5' matplotlib")

COMBINE = ("person", "and", "or")


def available() -> bool:
    """Whether MediaPipe can be found (without importing it)."""
    return importlib.util.find_spec("mediapipe") is not None


def _pose_solution() -> Any:
    try:
        from mediapipe.python.solutions import pose
    except ImportError as exc:
        raise ConfigError("the 'personseg' foreground extractor needs MediaPipe (an optional dependency, not installed with bodypad)",
                          field="segment.method", expected=INSTALL, got=f"import failed: {exc}") from None
    return pose


class PersonSegExtractor:
    """MediaPipe person segmentation combined with the clip background's candidates (one camera).

    :param combine: ``"person"``, ``"and"`` or ``"or"`` (module doc).
    :param threshold: person probability above which a pixel is the person (0.3: on the Pose2Sim demo
        0.5 cut off hands and feet; measured in docs/tracking-recordings.md).
    :param near_px: how far the person mask is grown before it gates the clip candidates, px at 640×480
        (5: the clip's ghost hugs the body, and 15 kept 30 % of the hull more than 10 cm off the body).
    :param static: run MediaPipe's detector on every frame (True), or track from frame to frame
        (False: faster, but the frames must come in order, one recording pass).
    """

    learns = False

    def __init__(self, camera: Camera | None, config: SegmentConfig, *, combine: str = "or",
                 threshold: float = 0.3, near_px: float = 5.0, static: bool = True,
                 model_complexity: int = 1) -> None:
        if combine not in COMBINE:
            raise ConfigError("unknown person-segmentation combination", field="combine",
                              expected=" / ".join(COMBINE), got=repr(combine))
        self.camera = camera
        self.config = config
        self.combine = combine
        self.threshold = float(threshold)
        self.near_px = float(near_px)
        self.static = bool(static)
        self.model_complexity = int(model_complexity)
        self._solution = _pose_solution()   # fails here, with the install line, when MediaPipe is absent
        self._pose: Any = None
        self._clip = ClipModeExtractor(camera, config)
        self.found = 0      # frames in which MediaPipe found a person
        self.missed = 0     # frames in which it found none (clip candidates used alone)

    def _model(self) -> Any:
        if self._pose is None:
            self._pose = self._solution.Pose(static_image_mode=self.static, model_complexity=self.model_complexity,
                                             enable_segmentation=True, smooth_segmentation=not self.static,
                                             min_detection_confidence=0.5)
        return self._pose

    def prime(self, images: Sequence[np.ndarray], exclude: Sequence[np.ndarray] | None = None) -> None:
        """Estimate the clip background (see :meth:`ClipModeExtractor.prime`)."""
        if exclude is None:
            self._clip.prime(images)
        else:
            self._clip.prime(images, exclude=exclude)

    def person(self, image: np.ndarray) -> np.ndarray | None:
        """(h, w, 3) uint8 BGR → (h, w) float32 person probability, or None when nobody is found."""
        rgb = np.ascontiguousarray(cv2.cvtColor(image, cv2.COLOR_BGR2RGB))
        res = self._model().process(rgb)
        seg = getattr(res, "segmentation_mask", None)
        if seg is None or res.pose_landmarks is None:
            self.missed += 1
            return None
        self.found += 1
        return np.asarray(seg, np.float32)

    def apply(self, image: np.ndarray, *, learning_rate: float = 0.0) -> np.ndarray:
        """(h, w, 3) uint8 → (h, w) uint8 0/255 foreground candidates."""
        prob = self.person(image)
        clip = self._clip.apply(image) if self.combine != "person" else None
        if prob is None:
            return clip if clip is not None else np.zeros(image.shape[:2], np.uint8)
        person = np.where(prob > self.threshold, np.uint8(255), np.uint8(0))
        if clip is None:
            return person
        k = max(1, int(round(2 * self.near_px * image_scale(image.shape[1], image.shape[0])))) | 1
        near = cv2.dilate(person, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)))
        out = cv2.bitwise_and(clip, near)
        return cv2.bitwise_or(out, person) if self.combine == "or" else out

    def background(self) -> np.ndarray | None:
        return None if self.combine == "person" else self._clip.background()

    def reset(self) -> None:
        self._clip.reset()
        if self._pose is not None:
            self._pose.close()
            self._pose = None
