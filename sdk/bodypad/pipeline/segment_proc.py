"""Segmentation in worker processes: the cameras' silhouettes without sharing the GIL with the fitter.

In one process, the pad's segmentation threads and its fitting thread take
turns at the GIL: segmentation makes hundreds of short OpenCV and numpy calls
per frame set (each releases and retakes the lock) while the fitter runs
Python between its small numpy calls. Measured with ``py-spy`` and per-thread
``/proc`` counters (docs/performance.md), the three threads then switched
~6,000 times a second each and did their work at about half speed: a set
whose stages take 39 ms of CPU alone cost the pad 80 ms. :class:`ProcessSegmenter`
runs the same :class:`~bodypad.pipeline.segment.Segmenter` code in
``SegmentConfig.processes`` worker processes, each owning some of the cameras
(camera ``c`` in worker ``c % processes``): images go to them through shared
memory, masks come back the same way, and the only thing the calling thread
does meanwhile is wait on a pipe (GIL released).

The masks are those of the in-process segmenter, bit for bit: each camera's
state lives in one worker, which calls ``Segmenter.apply_one`` for it in frame
order, exactly as the plain path does (``tests/segment/test_segment_proc.py``).

Workers are plain ``python -m bodypad.pipeline.segment_proc`` subprocesses
(not ``multiprocessing``, which re-imports the game's main script in each
child); they load foreground extractors from installed plugins (the
``bodypad`` entry points), so an extractor given to :func:`bodypad.open` as a
plugin *object* cannot run in them: :func:`can_run_in_processes` says so and
the pipeline then segments in-process. A worker exits when its pipe closes
(the parent ended or :meth:`ProcessSegmenter.close` was called).
"""

from __future__ import annotations

import os
import pickle
import select
import struct
import subprocess
import sys
import threading
import time
import traceback
from collections import deque
from multiprocessing import shared_memory
from typing import Any, BinaryIO, Iterable, Sequence

import cv2
import numpy as np

from bodypad.errors import BodypadError, BodypadInputError
from bodypad.models.camera import Rig
from bodypad.models.config.segment import SegmentConfig
from bodypad.pipeline.segment import Segmenter, check_image, check_image_count

__all__ = ["ProcessSegmenter", "SegmentWorkerError", "can_run_in_processes"]

_HEADER = struct.Struct("<Q")

#: Frame sets the workers may hold at once (:meth:`ProcessSegmenter.submit`): each camera has this many image
#: and mask buffers, used in turn.
SLOTS = 2


#: Longest a worker holds its deferred teaching back after an answer (seconds; 0 = never).
TEACH_HOLD_S = 0.010


class _TeachingClock:
    """When a worker runs its deferred teaching: at once, or held back ``TEACH_HOLD_S`` after its answer.

    Taught at once, the teaching shares the two cores with what the answer sets going in the parent (the
    reply's pickup, the cross-view check, the carve and the fit: the set's latency). Held back, it would lie
    on the next frame's path whenever the next frame comes sooner than the hold plus the teaching, since a
    camera's teaching always runs before its next detection. So it is held back only while the measured gap
    between an answer and the next frame (exponential averages of both) leaves room for the hold and the
    teaching; a lock-step source, whose next frame is already waiting, is taught at once as before. Either
    way each camera is taught before its next frame: the masks do not depend on it (tests/segment/test_segment_proc.py).
    """

    def __init__(self, hold_s: float = TEACH_HOLD_S, alpha: float = 0.2, margin_s: float = 0.002) -> None:
        self.hold_s, self.alpha, self.margin_s = hold_s, alpha, margin_s
        self.gap_s: float | None = None
        self.teach_s: float | None = None

    def hold(self) -> float:
        """Seconds to wait for the next message before teaching (0: teach now)."""
        if self.hold_s <= 0 or self.gap_s is None or self.teach_s is None:
            return 0.0
        return max(0.0, min(self.hold_s, self.gap_s - self.teach_s - self.margin_s))

    def _ema(self, old: float | None, x: float) -> float:
        return x if old is None else old + self.alpha * (x - old)

    def taught(self, seconds: float) -> None:
        self.teach_s = self._ema(self.teach_s, seconds)

    def next_frame(self, gap_s: float) -> None:
        """From an answer to the next frame's message being read (at most the teaching when it was waiting)."""
        self.gap_s = self._ema(self.gap_s, gap_s)


