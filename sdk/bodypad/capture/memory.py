"""A backend that plays frames held in memory: for benchmarks, soak runs and tests.

It can pretend to be live (arrival stamped at read time, optionally paced at
``fps``), so the pad's live-source behaviour (dropping stale frames) is
exercised without a camera.
"""

from __future__ import annotations

import time
from typing import Sequence

import numpy as np

from bodypad.capture.backend import Backend, FrameSet
from bodypad.models.camera import Rig

__all__ = ["MemoryBackend"]


class MemoryBackend(Backend):
    """Plays ``frames`` (a sequence of per-camera image lists) as frame sets.

    Parameters
    ----------
    rig: the cameras, in image order.
    frames: sequence of lists of (H, W, 3) uint8 BGR images (or None for a missing camera).
    fps: nominal rate; frame set ``i`` has ``t = i / fps``.
    live: if True, frame sets are stamped on arrival and, when ``pace`` is
        True, delivered no faster than ``fps`` (a camera's rhythm).
    loops: how many times to play the sequence (frame indices keep counting).
    """

    def __init__(self, rig: Rig, frames: Sequence[Sequence[np.ndarray | None]], *, fps: float = 25.0,
                 live: bool = False, pace: bool = False, loops: int = 1) -> None:
        if not frames:
            raise ValueError("MemoryBackend needs at least one frame set")
        self.rig = rig
        self.fps = float(fps)
        self.live = live
        self._frames = frames
        self._pace = pace
        self._loops = loops
        self._i = 0
        self._t0: float | None = None
        self._closed = False

    def read(self, timeout: float | None = None) -> FrameSet | None:
        if self._closed or self._i >= len(self._frames) * self._loops:
            return None
        i = self._i
        if self._pace:
            if self._t0 is None:
                self._t0 = time.perf_counter()
            due = self._t0 + i / self.fps
            delay = due - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
        self._i += 1
        images = tuple(self._frames[i % len(self._frames)])
        return FrameSet(index=i, t=i / self.fps, images=images, arrival=time.perf_counter())

    def close(self) -> None:
        self._closed = True
