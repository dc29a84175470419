"""A live multi-camera backend: one capture thread per camera, software sync, hot-plug events.

Building blocks, from the bottom:

* a **grabber** is one opened camera: ``read() -> (H, W, 3) uint8 BGR | None``
  (``None``: the stream failed or ended) and ``close()``, plus ``granted``,
  what the camera actually agreed to (size, fps, pixel format).
  :func:`open_videocapture` makes one from OpenCV (USB devices, files, HTTP
  MJPEG, RTSP); tests pass their own.
* a :class:`CameraReader` runs one camera's capture thread: opens it through
  an ``open_fn() -> grabber``, stamps every frame with ``time.perf_counter()``
  the moment ``read()`` returns it, reconnects with backoff when the camera
  is lost, and reports connected/lost transitions.
* :class:`LiveBackend` (``live = True``) feeds all readers into a
  :class:`~bodypad.capture.sync.Synchronizer` and hands out
  :class:`~bodypad.capture.FrameSet` objects.

Events for the pad: :meth:`LiveBackend.pop_events` returns (and clears) the
``camera_connected`` / ``camera_lost`` / ``frames_dropped`` events (models of
``bodypad.models.events``) since the last call; :meth:`LiveBackend.status`
gives per-camera ``connected``, ``fps``, ``drops`` (and ``drops_by_reason``),
``missing``, ``skew_s``, ``granted``, ``reconnects`` and ``reason`` (why it is
not connected) for the pad's state.

Time: every time a live backend gives out — ``FrameSet.t`` (the arrival of
the set's earliest frame), ``FrameSet.meta["frame_t"]`` (each camera's
frame arrival), event ``t`` — is seconds since the backend opened on the
monotonic clock (``time.perf_counter``); ``FrameSet.arrival`` is the
absolute ``perf_counter()`` of the set's last frame, for latency.
"""

from __future__ import annotations

import collections
import logging
import threading
import time
from typing import Any, Callable, Protocol, Sequence

import numpy as np

from bodypad.capture.backend import Backend, FrameSet
from bodypad.capture.sync import DROP_REASONS, SyncedSet, Synchronizer, TimedFrame
from bodypad.errors import SourceError
from bodypad.models.base import validate_model
from bodypad.models.camera import CameraSpec, Rig
from bodypad.models.config.capture import CaptureConfig
from bodypad.models.events import CameraConnectedEvent, CameraLostEvent, FramesDroppedEvent

__all__ = [
    "Grabber", "CvGrabber", "open_videocapture", "CameraReader", "LiveBackend", "placeholder_rig",
    "capture_config", "split_devices", "fourcc_str", "OPTION_KEYS",
]

log = logging.getLogger(__name__)


class Grabber(Protocol):
    """One opened camera (see the module doc)."""

    granted: dict[str, Any]

    def read(self) -> np.ndarray | None: ...

    def close(self) -> None: ...


OpenFn = Callable[[], Grabber]


