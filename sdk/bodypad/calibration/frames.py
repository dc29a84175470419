"""Board views from files: image paths as they are, videos sampled every so often."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Sequence

import cv2
import numpy as np

from bodypad.errors import BodypadInputError

__all__ = ["VIDEO_SUFFIXES", "load_views"]

log = logging.getLogger(__name__)

VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v")


def load_views(paths: Sequence[str | Path], *, every_s: float = 0.5) -> tuple[list[np.ndarray], list[str]]:
    """Image files and videos → (images (H, W, 3) uint8 BGR, labels).

    A video contributes one frame every ``every_s`` seconds (label
    ``file@12.50s``); an image file one view (label = its path).
    Unreadable files are a :class:`BodypadInputError` naming them.
    """
    images: list[np.ndarray] = []
    labels: list[str] = []
    for p in map(Path, paths):
        if p.suffix.lower() in VIDEO_SUFFIXES:
            cap = cv2.VideoCapture(str(p))
            if not cap.isOpened():
                raise BodypadInputError("cannot open the video", file=p, expected="a video OpenCV decodes",
                                        got="unreadable file")
            fps = cap.get(cv2.CAP_PROP_FPS) or 30.0
            step = max(1, int(round(every_s * fps)))
            k = 0
            while True:
                ok = cap.grab()
                if not ok:
                    break
                if k % step == 0:
                    ok, im = cap.retrieve()
                    if ok:
                        images.append(im)
                        labels.append(f"{p}@{k / fps:.2f}s")
                k += 1
            cap.release()
            log.info("%s: %d frames sampled every %.2f s", p, len(images), every_s)
        else:
            im = cv2.imread(str(p), cv2.IMREAD_COLOR)
            if im is None:
                raise BodypadInputError("cannot read the image", file=p, expected="an image file OpenCV reads",
                                        got="unreadable file")
            images.append(im)
            labels.append(str(p))
    return images, labels
