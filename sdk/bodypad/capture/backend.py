"""The camera-backend interface.

A backend yields synchronised :class:`FrameSet` objects for a rig. It is
opened by a factory that a plugin registers for a URI scheme (see
``bodypad_register_backends``). The pad and the pipeline see only frame
sets: a synthetic backend's ground truth never travels through here.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass, field

import numpy as np

from bodypad.models.camera import Rig

__all__ = ["FrameSet", "Backend"]


@dataclass(frozen=True)
class FrameSet:
    """One synchronised set of camera images.

    ``images[c]`` is an (H, W, 3) uint8 BGR image for camera ``c`` of the
    rig, or ``None`` when that camera delivered nothing for this set.
    ``t`` is the set's time in seconds (source clock); ``arrival`` the
    monotonic time it reached bodypad (``time.perf_counter()``), for latency.
    """

    index: int
    t: float
    images: tuple[np.ndarray | None, ...]
    arrival: float = 0.0
    meta: dict = field(default_factory=dict, compare=False)

    @property
    def present(self) -> tuple[bool, ...]:
        return tuple(im is not None for im in self.images)


class Backend(abc.ABC):
    """A source of frame sets. Use as a context manager.

    Subclasses set :attr:`rig` (the calibrated cameras, in image order) and
    :attr:`live` (True for real-time sources whose stale frames a pad may
    drop; False for recordings and the synthetic world, which are read in
    lock-step by ``eval`` and ``track``).
    """

    rig: Rig
    live: bool = False
    fps: float = 25.0

    @abc.abstractmethod
    def read(self, timeout: float | None = None) -> FrameSet | None:
        """The next frame set, or ``None`` at the end of the stream.

        Live backends may raise ``TimeoutError`` when nothing arrived within
        ``timeout`` seconds.
        """

    def close(self) -> None:
        """Release cameras, files and threads. Idempotent."""

    def status(self) -> dict[str, dict]:
        """Per-camera status (name → dict with at least ``connected``); for pad state."""
        return {c.name: {"connected": True} for c in self.rig.cameras}

    def __enter__(self) -> "Backend":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __iter__(self):
        while True:
            fs = self.read()
            if fs is None:
                return
            yield fs
