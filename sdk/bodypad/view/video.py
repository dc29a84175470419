"""Writing rendered frames to a video file (OpenCV's ``mp4v`` codec in an .mp4 container)."""

from __future__ import annotations

import logging
from pathlib import Path

import cv2
import numpy as np

from bodypad.errors import BodypadInputError

__all__ = ["VideoSink"]

log = logging.getLogger(__name__)


class VideoSink:
    """A video file that rendered frames are appended to. Use as a context manager.

    The writer opens on the first frame (its size fixes the video's); every
    frame must have that size. ``fps`` is the playback rate, frames per second.
    Raises :class:`BodypadInputError` naming the file when it cannot be written.
    """

    def __init__(self, path: str | Path, *, fps: float = 25.0, fourcc: str = "mp4v") -> None:
        self.path = Path(path)
        if not self.path.parent.is_dir():
            raise BodypadInputError("the folder for the video does not exist", file=self.path,
                                    expected="an existing folder", got=str(self.path.parent))
        if not fps > 0:
            raise BodypadInputError("bad frame rate for the video", field="fps", expected="> 0", got=str(fps))
        self.fps = float(fps)
        self.fourcc = fourcc
        self.frames = 0
        self._writer: cv2.VideoWriter | None = None
        self._size: tuple[int, int] | None = None

    def write(self, frame: np.ndarray) -> None:
        """Append one (H, W, 3) uint8 BGR frame."""
        h, w = frame.shape[:2]
        if self._writer is None:
            self._writer = cv2.VideoWriter(str(self.path), cv2.VideoWriter_fourcc(*self.fourcc), self.fps, (w, h))
            if not self._writer.isOpened():
                self._writer = None
                raise BodypadInputError("cannot open the video for writing", file=self.path,
                                        expected="a writable .mp4 path", got=self.fourcc)
            self._size = (w, h)
        elif (w, h) != self._size:
            raise ValueError(f"frame size changed from {self._size} to {(w, h)}")
        self._writer.write(np.ascontiguousarray(frame))
        self.frames += 1

    def close(self) -> None:
        """Finish the file. Idempotent."""
        if self._writer is not None:
            self._writer.release()
            self._writer = None
            log.info("wrote %d frames to %s", self.frames, self.path)

    def __enter__(self) -> "VideoSink":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