class SegmentWorkerError(BodypadError):
    """A segmentation worker process failed (it died, or raised something that is not bad input)."""


def can_run_in_processes(config: SegmentConfig, registry: Any) -> bool:
    """Whether ``config.method``'s extractor is the one a worker process would load (an installed plugin's)."""
    if registry is None:
        return True
    from bodypad.plugins import make_plugin_manager

    try:
        mine = registry.foreground_factory(config.method)
        theirs = make_plugin_manager().foreground_factory(config.method)
    except BodypadError:
        return False
    return mine is theirs


# --- framing: length-prefixed pickles over a pipe ------------------------------------------------

def _send(f: BinaryIO, msg: Any) -> None:
    data = pickle.dumps(msg, protocol=pickle.HIGHEST_PROTOCOL)
    f.write(_HEADER.pack(len(data)))
    f.write(data)
    f.flush()


def _recv(f: BinaryIO) -> Any:
    head = f.read(_HEADER.size)
    if len(head) < _HEADER.size:
        raise EOFError("segmentation worker pipe closed")
    (n,) = _HEADER.unpack(head)
    data = f.read(n)
    if len(data) < n:
        raise EOFError("segmentation worker pipe closed mid-message")
    return pickle.loads(data)


def _error_payload(exc: BaseException) -> tuple:
    if isinstance(exc, BodypadInputError):
        return ("input", type(exc).__name__, exc.message, exc.file, exc.field, exc.expected, exc.got)
    return ("other", type(exc).__name__, str(exc), "".join(traceback.format_exception(exc)))


def _raise_payload(p: tuple) -> None:
    if p[0] == "input":
        _, name, message, file, field, expected, got = p
        from bodypad import errors

        cls = getattr(errors, name, BodypadInputError)
        if not (isinstance(cls, type) and issubclass(cls, BodypadInputError)):
            cls = BodypadInputError
        raise cls(message, file=file, field=field, expected=expected, got=got)
    _, name, message, tb = p
    raise SegmentWorkerError(f"segmentation worker raised {name}: {message}\n{tb}")


class _Buffer:
    """One shared-memory array (the parent owns and unlinks it; a worker attaches by name)."""

    def __init__(self, shape: tuple[int, ...], dtype: Any) -> None:
        nbytes = int(np.prod(shape)) * np.dtype(dtype).itemsize
        self.shm = shared_memory.SharedMemory(create=True, size=max(1, nbytes))
        self.shape, self.dtype = tuple(shape), np.dtype(dtype)
        self.array: np.ndarray = np.ndarray(self.shape, self.dtype, buffer=self.shm.buf)

    @property
    def spec(self) -> tuple[str, tuple[int, ...], str]:
        return self.shm.name, self.shape, self.dtype.str

    def release(self) -> None:
        self.array = None  # type: ignore[assignment]
        try:
            self.shm.close()
            self.shm.unlink()
        except (FileNotFoundError, BufferError):
            pass


