"""Board views from files: image paths as they are, videos sampled every so often, streamed.

Views are yielded one at a time so that long videos of a waved board need
no more memory than one frame per camera (callers detect the corners and keep
a thumbnail for the report).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Iterator, Sequence

import cv2
import numpy as np

from bodypad.errors import BodypadInputError

__all__ = ["VIDEO_SUFFIXES", "iter_views", "iter_synced_views", "is_video"]

log = logging.getLogger(__name__)

VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v")


def is_video(path: str | Path) -> bool:
    return Path(path).suffix.lower() in VIDEO_SUFFIXES


def _open_video(p: Path) -> tuple[cv2.VideoCapture, float]:
    cap = cv2.VideoCapture(str(p))
    if not cap.isOpened():
        raise BodypadInputError("cannot open the video", file=p, expected="a video OpenCV decodes", got="unreadable file")
    fps = cap.get(cv2.CAP_PROP_FPS)
    return cap, float(fps) if fps and fps > 0 else 30.0


def _read_image(p: Path) -> np.ndarray:
    im = cv2.imread(str(p), cv2.IMREAD_COLOR)
    if im is None:
        raise BodypadInputError("cannot read the image", file=p, expected="an image file OpenCV reads",
                                got="unreadable file")
    return im


def iter_views(paths: Sequence[str | Path], *, every_s: float = 0.5) -> Iterator[tuple[str, np.ndarray]]:
    """Image files and videos → (label, (H, W, 3) uint8 BGR image), one view at a time.

    A video contributes one frame every ``every_s`` seconds (label
    ``file@12.50s``); an image file one view (label = its path). Unreadable
    files are a :class:`BodypadInputError` naming them.
    """
    for p in map(Path, paths):
        if not is_video(p):
            yield str(p), _read_image(p)
            continue
        cap, fps = _open_video(p)
        step = max(1, int(round(every_s * fps)))
        try:
            k = 0
            while cap.grab():
                if k % step == 0:
                    ok, im = cap.retrieve()
                    if ok:
                        yield f"{p}@{k / fps:.2f}s", im
                k += 1
        finally:
            cap.release()


def iter_synced_views(videos: Sequence[str | Path], *, every_s: float = 0.5
                      ) -> Iterator[tuple[float, list[np.ndarray]]]:
    """Videos recorded together, one per camera → (t seconds, one frame per camera) every ``every_s``.

    Frames are paired by index (like the recorded backend without
    timestamps) at the first video's frame rate; stops at the shortest video.
    """
    caps = [_open_video(Path(v)) for v in videos]
    fps = caps[0][1]
    step = max(1, int(round(every_s * fps)))
    try:
        k = 0
        while all(c.grab() for c, _ in caps):
            if k % step == 0:
                frames = []
                for c, _ in caps:
                    ok, im = c.retrieve()
                    if not ok:
                        return
                    frames.append(im)
                yield k / fps, frames
            k += 1
    finally:
        for c, _ in caps:
            c.release()
