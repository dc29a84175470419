"""Software synchronisation: per-camera frames → sets grouped by arrival time.

Cheap cameras cannot be triggered together, so bodypad groups frames by the
monotonic time they *arrived* (stamped by each camera's capture thread). The
rule, with ``tol = CaptureConfig.sync_tolerance_s``:

* The oldest buffered frame of any camera opens a window ``[t0, t0 + tol]``;
  each camera contributes its first buffered frame inside the window. So the
  frames of one set are never further apart than ``tol``.
* The window closes when every camera has a frame in it, or when
  ``now > t0 + tol + sync_margin_s`` (no frame stamped inside it can still
  come). A set missing cameras is then emitted with ``None`` for them
  (``incomplete="carve"``) or dropped (``"drop"``); a set with fewer than
  ``min_cameras`` present is always dropped.
* A frame stamped inside a window already closed on timeout is *late*, one
  stamped no later than its camera's previous frame is *out of order*, and a
  repeated sequence number is a *duplicate*: each is dropped and counted,
  never mixed into a set. A camera whose buffer overflows loses its oldest
  frame (*overflow*).

Every pushed frame ends up in exactly one emitted set or in exactly one drop
counter of its camera, so ``frames_in == frames_used + sum(drops)`` per
camera once flushed (plus :meth:`Synchronizer.buffered` before). ``missing`` counts the sets (emitted or dropped) a camera was absent
from.

:class:`Synchronizer` is a plain object with an explicit clock (``now``), so
it is tested with simulated time; the live backend wraps it with a lock.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass, field

import numpy as np

from bodypad.models.config.capture import CaptureConfig

__all__ = ["TimedFrame", "SyncedSet", "CameraSyncStats", "Synchronizer", "DROP_REASONS"]

DROP_REASONS = ("late", "out_of_order", "duplicate", "overflow", "incomplete")
"""Why a camera's own frame was dropped (keys of :attr:`CameraSyncStats.drops`)."""


@dataclass(frozen=True)
class TimedFrame:
    """One camera's frame as it arrived.

    ``t`` is the arrival time, seconds on the monotonic clock
    (``time.perf_counter()``); ``seq`` the camera's own frame counter
    (0-based, increasing); ``image`` an (H, W, 3) uint8 BGR array.
    """

    camera: int
    seq: int
    t: float
    image: np.ndarray


@dataclass(frozen=True)
class SyncedSet:
    """A set of frames, one slot per camera (``None`` = absent).

    ``t`` is the arrival time of its earliest frame (the window's start, as
    the recorded-input backend defines a set's time when it regroups a
    recording by timestamps); ``spread`` the span max − min of the arrival
    times (≤ the tolerance), seconds.
    """

    index: int
    t: float
    frames: tuple[TimedFrame | None, ...]

    @property
    def spread(self) -> float:
        ts = [f.t for f in self.frames if f is not None]
        return max(ts) - min(ts) if ts else 0.0

    @property
    def present(self) -> tuple[bool, ...]:
        return tuple(f is not None for f in self.frames)


@dataclass
class CameraSyncStats:
    """Running counters of one camera; ``skew_s`` is its mean offset (EMA) from the mean time of its sets."""

    frames_in: int = 0
    frames_used: int = 0
    missing: int = 0
    drops: dict[str, int] = field(default_factory=lambda: {r: 0 for r in DROP_REASONS})
    skew_s: float = 0.0
    arrivals: collections.deque = field(default_factory=lambda: collections.deque(maxlen=64))
    last_t: float = float("-inf")
    last_seq: int = -1

    @property
    def fps(self) -> float:
        """Arrival rate over the last (up to) 64 frames, frames per second (0 if unknown)."""
        a = self.arrivals
        if len(a) < 2 or a[-1] <= a[0]:
            return 0.0
        return (len(a) - 1) / (a[-1] - a[0])

    def as_dict(self) -> dict:
        return {
            "fps": round(self.fps, 3),
            "frames": self.frames_in,
            "used": self.frames_used,
            "missing": self.missing,
            "drops": sum(self.drops.values()),
            "drops_by_reason": dict(self.drops),
            "skew_s": self.skew_s,
        }