class _Worker:
    def __init__(self, rig: Rig, config: SegmentConfig, cameras: list[int]) -> None:
        env = dict(os.environ)
        env.setdefault("OPENBLAS_NUM_THREADS", "1")
        # The worker imports what this process imports (bodypad, its plugins, a test's temporary distribution).
        env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p and os.path.exists(p))
        self.cameras = cameras
        self.proc = subprocess.Popen([sys.executable, "-m", "bodypad.pipeline.segment_proc"],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env, bufsize=0)
        self.w: BinaryIO = self.proc.stdin  # type: ignore[assignment]
        self.r: Any = _Reader(self.proc.stdout)  # type: ignore[arg-type]
        _send(self.w, ("start", rig.model_dump_json(), config.model_dump_json(), cameras))

    def send(self, msg: Any) -> None:
        try:
            _send(self.w, msg)
        except (BrokenPipeError, OSError) as exc:
            raise SegmentWorkerError(f"segmentation worker (cameras {self.cameras}) is gone: "
                                     f"exit code {self.proc.poll()}") from exc

    def reply(self) -> Any:
        try:
            kind, payload = _recv(self.r)
        except (EOFError, OSError) as exc:
            raise SegmentWorkerError(f"segmentation worker (cameras {self.cameras}) is gone: "
                                     f"exit code {self.proc.poll()}") from exc
        if kind == "err":
            _raise_payload(payload)
        return payload

    def stop(self) -> None:
        try:
            self.w.close()
        except OSError:
            pass
        try:
            self.proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(timeout=5.0)
        try:
            self.r.f.close()
        except OSError:
            pass


