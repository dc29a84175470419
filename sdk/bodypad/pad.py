"""The device: ``bodypad.open(...)`` → a :class:`Pad` that emits events, like a gamepad.

Pygame-like verbs on the game's thread — :meth:`Pad.poll` (non-blocking),
:meth:`Pad.wait`, iteration, :meth:`Pad.peek`, :attr:`Pad.state`,
:meth:`Pad.close` — while capture and processing run on background
threads, so the game loop never blocks:

- the **capture** thread reads frame sets from the backend into a small
  queue (``PadConfig.frame_queue_size``). For a *live* source the oldest
  waiting set is dropped when the queue is full, and the segmentation
  thread always takes the newest waiting set (stale frames are dropped, not
  queued: a set never waits behind an older one, so latency stays one
  processing time; drops are counted and reported as ``frames_dropped``).
  A recording or the synthetic world is read in lock-step: every frame is
  processed.
- the **segmentation** thread computes the silhouettes of frame set N+1
  (``Pipeline.segment``, itself spreading the cameras over the cores) while
- the **processing** thread carves, fits and interprets frame set N
  (``Pipeline.finish``), derives device events (camera, player, tracking),
  calls the observer hooks and queues the events. Frame sets stay in order
  and each stage's state is touched by one thread only, so the results are
  those of ``Pipeline.process`` called frame by frame (tested). A pipeline
  without the two halves (a custom ``pipeline=`` factory) is run whole on
  the processing thread.

The event queue is bounded (``PadConfig.event_queue_size``); when full the
oldest event is discarded and the next poll starts with an
``events_overflow`` event saying how many. Nothing is dropped silently.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections import deque
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

import numpy as np

from bodypad.capture.backend import Backend, FrameSet
from bodypad.errors import BodypadError, DeviceClosedError, SourceError
from bodypad.models.camera import Rig
from bodypad.models.config import PadConfig, load_config
from bodypad.models.events import BaseEvent, EventsOverflowEvent, FramesDroppedEvent, PluginDisabledEvent
from bodypad.device_events import DeviceEvents
from bodypad.models.pose import Pose
from bodypad.models.skeleton import SkeletonFrame

__all__ = ["open", "Pad", "PadState", "DeviceEvents", "DEFAULT_SOURCE"]

log = logging.getLogger(__name__)

DEFAULT_SOURCE = "synthetic://"

_END = object()


@dataclass(frozen=True)
class PadState:
    """The latest polled state of a pad (replaced atomically each frame; read it any time).

    ``skeleton``: the latest :class:`SkeletonFrame` (world metres), or ``None``
    before the first frame; ``tracking``: ``"starting"``, ``"tracked"``,
    ``"lost"``, ``"empty"`` or ``"ambiguous"``; ``cameras``: camera name →
    status dict with at least ``connected``.
    """

    frame: int = -1
    t: float = 0.0
    skeleton: SkeletonFrame | None = None
    pose: Pose | None = None
    tracking: str = "starting"
    player_present: bool = False
    cameras: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    frames_processed: int = 0
    frames_dropped: int = 0
    events_overflowed: int = 0
    running: bool = True
    latency_s: float | None = None

    @property
    def joints(self) -> dict[str, tuple[float, float, float]]:
        """Point name → (x, y, z) metres, world; empty when not tracked."""
        return dict(self.skeleton.joints) if self.skeleton is not None else {}

    @property
    def tracked(self) -> bool:
        return self.tracking == "tracked"


class _Observers:
    """Calls the ``bodypad_on_event`` / ``bodypad_on_frame`` hooks, isolating plugins that raise."""

    def __init__(self, pm: Any) -> None:
        self.pm = pm
        self.disabled: dict[str, str] = {}

    def call(self, hook: str, pad: "Pad", t: float, frame: int, **kwargs: Any) -> list[PluginDisabledEvent]:
        if self.pm is None:
            return []
        out = []
        for impl in getattr(self.pm.hook, hook).get_hookimpls():
            name = impl.plugin_name
            if name in self.disabled:
                continue
            args = {k: v for k, v in {**kwargs, "pad": pad}.items() if k in impl.argnames}
            try:
                impl.function(**args)
            except Exception as exc:  # isolate: report once, disable, keep running
                self.disabled[name] = f"{type(exc).__name__}: {exc}"
                log.warning("plugin %r raised in %s and is disabled for this pad: %s", name, hook, self.disabled[name])
                out.append(PluginDisabledEvent(t=float(t), frame=int(frame), plugin=name, hook=hook, error=self.disabled[name]))
        return out


class Pad:
    """A running body-tracking input device. Make one with :func:`bodypad.open`.

    Use as a context manager (``with bodypad.open(...) as pad:``); verbs used
    after :meth:`close` raise :class:`bodypad.DeviceClosedError`.
    """

    def __init__(self, backend: Backend, *, pipeline: Any, config: PadConfig, registry: Any = None,
                 grammars: Sequence[Any] = (), owns_backend: bool = True, pipelined: bool = True) -> None:
        self.backend = backend
        self.pipeline = pipeline
        self.config = config
        self.registry = registry
        self.rig: Rig = backend.rig
        self.live: bool = bool(getattr(backend, "live", False))
        self.fps: float = float(getattr(backend, "fps", 25.0))
        self.grammars = [g.name for g in grammars]
        self._owns_backend = owns_backend
        self._observers = _Observers(getattr(registry, "pm", None))
        self._backend_events = callable(getattr(backend, "pop_events", None))
        self._device = DeviceEvents(self.rig.names, cameras=not self._backend_events)
        self._events: deque[BaseEvent] = deque()
        self._cond = threading.Condition()
        self._overflow = 0
        self._overflow_total = 0
        self._frames: queue.Queue = queue.Queue(maxsize=config.frame_queue_size)
        self._split = bool(pipelined and callable(getattr(pipeline, "segment", None))
                           and callable(getattr(pipeline, "finish", None)))
        # Segmented sets waiting for the processing thread: one, so segmentation runs at most one set ahead.
        self._segmented: queue.Queue = queue.Queue(maxsize=1)
        # Sets the segmentation workers may have in hand at once (Pipeline.segments_ahead): more than one only
        # for sources that wait for the pad (recordings, lock-step): a live set must not wait behind another.
        self._ahead = (min(config.segment_ahead, int(getattr(pipeline, "segments_ahead", 1)))
                       if self._split and not self.live and callable(getattr(pipeline, "segment_submit", None))
                       else 1)
        self._dropped = 0          # by the capture thread (queue full)
        self._dropped_stale = 0    # by the segmentation thread (a newer set was waiting)
        self._dropped_reported = 0
        self._stop = threading.Event()
        self._ended = False
        self._closed = False
        self._error: BaseException | None = None
        self._state = PadState(cameras={n: {"connected": False} for n in self.rig.names})
        self._capture = threading.Thread(target=self._capture_loop, name="bodypad-capture", daemon=True)
        self._segmenter = threading.Thread(target=self._segment_loop, name="bodypad-segment", daemon=True)
        self._worker = threading.Thread(target=self._process_loop, name="bodypad-process", daemon=True)
        self._capture.start()
        if self._split:
            self._segmenter.start()
        self._worker.start()

    # --- the game's verbs -------------------------------------------------------------------

    def poll(self) -> list[BaseEvent]:
        """All pending events, oldest first; never blocks (like ``pygame.event.get()``)."""
        self._check_open()
        with self._cond:
            out = self._take_overflow()
            out.extend(self._events)
            self._events.clear()
        self._raise_error()
        return out

    def wait(self, timeout: float | None = None) -> BaseEvent | None:
        """The next event, waiting up to ``timeout`` seconds (``None``: until one comes).

        Returns ``None`` on timeout, or when the source has ended and no event is left.
        """
        self._check_open()
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._cond:
            while not self._events and not self._overflow:
                if self._ended or self._closed:  # a failure ends the pad too: its error is raised below
                    break
                left = None if deadline is None else deadline - time.monotonic()
                if left is not None and left <= 0:
                    break
                self._cond.wait(left if left is not None else 0.5)
            over = self._take_overflow()
            ev = over[0] if over else (self._events.popleft() if self._events else None)
        if ev is None:
            self._raise_error()
        return ev

    def peek(self) -> list[BaseEvent]:
        """The pending events, without removing them."""
        self._check_open()
        with self._cond:
            return list(self._events)

    def __iter__(self) -> Iterator[BaseEvent]:
        """Events as they come, until the source ends (a live source: until :meth:`close`)."""
        while not self._closed:
            ev = self.wait()
            if ev is None:
                return
            yield ev

    @property
    def state(self) -> PadState:
        """The latest :class:`PadState` (skeleton, pose, tracking, cameras, counters)."""
        return self._state

    @property
    def ended(self) -> bool:
        """True once a finite source has delivered its last frame and it was processed."""
        return self._ended

    @property
    def closed(self) -> bool:
        return self._closed

    def close(self) -> None:
        """Stop the threads and release the cameras. Idempotent."""
        if self._closed:
            return
        self._stop.set()
        with self._cond:
            self._closed = True
            self._cond.notify_all()
        self._capture.join(timeout=5.0)
        if self._owns_backend:
            try:
                self.backend.close()
            except Exception as exc:  # closing must not raise over the game's own exception
                log.warning("closing the source failed: %s", exc)
        if self._split:
            self._segmenter.join(timeout=5.0)
        self._worker.join(timeout=5.0)
        close = getattr(self.pipeline, "close", None)
        if callable(close) and not self._worker.is_alive() and not self._segmenter.is_alive():
            close()  # the pipeline's helper threads (a thread still busy keeps them until the pad is collected)
        self._state = replace(self._state, running=False)

    def __enter__(self) -> "Pad":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        s = self._state
        return (f"<Pad cameras={len(self.rig)} live={self.live} frame={s.frame} tracking={s.tracking!r}"
                f"{' closed' if self._closed else ''}>")

    # --- internals --------------------------------------------------------------------------

    def _check_open(self) -> None:
        if self._closed:
            raise DeviceClosedError("this pad is closed; open a new one with bodypad.open()")

    def _raise_error(self) -> None:
        # A failure on any thread winds the pipeline down (the end marker flows on to the
        # processing thread), so the error is raised only once the pad has ended: every set
        # before the failing one is finished and its events delivered first, and ``ended``
        # is already true when the game sees the exception.
        if not self._ended:
            return
        err, self._error = self._error, None
        if err is not None:
            raise err

    def _take_overflow(self) -> list[BaseEvent]:
        if not self._overflow:
            return []
        n, self._overflow = self._overflow, 0
        return [EventsOverflowEvent(t=self._state.t, frame=self._state.frame, count=n)]

    def _push(self, events: Sequence[BaseEvent]) -> None:
        if not events:
            return
        cap = self.config.event_queue_size
        with self._cond:
            for ev in events:
                if len(self._events) >= cap:
                    self._events.popleft()
                    self._overflow += 1
                    self._overflow_total += 1
                self._events.append(ev)
            self._cond.notify_all()

    def _emit(self, events: Sequence[BaseEvent]) -> None:
        out: list[BaseEvent] = []
        for ev in events:
            out.append(ev)
            out.extend(self._observers.call("bodypad_on_event", self, ev.t, ev.frame, event=ev))
        self._push(out)

    def _capture_loop(self) -> None:
        try:
            while not self._stop.is_set():
                try:
                    fs = self.backend.read(timeout=0.5)
                except TimeoutError:
                    continue
                if fs is None:
                    break
                if not self.live:
                    while not self._stop.is_set():
                        try:
                            self._frames.put(fs, timeout=0.2)
                            break
                        except queue.Full:
                            continue
                    continue
                while True:  # live: newest wins, stale sets are dropped and counted
                    try:
                        self._frames.put_nowait(fs)
                        break
                    except queue.Full:
                        try:
                            self._frames.get_nowait()
                            self._dropped += 1
                        except queue.Empty:
                            pass
        except BaseException as exc:  # reported on the game's thread by the next verb
            log.error("source failed: %s", exc)
            self._error = exc
        finally:
            while True:
                try:
                    self._frames.put(_END, timeout=0.2)
                    break
                except queue.Full:
                    if self._stop.is_set():
                        try:
                            self._frames.get_nowait()
                        except queue.Empty:
                            pass

    def _put(self, q: queue.Queue, item: Any) -> None:
        """Put, waiting while the consumer is busy; on close, make room (nobody consumes any more)."""
        while True:
            try:
                q.put(item, timeout=0.2)
                return
            except queue.Full:
                if self._stop.is_set():
                    try:
                        q.get_nowait()
                    except queue.Empty:
                        pass

    def _next_frames(self, wait: bool = True) -> tuple[Any, bool]:
        """``(frame set or None, ended)``: the next set to process — for a live source the newest waiting.
        ``wait=False``: only one already waiting."""
        try:
            fs = self._frames.get(timeout=0.2) if wait else self._frames.get_nowait()
        except queue.Empty:
            return None, False
        if fs is _END:
            return None, True
        while self.live:
            try:
                newer = self._frames.get_nowait()
            except queue.Empty:
                break
            if newer is _END:
                return fs, True
            self._dropped_stale += 1  # only this thread counts these
            fs = newer
        return fs, False

    def _segment_loop(self) -> None:
        try:
            if self._ahead > 1:
                self._segment_ahead_loop()
                return
            ended = False
            while not ended and not self._stop.is_set():
                fs, ended = self._next_frames()
                if fs is not None:
                    self._put(self._segmented, (fs, self.pipeline.segment(fs)))
        except BaseException as exc:
            log.error("pad segmentation failed: %s: %s", type(exc).__name__, exc)
            self._error = exc
        finally:
            self._put(self._segmented, _END)

    def _segment_ahead_loop(self) -> None:
        """Segmentation with up to ``self._ahead`` sets in the worker processes' hands: the next set is
        submitted as soon as it is there, so a worker that is done with its cameras of one set starts on the
        next while the other is still busy; sets are collected and handed on in order."""
        pipe, in_hand, ended = self.pipeline, 0, False
        while not self._stop.is_set():
            if in_hand < self._ahead and not ended:
                fs, ended = self._next_frames(wait=in_hand == 0)
                if fs is not None:
                    try:
                        pipe.segment_submit(fs)
                    except BaseException:
                        for _ in range(in_hand):  # the sets before the bad one are still processed
                            seg = pipe.segment_collect()
                            self._put(self._segmented, (seg.fs, seg))
                        raise
                    in_hand += 1
                    continue
            if in_hand == 0:
                if ended:
                    return
                continue
            seg = pipe.segment_collect()
            in_hand -= 1
            self._put(self._segmented, (seg.fs, seg))

    def _next_work(self) -> tuple[Any, bool]:
        """``(work or None, ended)``: a segmented set (split pipeline) or a frame set (whole pipeline)."""
        if not self._split:
            return self._next_frames()
        try:
            work = self._segmented.get(timeout=0.2)
        except queue.Empty:
            return None, False
        return (None, True) if work is _END else (work, False)

    def _process_loop(self) -> None:
        try:
            ended = False
            while not ended and not self._stop.is_set():
                work, ended = self._next_work()
                if work is None:
                    if not ended and self._backend_events:  # no frames at all (every camera lost): say why
                        self._emit(self.backend.pop_events())
                    continue
                if self._split:
                    fs, half = work
                    self._process(fs, self.pipeline.finish(half))
                else:
                    self._process(work, self.pipeline.process(work))
        except BaseException as exc:
            log.error("pad processing failed: %s: %s", type(exc).__name__, exc)
            self._error = exc
        finally:
            with self._cond:
                self._ended = True
                self._cond.notify_all()
            self._state = replace(self._state, running=False)

    def _process(self, fs: FrameSet, res: Any) -> None:
        events: list[BaseEvent] = []
        dropped = self._dropped + self._dropped_stale
        if dropped > self._dropped_reported:
            events.append(FramesDroppedEvent(t=fs.t, frame=fs.index, count=dropped - self._dropped_reported, reason="stale"))
            self._dropped_reported = dropped
        if self._backend_events:  # camera hot-plug and capture drops, as the backend saw them
            events.extend(self.backend.pop_events())
        status = self.backend.status() if hasattr(self.backend, "status") else {}
        fit = res.fit
        events.extend(self._device.step(fs.index, fs.t, fs.present, fit, status))
        events.extend(res.events)
        tracked = bool(fit is not None and fit.tracked)
        skel = SkeletonFrame.from_array(fs.index, fs.t, np.asarray(fit.joints) if tracked else None,
                                        None if not tracked else np.clip(np.nan_to_num(np.asarray(fit.confidence, dtype=float)), 0, 1),
                                        tracked=tracked)
        cams = {n: {**dict(status.get(n, {})), "connected": bool(self._device.connected[c])}
                for c, n in enumerate(self.rig.names)}
        self._state = PadState(
            frame=fs.index, t=fs.t, skeleton=skel, pose=res.pose if tracked else None,
            tracking=str(getattr(fit, "state", "empty")) if fit is not None else "empty",
            player_present=self._device.present, cameras=cams,
            frames_processed=self._state.frames_processed + 1, frames_dropped=dropped,
            events_overflowed=self._overflow_total, running=True,
            latency_s=(time.perf_counter() - fs.arrival) if fs.arrival else None,
        )
        self._emit(events)
        disabled = self._observers.call("bodypad_on_frame", self, fs.t, fs.index, result=res)
        self._push(disabled)
        if self._overflow_total != self._state.events_overflowed:  # this frame's own events overflowed too
            self._state = replace(self._state, events_overflowed=self._overflow_total)


def _load_rig(rig: Any) -> Rig | None:
    """A :class:`Rig` from a rig object or any calibration file ``bodypad.io.rigfile.load_rig`` reads."""
    if rig is None or isinstance(rig, Rig):
        return rig
    from bodypad.io.rigfile import load_rig

    return load_rig(Path(rig))


def _split_scheme(source: str) -> str:
    if "://" not in source:
        raise SourceError("a source is a URI like 'synthetic://' or 'recorded://…'", field="source",
                          expected="scheme://…", got=source)
    return source.split("://", 1)[0].lower()


def open(source: "str | Backend" = DEFAULT_SOURCE, *, rig: "Rig | str | Path | None" = None,
         grammar: Any = None, config: "PadConfig | dict | str | Path | None" = None,
         plugins: Sequence[Any] = (), registry: Any = None,
         pipeline: "Callable[..., Any] | None" = None) -> Pad:
    """Open a pad on a source and start tracking.

    :param source: a URI resolved by a camera-backend plugin
        (``"synthetic://?subject=man&motion=session"``, ``"recorded://…"``,
        live cameras), or a :class:`bodypad.capture.Backend` object.
    :param rig: the calibrated cameras (a :class:`Rig` or a rig file) for
        backends that need one; the backend's own rig is used otherwise.
    :param grammar: what turns poses into commands: ``None`` (the ``default``
        grammar: Y-pose → ``"yes"``, bow → ``"exit"``), a registered grammar
        name, a grammar file (TOML/JSON), a :class:`bodypad.Grammar`, or a list.
    :param config: a :class:`PadConfig`, a dict, or a config file path.
    :param plugins: extra plugin objects (observers, grammars, backends) for this pad.
    :param registry: a ready :class:`bodypad.plugins.Registry` (default: a fresh one).
    :param pipeline: advanced/testing: ``pipeline(rig, config, registry, interpreter=...)``
        making the per-frame pipeline (default :class:`bodypad.pipeline.run.Pipeline`).
    :raises bodypad.SourceError: the source cannot be opened.
    :raises bodypad.GrammarError, bodypad.ConfigError: bad grammar or config.

    >>> with bodypad.open("synthetic://?motion=session") as pad:   # doctest: +SKIP
    ...     for ev in pad:
    ...         if ev.type == "command" and ev.name == "exit":
    ...             break
    """
    from bodypad.pipeline.grammars import resolve_grammars
    from bodypad.pipeline.interpret import Interpreter
    from bodypad.plugins import make_plugin_manager

    cfg = load_config(config)
    reg = registry if registry is not None else make_plugin_manager(plugins)
    grammars = resolve_grammars(grammar, registry=reg, config=cfg.interpret)
    rig_obj = _load_rig(rig)
    if isinstance(source, Backend):
        backend, owns = source, False
    elif isinstance(source, str):
        factory = reg.backend(_split_scheme(source))
        try:
            backend = factory(source, rig=rig_obj, config=cfg)
        except BodypadError:
            raise
        except (OSError, ValueError) as exc:
            raise SourceError(f"cannot open source: {exc}", field="source", got=source) from exc
        owns = True
    else:
        raise SourceError("unsupported source", field="source", expected="a URI string or a Backend",
                          got=type(source).__name__)
    try:
        interp = Interpreter(cfg.interpret, grammars)
        if pipeline is None:
            from bodypad.pipeline.run import Pipeline as pipeline  # noqa: N813
        pipe = pipeline(backend.rig, cfg, reg, interpreter=interp)
        return Pad(backend, pipeline=pipe, config=cfg, registry=reg, grammars=grammars, owns_backend=owns)
    except BaseException:
        if owns:
            backend.close()
        raise