class Synchronizer:
    """Groups timestamped frames of ``n_cameras`` cameras into sets (see the module doc).

    Not thread-safe: the caller serialises :meth:`push` and :meth:`pop_ready`.
    """

    def __init__(self, n_cameras: int, config: CaptureConfig | None = None) -> None:
        if n_cameras < 1:
            raise ValueError(f"n_cameras must be at least 1, got {n_cameras}")
        self.config = config or CaptureConfig()
        self.n = n_cameras
        self.stats = [CameraSyncStats() for _ in range(n_cameras)]
        self._buf: list[collections.deque[TimedFrame]] = [collections.deque() for _ in range(n_cameras)]
        self._closed_until = float("-inf")  # end of the last closed window
        self._next_index = 0
        self.sets_emitted = 0
        self.sets_dropped = 0
        self._skew_alpha = 0.1

    @property
    def min_present(self) -> int:
        return min(self.config.min_cameras, self.n)

    def push(self, frame: TimedFrame) -> str | None:
        """Buffer a frame; returns the drop reason if it was dropped at once, else ``None``."""
        c = frame.camera
        if not 0 <= c < self.n:
            raise ValueError(f"camera index {c} out of range 0..{self.n - 1}")
        st = self.stats[c]
        st.frames_in += 1
        reason = None
        if frame.seq == st.last_seq:
            reason = "duplicate"
        elif frame.seq < st.last_seq or frame.t <= st.last_t:
            reason = "out_of_order"
        elif frame.t <= self._closed_until:
            reason = "late"
        if reason is not None:
            st.drops[reason] += 1
            return reason
        st.last_seq = frame.seq
        st.last_t = frame.t
        st.arrivals.append(frame.t)
        buf = self._buf[c]
        buf.append(frame)
        while len(buf) > self.config.buffer_frames:
            buf.popleft()
            st.drops["overflow"] += 1
        return None

    def pop_ready(self, now: float) -> list[SyncedSet]:
        """Close every window that can be closed at time ``now``; the emitted sets, oldest first."""
        out: list[SyncedSet] = []
        tol = self.config.sync_tolerance_s
        while True:
            heads = [b[0].t for b in self._buf if b]
            if not heads:
                return out
            t0 = min(heads)
            end = t0 + tol
            chosen: list[TimedFrame | None] = []
            for b in self._buf:
                pick = b[0] if b and b[0].t <= end else None
                chosen.append(pick)
            complete = all(f is not None for f in chosen)
            if not complete and now <= end + self.config.sync_margin_s:
                return out
            for c, f in enumerate(chosen):
                if f is not None:
                    self._buf[c].popleft()
            # After a timeout, nothing stamped inside the window may join a later set;
            # after a complete set, every camera's next frame is newer than its pick anyway.
            self._closed_until = max(self._closed_until, t0 if complete else end)
            s = self._close(chosen)
            if s is not None:
                out.append(s)

    def flush(self) -> list[SyncedSet]:
        """Close every remaining window (end of stream)."""
        return self.pop_ready(float("inf"))

    def _close(self, chosen: list[TimedFrame | None]) -> SyncedSet | None:
        n_present = sum(f is not None for f in chosen)
        for c, f in enumerate(chosen):
            if f is None:
                self.stats[c].missing += 1
        keep = n_present >= self.min_present and (n_present == self.n or self.config.incomplete == "carve")
        if not keep:
            self.sets_dropped += 1
            for f in chosen:
                if f is not None:
                    self.stats[f.camera].drops["incomplete"] += 1
            return None
        ts = [f.t for f in chosen if f is not None]
        mean = float(np.mean(ts))
        for f in chosen:
            if f is not None:
                st = self.stats[f.camera]
                st.frames_used += 1
                st.skew_s += self._skew_alpha * ((f.t - mean) - st.skew_s)
        s = SyncedSet(index=self._next_index, t=min(ts), frames=tuple(chosen))
        self._next_index += 1
        self.sets_emitted += 1
        return s

    def buffered(self, c: int) -> int:
        """Frames of camera ``c`` waiting in the buffer (not yet in a set nor dropped)."""
        return len(self._buf[c])

    def camera_stats(self, c: int) -> dict:
        """Camera ``c``'s counters as a plain dict (for ``Backend.status()``)."""
        return self.stats[c].as_dict()