class ProcessSegmenter:
    """:class:`~bodypad.pipeline.segment.Segmenter`'s interface, its per-camera work in worker processes.

    Parameters
    ----------
    rig:
        The cameras, in the order images are given to :meth:`apply`.
    config:
        The stage's settings (``config.processes`` workers; at least 1, at most one per camera).

    Not thread-safe: one thread calls it (the pad's segmentation thread).
    :meth:`close` stops the workers; the object cannot be used after it.
    """

    def __init__(self, rig: Rig, config: SegmentConfig | None = None, *, processes: int | None = None) -> None:
        self.config = config if config is not None else SegmentConfig()
        self.rig = rig
        n = len(rig.cameras)
        if processes is None:
            from bodypad.pipeline.run import default_processes

            processes = default_processes(n, self.config.processes)
        p = max(1, min(n, int(processes)))
        self.processes = p
        self.frame = 0
        self._frozen = False
        self._closed = False
        self._lock = threading.Lock()
        self._images: dict[tuple[int, int], _Buffer] = {}   # (camera, slot)
        self._masks: dict[tuple[int, int], _Buffer] = {}
        self._shadows: dict[int, np.ndarray | None] = {}
        self._pending: deque[tuple[int, dict[int, list[tuple]]]] = deque()  # (slot, jobs per worker), oldest first
        self._slot = 0
        self._split = [[c for c in range(n) if c % p == k] for k in range(p)]
        self._owner = {c: k for k in range(p) for c in self._split[k]}
        self._started: list[_Worker] | None = None

    @property
    def _workers(self) -> list[_Worker]:
        """The worker processes, started on first use (~0.3 s: imports, plugins, the Segmenter)."""
        if self._started is None:
            self._check_open()
            started: list[_Worker] = []
            try:
                for cams in self._split:
                    started.append(_Worker(self.rig, self.config, cams))
                for w in started:
                    w.reply()  # "ready": the worker built its Segmenter
            except BaseException:
                for w in started:
                    w.stop()
                raise
            self._started = started
            if self._frozen:
                self._broadcast(("freeze", True))
        return self._started

    # --- Segmenter's interface ----------------------------------------------------------------

    @property
    def frozen(self) -> bool:
        return self._frozen

    def freeze(self, flag: bool = True) -> None:
        """Stop (``True``) or resume (``False``) learning the background, in every worker."""
        self._frozen = bool(flag)
        if self._started is not None:
            self._broadcast(("freeze", bool(flag)))

    def relearn(self) -> None:
        """Forget every background model (see ``Segmenter.relearn``)."""
        if self._started is not None:  # workers not started yet have learnt nothing
            self._broadcast(("relearn",))

    def prime(self, framesets: Iterable[Sequence[np.ndarray | None]]) -> int:
        """See ``Segmenter.prime``: each worker is given its own cameras' images of the sample."""
        sets = [list(fs) for fs in framesets]
        for fs in sets:
            self._check_count(fs)
        self._check_open()
        self._check_idle("prime")
        for w in self._workers:
            w.send(("prime", [[img if c in w.cameras else None for c, img in enumerate(fs)] for fs in sets]))
        out = [w.reply() for w in self._workers]
        return int(out[0]) if out else 0

    def path_counts(self, c: int) -> dict[str, int]:
        """How camera ``c``'s frames were detected (see ``Segmenter.path_counts``)."""
        self._check_camera(c)
        self._check_open()
        self._check_idle("path_counts")
        w = self._workers[self._owner[c]]
        w.send(("counts", c))
        return dict(w.reply())

    def apply(self, images: Sequence[np.ndarray | None], *, run: Any = None) -> list[np.ndarray | None]:
        """One frame set → masks, as ``Segmenter.apply`` (``run`` is ignored: the workers are the parallelism)."""
        self._check_idle("apply")
        self.submit(images)
        return self.collect()

    @property
    def pending(self) -> int:
        """Frame sets submitted and not yet collected (at most :data:`SLOTS`)."""
        return len(self._pending)

    def submit(self, images: Sequence[np.ndarray | None]) -> None:
        """Hand one frame set to the workers and return at once; :meth:`collect` gives its masks.

        Up to :data:`SLOTS` sets may be in hand: a worker that finishes its cameras of one set goes on with
        the next while the other worker is still busy (no barrier between them). Each camera is still
        segmented in frame order by the one worker that owns its state, so the masks are those of
        :meth:`apply` set by set. Bad input raises here, before anything is sent.
        """
        self._check_count(images)
        self._check_open()
        if len(self._pending) >= SLOTS:
            raise SegmentWorkerError(f"{SLOTS} frame sets are already in hand: collect() one first")
        slot = self._slot
        jobs: dict[int, list[tuple]] = {k: [] for k in range(self.processes)}
        for c, img in enumerate(images):
            if img is not None:
                jobs[self._owner[c]].append((c, slot, *self._stage(c, img, slot)))
        workers = self._workers
        for k, js in jobs.items():
            if js:
                workers[k].send(("apply", js))
        self._pending.append((slot, jobs))
        self._slot = (slot + 1) % SLOTS

    def collect(self) -> list[np.ndarray | None]:
        """The masks of the oldest submitted frame set (waits for its workers), as :meth:`apply` returns them."""
        if not self._pending:
            raise SegmentWorkerError("collect() without a submitted frame set")
        slot, jobs = self._pending.popleft()
        busy = [k for k, js in jobs.items() if js]
        error: BaseException | None = None
        for k in busy:  # every worker answers before anything is raised: the protocol stays in step
            try:
                self._workers[k].reply()
            except BaseException as exc:  # noqa: BLE001 - re-raised below
                error = error or exc
        if error is not None:
            raise error
        out: list[np.ndarray | None] = [None] * len(self.rig.cameras)
        for k in busy:
            for c, _, _, _ in jobs[k]:
                out[c] = self._read(c, slot)
        self.frame += 1
        return out

    def _read(self, c: int, slot: int) -> np.ndarray:
        """Camera ``c``'s mask from its buffer (bit 0), keeping the shadow-removed pixels (bit 1) for
        :meth:`last_shadow`."""
        a = self._masks[(c, slot)].array
        self._shadows[c] = (a > 1) if self.config.shadow.cross_view and a.max(initial=0) > 1 else None  # bit 1 set
        return (a & 1).view(np.bool_)

    def last_shadow(self, c: int) -> np.ndarray | None:
        """As ``Segmenter.last_shadow``: camera ``c``'s shadow-removed pixels on its last frame, or None."""
        return self._shadows.get(c)

    def apply_one(self, c: int, image: np.ndarray, roi: tuple[float, float, float, float] | None = None) -> np.ndarray:
        """One camera's image → its mask (see ``Segmenter.apply_one``)."""
        self._check_camera(c)
        self._check_open()
        self._check_idle("apply_one")
        ispec, mspec = self._stage(c, image, 0)
        w = self._workers[self._owner[c]]
        w.send(("apply_one", c, 0, ispec, mspec, roi))
        w.reply()
        return self._read(c, 0)

    def close(self) -> None:
        """Stop the workers and free the shared memory (idempotent)."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        for w in self._started or []:
            w.stop()
        self._started = []
        self._pending.clear()
        for b in list(self._images.values()) + list(self._masks.values()):
            b.release()
        self._images.clear()
        self._masks.clear()
        self._shadows.clear()

    def __del__(self) -> None:  # pragma: no cover - best effort at interpreter exit
        try:
            self.close()
        except Exception:
            pass

    # --- helpers --------------------------------------------------------------------------------

    def _broadcast(self, msg: Any) -> None:
        self._check_open()
        self._check_idle(str(msg[0]))
        for w in self._workers:
            w.send(msg)
        for w in self._workers:
            w.reply()

    def _check_open(self) -> None:
        if self._closed:
            raise SegmentWorkerError("the process segmenter is closed")

    def _check_idle(self, what: str) -> None:
        # the workers answer in order: nothing else may be asked while a submitted set's answers are due
        if self._pending:
            raise SegmentWorkerError(f"{what} while {len(self._pending)} submitted frame set(s) are not collected")

    def _check_count(self, images: Sequence[Any]) -> None:
        check_image_count(images, len(self.rig.cameras))

    def _stage(self, c: int, img: Any, slot: int) -> tuple[tuple, tuple]:
        """Check camera ``c``'s image, copy it into its shared buffer ``slot``: (image spec, mask spec) for the
        worker."""
        check_image(c, img)
        buf = self._buffer(self._images, (c, slot), img.shape, np.uint8)
        np.copyto(buf.array, img)
        return buf.spec, self._buffer(self._masks, (c, slot), img.shape[:2], np.uint8).spec

    def _check_camera(self, c: int) -> None:
        if not 0 <= c < len(self.rig.cameras):
            raise BodypadInputError("camera index out of range", field="c",
                                    expected=f"0..{len(self.rig.cameras) - 1}", got=str(c))

    @staticmethod
    def _buffer(table: dict[tuple[int, int], _Buffer], key: tuple[int, int], shape: tuple[int, ...],
                dtype: Any) -> _Buffer:
        b = table.get(key)
        if b is None or b.shape != tuple(shape):
            if b is not None:
                b.release()
            b = table[key] = _Buffer(tuple(shape), dtype)
        return b


# --- the worker ------------------------------------------------------------------------------------

def _attach(cache: dict[Any, Any], key: Any, spec: tuple[str, tuple[int, ...], str]) -> np.ndarray:
    """The shared array ``spec`` names, attached once; a new one under the same ``key`` (a camera's image
    or mask, after its size changed) replaces and closes the old one."""
    name, shape, dtype = spec
    hit = cache.get(key)
    if hit is not None and hit[0].name != name:
        old = cache.pop(key)
        del hit
        old_shm = old[0]
        del old
        try:
            old_shm.close()
        except BufferError:  # pragma: no cover - a view still alive; the mapping goes with the process
            pass
        hit = None
    if hit is None:
        shm = shared_memory.SharedMemory(name=name)
        try:  # the parent owns the segment: this process must not unlink it when it exits (Python < 3.13)
            from multiprocessing import resource_tracker

            resource_tracker.unregister(shm._name, "shared_memory")  # type: ignore[attr-defined]
        except Exception:  # pragma: no cover
            pass
        hit = cache[key] = (shm, np.ndarray(shape, np.dtype(dtype), buffer=shm.buf))
    return hit[1]


def _write(buf: np.ndarray, seg: Segmenter, c: int, mask: np.ndarray) -> None:
    """A camera's answer in its shared uint8 buffer: bit 0 the player mask, bit 1 the shadow-removed pixels."""
    np.copyto(buf, mask, casting="unsafe")
    sh = seg.last_shadow(c)
    if sh is not None:
        cv2.bitwise_or(buf, 2, dst=buf, mask=sh.view(np.uint8))  # ~10x cheaper than buf[sh] |= 2