def _bgr(img: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 BGR from what a capture returns (gray, BGRA, or already BGR)."""
    if img.dtype != np.uint8:
        img = np.clip(img, 0, 255).astype(np.uint8)
    if img.ndim == 2:
        return np.repeat(img[:, :, None], 3, axis=2)
    if img.shape[2] == 4:
        return np.ascontiguousarray(img[:, :, :3])
    return img


class CvGrabber:
    """A :class:`Grabber` over ``cv2.VideoCapture``."""

    def __init__(self, cap: Any, granted: dict[str, Any]) -> None:
        self._cap = cap
        self.granted = granted

    def read(self) -> np.ndarray | None:
        ok, img = self._cap.read()
        if not ok or img is None or img.size == 0:
            return None
        return _bgr(img)

    def close(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None

    def __enter__(self) -> "CvGrabber":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def fourcc_str(code: float) -> str:
    """The four characters of an OpenCV FOURCC property value (``"MJPG"``), or ``""``."""
    c = int(code)
    s = "".join(chr((c >> (8 * i)) & 0xFF) for i in range(4))
    return s if s.isprintable() and s.strip() else ""


def open_videocapture(target: "int | str", *, config: CaptureConfig, api: int | None = None,
                      request: bool = True, label: str | None = None) -> CvGrabber:
    """Open ``target`` (a device index, a device path, a file or a stream URL) with OpenCV.

    With ``request`` (cameras), asks for ``config.fourcc`` (``"auto"``: MJPG
    above 640×480, where raw YUYV would not fit USB 2 bandwidth), width,
    height and fps, in that order (V4L2 wants the format first), and reports
    what was granted in ``grabber.granted`` (``width``, ``height``, ``fps``,
    ``fourcc``, and ``requested``), warning when it differs from the request.
    Raises :class:`SourceError` when the target does not open.
    """
    import cv2  # noqa: PLC0415 - heavy; only when a camera is opened

    params = [cv2.CAP_PROP_OPEN_TIMEOUT_MSEC, int(config.open_timeout_s * 1000),
              cv2.CAP_PROP_READ_TIMEOUT_MSEC, int(config.read_timeout_s * 1000)]
    cap = cv2.VideoCapture(target, cv2.CAP_ANY if api is None else api, params)
    name = label or str(target)
    if not cap.isOpened():
        cap.release()
        raise SourceError(f"cannot open camera {name}", field="source", expected="a connected camera or stream",
                          got=str(target))
    requested: dict[str, Any] = {}
    if request:
        w, h = config.width, config.height
        fourcc = config.fourcc
        if fourcc == "auto":
            fourcc = "MJPG" if (w or 0) * (h or 0) > 640 * 480 else None
        if fourcc:
            requested["fourcc"] = fourcc
            cap.set(cv2.CAP_PROP_FOURCC, cv2.VideoWriter_fourcc(*fourcc))
        if w:
            requested["width"] = w
            cap.set(cv2.CAP_PROP_FRAME_WIDTH, w)
        if h:
            requested["height"] = h
            cap.set(cv2.CAP_PROP_FRAME_HEIGHT, h)
        if config.fps:
            requested["fps"] = config.fps
            cap.set(cv2.CAP_PROP_FPS, config.fps)
    granted: dict[str, Any] = {
        "width": int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), "height": int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT)),
        "fps": float(cap.get(cv2.CAP_PROP_FPS)), "fourcc": fourcc_str(cap.get(cv2.CAP_PROP_FOURCC)),
        "backend": cap.getBackendName(), "requested": requested,
    }
    differs = {k: (v, granted[k]) for k, v in requested.items()
               if granted.get(k) not in (None, 0, "") and granted[k] != v and not (k == "fps" and abs(granted[k] - v) < 0.5)}
    if differs:
        log.warning("camera %s: asked for %s, got %s", name, {k: a for k, (a, _) in differs.items()},
                    {k: b for k, (_, b) in differs.items()})
    return CvGrabber(cap, granted)


class CameraReader:
    """One camera's capture thread (see the module doc). Use as a context manager, or start()/close().

    :param index: the camera's position in the rig (image order).
    :param name: its name, for events and logs.
    :param open_fn: opens the camera; raises when it cannot (any exception = not connected).
    :param on_frame: called on the capture thread with every :class:`TimedFrame`.
    :param on_change: called on the capture thread with ``(connected: bool, reason: str)``
        at each transition: connected at the first frame after an open (a camera
        that opens but delivers nothing is not connected), lost when frames stop
        or the first open fails. A camera that keeps failing is reported once.
    """

    def __init__(self, index: int, name: str, open_fn: OpenFn, *, on_frame: Callable[[TimedFrame], None],
                 on_change: Callable[[bool, str], None] | None = None, config: CaptureConfig | None = None,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        self.index, self.name = index, name
        self._open_fn, self._on_frame = open_fn, on_frame
        self._on_change = on_change or (lambda connected, reason: None)
        self.config = config or CaptureConfig()
        self._clock = clock
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.connected = False
        self.granted: dict[str, Any] = {}
        self.reconnects = 0
        self.error = ""
        self.frames = 0

    def start(self) -> "CameraReader":
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name=f"bodypad-cam-{self.name}", daemon=True)
            self._thread.start()
        return self

    def _run(self) -> None:
        backoff = self.config.reconnect_s
        told_lost = False
        seq = 0
        while not self._stop.is_set():
            try:
                grabber = self._open_fn()
            except Exception as exc:  # noqa: BLE001 - any failure to open is "not connected"
                self.error = f"cannot open: {exc}"
                if not told_lost:
                    told_lost = True
                    self._on_change(False, self.error)
                self._stop.wait(backoff)
                backoff = min(backoff * 2, 8 * self.config.reconnect_s)
                continue
            self.granted = dict(getattr(grabber, "granted", {}) or {})
            got_frame = False
            reason = "stopped"
            try:
                while not self._stop.is_set():
                    img = grabber.read()
                    if img is None:
                        reason = "no frame (stream ended or timed out)"
                        break
                    t = self._clock()
                    if not got_frame:  # connected means frames flow, not merely "it opened"
                        got_frame = True
                        if told_lost or self.frames:
                            self.reconnects += 1
                        self.connected, told_lost, self.error = True, False, ""
                        backoff = self.config.reconnect_s
                        self._on_change(True, "")
                    self._on_frame(TimedFrame(camera=self.index, seq=seq, t=t, image=img))
                    seq += 1
                    self.frames += 1
            except Exception as exc:  # noqa: BLE001 - a failing camera is lost, not fatal
                reason = f"{type(exc).__name__}: {exc}"
            finally:
                try:
                    grabber.close()
                except Exception:  # noqa: BLE001
                    log.debug("closing camera %s failed", self.name, exc_info=True)
            self.connected = False
            if self._stop.is_set():
                break
            if got_frame:
                self.error = reason
                log.warning("camera %s lost: %s", self.name, reason)
            else:
                self.error = f"opened, but no frame came: {reason}"
                backoff = min(backoff * 2, 8 * self.config.reconnect_s)
            if not told_lost:
                told_lost = True
                self._on_change(False, self.error)
            self._stop.wait(backoff)

    def close(self, timeout: float | None = None) -> None:
        """Stop and join the capture thread (a blocked read ends within the read timeout). Idempotent."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
            if self._thread.is_alive():
                log.warning("camera %s: capture thread still blocked after %s s", self.name, timeout)
                return
            self._thread = None

    @property
    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def __enter__(self) -> "CameraReader":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()


def placeholder_rig(names: Sequence[str], *, size: tuple[int, int] = (640, 480),
                    sizes: Sequence[tuple[int, int]] | None = None,
                    device_ids: Sequence[str | None] | None = None) -> Rig:
    """An uncalibrated rig for live cameras (to record, view or calibrate before a calibration exists).

    Each camera gets a nominal pinhole (fx = fy = width, centred principal
    point) for ``size`` (or its entry of ``sizes``, (width, height) pixels)
    and no extrinsics; ``metadata["calibrated"] = False`` says so.
    """
    cams = []
    for i, n in enumerate(names):
        w, h = sizes[i] if sizes is not None else size
        cams.append(CameraSpec(
            name=n, size=(w, h), matrix=[[float(w), 0.0, (w - 1) / 2], [0.0, float(w), (h - 1) / 2], [0.0, 0.0, 1.0]],
            device_id=(device_ids[i] if device_ids else None)))
    return Rig(cameras=cams, metadata={"calibrated": False})


class LiveBackend(Backend):
    """Live cameras composed into synchronised frame sets (see the module doc).

    :param rig: the cameras, in image order (``placeholder_rig`` if uncalibrated).
    :param sources: one ``open_fn`` per rig camera.
    :param config: sync tolerance, incomplete-set policy, timeouts.
    :param labels: what each source is (device path, URL) for :meth:`status`.
    """

    live = True

    def __init__(self, rig: Rig, sources: Sequence[OpenFn], *, config: CaptureConfig | None = None,
                 labels: Sequence[str] | None = None, fps: float | None = None,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        if len(sources) != len(rig.cameras):
            raise SourceError("one source per rig camera is needed", field="source",
                              expected=f"{len(rig.cameras)} cameras ({', '.join(rig.names)})", got=f"{len(sources)}")
        self.rig = rig
        self.config = config or CaptureConfig()
        self.fps = float(fps or self.config.fps or 25.0)
        self._clock = clock
        self._t0 = clock()  # every time inside is relative to this: frames, sets, events, recordings
        self._labels = list(labels) if labels is not None else [""] * len(sources)
        self._sync = Synchronizer(len(sources), self.config)
        self._cond = threading.Condition()
        self._ready: collections.deque[SyncedSet] = collections.deque()
        self._events: list = []
        self._reported_drops: dict[str, int] = {}
        self._stale = 0
        self._delivered = 0
        self._closed = False
        self._readers = [
            CameraReader(i, cam.name, fn, on_frame=self._on_frame, on_change=self._changer(cam.name),
                         config=self.config, clock=self._now)
            for i, (cam, fn) in enumerate(zip(rig.cameras, sources))
        ]
        for r in self._readers:
            r.start()

    # --- capture threads ---------------------------------------------------------------

    def _now(self) -> float:
        """Seconds since the backend opened (monotonic)."""
        return self._clock() - self._t0

    def _changer(self, name: str) -> Callable[[bool, str], None]:
        def change(connected: bool, reason: str) -> None:
            t = self._now()
            ev = CameraConnectedEvent(t=t, camera=name) if connected else CameraLostEvent(t=t, camera=name, reason=reason)
            with self._cond:
                self._events.append(ev)
                self._cond.notify_all()
        return change

    def _on_frame(self, frame: TimedFrame) -> None:
        with self._cond:
            self._sync.push(frame)
            self._collect(self._now())

    def _collect(self, now: float) -> None:
        """Move closed sets into the ready queue (lock held)."""
        sets = self._sync.pop_ready(now)
        if not sets:
            return
        self._ready.extend(sets)
        while len(self._ready) > self.config.queue_sets:
            self._ready.popleft()
            self._stale += 1
        self._cond.notify_all()

    # --- Backend -------------------------------------------------------------------------

    def read(self, timeout: float | None = None) -> FrameSet | None:
        """The next synchronised set; ``None`` once closed; ``TimeoutError`` after ``timeout`` seconds without one."""
        deadline = None if timeout is None else self._now() + timeout
        tick = self.config.sync_tolerance_s / 2
        with self._cond:
            while True:
                if self._closed:
                    return None
                self._collect(self._now())
                if self._ready:
                    s = self._ready.popleft()
                    break
                wait = tick if deadline is None else min(tick, deadline - self._now())
                if wait <= 0:
                    raise TimeoutError(f"no frame set within {timeout} s")
                self._cond.wait(wait)
            index = self._delivered
            self._delivered += 1
        images = tuple(f.image if f is not None else None for f in s.frames)
        arrival = self._t0 + max(f.t for f in s.frames if f is not None)
        meta = {"sync_index": s.index, "spread_s": s.spread,
                "frame_t": [f.t if f is not None else None for f in s.frames],
                "frame_seq": [f.seq if f is not None else None for f in s.frames]}
        return FrameSet(index=index, t=s.t, images=images, arrival=arrival, meta=meta)

    def pop_events(self) -> list:
        """Camera connected/lost and frames-dropped events since the last call, oldest first.

        One ``frames_dropped`` event per reason with new drops: ``late``,
        ``out_of_order``, ``duplicate``, ``overflow``, ``incomplete`` (camera
        frames, see :mod:`bodypad.capture.sync`) and ``stale`` (whole sets
        pushed out of the ready queue because nobody read them).
        """
        with self._cond:
            out, self._events = self._events, []
            totals = {r: sum(st.drops[r] for st in self._sync.stats) for r in DROP_REASONS}
            totals["stale"] = self._stale
            now = self._now()
            for reason, total in totals.items():
                new = total - self._reported_drops.get(reason, 0)
                if new > 0:
                    out.append(FramesDroppedEvent(t=now, count=new, reason=reason))
            self._reported_drops = totals
        return out

    def status(self) -> dict[str, dict]:
        with self._cond:
            stats = [self._sync.camera_stats(i) for i in range(len(self._readers))]
            stale, dropped_sets = self._stale, self._sync.sets_dropped
        out = {}
        for r, st, label in zip(self._readers, stats, self._labels):
            out[r.name] = {"connected": r.connected, "source": label, "granted": dict(r.granted),
                           "reconnects": r.reconnects, "error": r.error, "reason": r.error, **st}
        for d in out.values():
            d["sets_stale"] = stale
            d["sets_dropped"] = dropped_sets
        return out

    @property
    def readers(self) -> tuple[CameraReader, ...]:
        return tuple(self._readers)

    def close(self) -> None:
        """Stop every capture thread and join it. Idempotent."""
        with self._cond:
            if self._closed:
                return
            self._closed = True
            self._cond.notify_all()
        for r in self._readers:
            r.close(timeout=self.config.read_timeout_s + self.config.open_timeout_s + 5)


# --- URI options shared by the live-camera plugins ----------------------------------------

OPTION_KEYS = ("width", "height", "fps", "fourcc", "sync_tolerance_s", "incomplete", "min_cameras",
               "open_timeout_s", "read_timeout_s", "reconnect_s")
"""Query keys of a camera URI that override the pad config's capture section."""


def capture_config(config: Any, query: dict[str, list[str]], *, uri: str) -> CaptureConfig:
    """The capture section of ``config`` (a PadConfig, a CaptureConfig or None) with the URI's overrides."""
    base = getattr(config, "capture", config)
    if not isinstance(base, CaptureConfig):
        base = CaptureConfig()
    over = {k: v[-1] for k, v in query.items() if k in OPTION_KEYS}
    unknown = sorted(set(query) - set(OPTION_KEYS) - {"device", "url"})
    if unknown:
        raise SourceError(f"unknown option {unknown[0]!r} in the source URI", field="source",
                          expected=", ".join(OPTION_KEYS), got=uri)
    if not over:
        return base
    return validate_model(CaptureConfig, {**base.model_dump(), **over}, prefix="source", error=SourceError)


def split_devices(netloc: str, path: str, extra: list[str]) -> list[str]:
    """Device specs from ``camera://a,b/path?device=c``, in order."""
    out = [d for d in netloc.split(",") if d]
    if path and path != "/":
        out.append(path)
    out += [d for d in extra if d]
    return out
