"""Taps on a running pad, so the game can draw what the pad saw.

- :class:`ImageTap` wraps any camera backend and keeps the images of recent
  frame sets by index (the pipeline's :class:`FrameResult` carries masks,
  voxels and the skeleton, not the images). It can pace a finite source to
  real time (for a person watching) and hold the source back while the
  renderer catches up (for a video, where every frame is drawn).
- :class:`ResultTap` is an observer plugin: its ``bodypad_on_frame`` hook
  collects the pad's per-frame results for the game's loop.

Both are used through bodypad's public surface: a :class:`bodypad.capture.Backend`
passed to ``bodypad.open`` and a plugin passed in ``plugins=``.
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict, deque
from typing import Any

import bodypad
from bodypad.capture import Backend

__all__ = ["ImageTap", "ResultTap"]


class ImageTap(Backend):
    """A backend that forwards another one's frame sets and remembers their images.

    Parameters
    ----------
    inner:
        The real source (its rig, fps and liveness are forwarded).
    keep:
        How many recent frame sets' images to keep.
    realtime:
        Pace a finite source to its frame rate (live sources pace themselves).
    max_ahead:
        If set, :meth:`read` waits while this many frame sets are read but not
        yet :meth:`release`-d by the renderer (so a video gets every frame
        without holding the whole session in memory).
    """

    def __init__(self, inner: Backend, *, keep: int = 64, realtime: bool = False,
                 max_ahead: int | None = None) -> None:
        self.inner = inner
        self.rig = inner.rig
        self.live = bool(getattr(inner, "live", False))
        self.fps = float(getattr(inner, "fps", 25.0) or 25.0)
        self.keep = max(1, int(keep))
        self.realtime = bool(realtime) and not self.live
        self.max_ahead = max_ahead
        self._images: OrderedDict[int, tuple[Any, ...]] = OrderedDict()
        self._cond = threading.Condition()
        self._released = -1
        self._t0: float | None = None
        self._closed = False
        self.frames_read = 0

    def read(self, timeout: float | None = None):
        if self.max_ahead is not None:
            with self._cond:
                while (not self._closed and self._images
                       and next(reversed(self._images)) - self._released >= self.max_ahead):
                    self._cond.wait(0.1)
        fs = self.inner.read(timeout)
        if fs is None:
            return None
        if self.realtime:
            now = time.perf_counter()
            if self._t0 is None:
                self._t0 = now - fs.t
            delay = self._t0 + fs.t - now
            if delay > 0:
                time.sleep(delay)
        with self._cond:
            self._images[fs.index] = fs.images
            while len(self._images) > max(self.keep, self.max_ahead or 0):
                self._images.popitem(last=False)
            self.frames_read += 1
        return fs

    def images(self, index: int) -> tuple[Any, ...] | None:
        """The images of frame set ``index`` if still kept, else ``None``."""
        with self._cond:
            return self._images.get(index)

    def release(self, index: int) -> None:
        """The renderer is done with every frame set up to ``index``."""
        with self._cond:
            self._released = max(self._released, index)
            for k in [k for k in self._images if k <= index - 2]:
                del self._images[k]
            self._cond.notify_all()

    def status(self) -> dict[str, dict]:
        return self.inner.status()

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify_all()
        self.inner.close()


class ResultTap:
    """An observer plugin collecting the pad's :class:`FrameResult` objects (newest last).

    ``keep`` bounds the backlog; when the game draws only the latest frame,
    older ones are simply replaced. Thread-safe: the hook runs on the pad's
    worker thread, :meth:`take` on the game's.
    """

    def __init__(self, *, keep: int = 256) -> None:
        self._results: deque[Any] = deque(maxlen=keep)
        self._lock = threading.Lock()
        self.count = 0

    @bodypad.hookimpl
    def bodypad_on_frame(self, result: Any) -> None:
        with self._lock:
            self._results.append(result)
            self.count += 1

    def take(self) -> list[Any]:
        """Every result collected since the last call, oldest first."""
        with self._lock:
            out = list(self._results)
            self._results.clear()
        return out