def _serve(r: BinaryIO, w: BinaryIO) -> None:
    kind, rig_json, config_json, cameras = _recv(r)
    assert kind == "start"
    try:
        config = SegmentConfig.model_validate_json(config_json)
        if config.threads == 0:
            # The workers are the stage's parallelism (one per core): OpenCV's own pool in each of them
            # would put 2 x cores threads on the cores, and its idle threads spin (sched_yield): in one
            # process the same segmentation costs 44 ms of CPU a set with 2 OpenCV threads, 28 with one
            # (docs/performance.md, *Segmentation's CPU*).
            cv2.setNumThreads(1)
        # the slow background update runs after each answer is sent: off the mask's path (latency)
        seg = Segmenter(Rig.model_validate_json(rig_json), config, defer_teaching=True)
    except BaseException as exc:  # noqa: BLE001 - reported to the parent
        _send(w, ("err", _error_payload(exc)))
        return
    _send(w, ("ok", "ready"))
    cache: dict[Any, Any] = {}
    late: BaseException | None = None  # a failure of the teaching after an answer: reported with the next one
    clock, answered = _TeachingClock(), None
    while True:
        try:
            msg = _recv(r)
        except EOFError:
            return
        if answered is not None and msg[0] == "apply":
            clock.next_frame(time.perf_counter() - answered)
        try:
            if late is not None:
                late, exc = None, late
                raise exc
            op = msg[0]
            if op == "apply":
                for c, slot, ispec, mspec in msg[1]:
                    image = _attach(cache, ("image", c, slot), ispec)
                    _write(_attach(cache, ("mask", c, slot), mspec), seg, c, seg.apply_one(c, image))
                    del image
                seg.frame += 1
                out: Any = None
            elif op == "apply_one":
                _, c, slot, ispec, mspec, roi = msg
                image = _attach(cache, ("image", c, slot), ispec)
                _write(_attach(cache, ("mask", c, slot), mspec), seg, c, seg.apply_one(c, image, roi))
                del image
                out = None
            elif op == "freeze":
                seg.freeze(msg[1])
                out = None
            elif op == "relearn":
                seg.relearn()
                out = None
            elif op == "prime":
                out = seg.prime(msg[1])
            elif op == "counts":
                out = seg.path_counts(msg[1])
            else:
                raise ValueError(f"unknown message {op!r}")
        except BaseException as exc:  # noqa: BLE001 - reported to the parent, the worker goes on
            _send(w, ("err", _error_payload(exc)))
            continue
        _send(w, ("ok", out))
        answered = time.perf_counter() if op == "apply" else None
        hold = clock.hold() if answered is not None else 0.0
        if hold > 0:
            select.select([r.f], [], [], hold)  # type: ignore[attr-defined]  # the next frame ends the hold
        try:
            t0 = time.perf_counter()
            seg.finish_teaching()  # while the parent carves and fits (the next frame would run it anyway)
            if answered is not None:
                clock.taught(time.perf_counter() - t0)
        except BaseException as exc:  # noqa: BLE001 - one answer per message: this goes with the next
            late = exc


def main() -> None:
    # Ctrl-C in a terminal reaches the whole process group: the worker leaves it to its owner (which
    # stops it through the pipe, or by exiting) instead of dying mid-frame with a traceback.
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # The pipe is fd 0 / a private copy of fd 1; anything else printed goes to stderr.
    r = os.fdopen(0, "rb", buffering=0)
    w = os.fdopen(os.dup(1), "wb", buffering=0)
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    _serve(_Reader(r), w)  # type: ignore[arg-type]


class _Reader:
    """Unbuffered pipe reads that return exactly ``n`` bytes (or fewer only at end of file)."""

    def __init__(self, f: BinaryIO) -> None:
        self.f = f

    def read(self, n: int) -> bytes:
        parts, got = [], 0
        while got < n:
            chunk = self.f.read(n - got)
            if not chunk:
                break
            parts.append(chunk)
            got += len(chunk)
        return b"".join(parts)


if __name__ == "__main__":
    main()
