"""The per-frame pipeline composed from its stages: frames → masks → hull → skeleton → pose → events.

:class:`Pipeline` is plain typed objects called in order (pluggy is for
setup and observers, not for this loop). It is what the pad runs on its
worker threads and what ``bodypad eval`` / ``bodypad track`` run in
lock-step.

A frame set goes through two halves, so that the pad can run them on two
threads (segmenting frame set N+1 while frame set N is carved and fitted):
:meth:`Pipeline.segment` (per-camera silhouettes) and :meth:`Pipeline.finish`
(carving, fitting, interpretation); :meth:`Pipeline.process` is the two in a
row. Segmentation itself runs the cameras on ``workers`` threads (OpenCV and
the large numpy operations release the GIL); ``workers=1`` is the plain
sequential path, and both give the same masks, bit for bit
(``tests/device/test_pad.py``).

Interpretation (pose and commands) is passed in as an ``interpreter``
object with ``update(fit: FitResult, t: float, frame: int) -> (pose, events)``
so that the device layer owns grammars; without one the pipeline stops at
the skeleton.
"""

from __future__ import annotations

import logging
import os
import threading
import time
from collections import deque
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any, Protocol, Sequence

import numpy as np

from bodypad.camera import CameraGroup
from bodypad.capture.backend import FrameSet
from bodypad.models.camera import Rig
from bodypad.models.config import PadConfig
from bodypad.models.grid import VoxelGridSpec
from bodypad.pipeline.select import PlayerSelector
from bodypad.pipeline.types import FitResult, FrameResult

__all__ = ["Pipeline", "Interpreter", "Segmented", "default_workers", "default_processes"]

log = logging.getLogger(__name__)


class Interpreter(Protocol):
    def update(self, fit: FitResult, t: float, frame: int) -> tuple[Any, list]: ...


def default_workers(n_cameras: int) -> int:
    """Threads that segment a frame set's cameras: one per core, at most 2 and at most one per camera."""
    env = os.environ.get("BODYPAD_SEGMENT_WORKERS")
    if env:
        return max(1, int(env))
    return max(1, min(2, os.cpu_count() or 1, n_cameras))


def default_processes(n_cameras: int, configured: int = -1) -> int:
    """Segmentation worker processes: ``configured`` when ≥ 0, else (auto) one per core, at most 2 and at
    most one per camera, and none on a one-core machine (a worker would only compete with the fitter).
    ``$BODYPAD_SEGMENT_PROCESSES`` overrides both."""
    env = os.environ.get("BODYPAD_SEGMENT_PROCESSES")
    if env:
        return max(0, int(env))
    if configured >= 0:
        return int(configured)
    cores = os.cpu_count() or 1
    return 0 if cores < 2 else max(1, min(2, cores, n_cameras))


@dataclass
class Segmented:
    """The first half of a frame set's processing: its silhouettes (``Pipeline.segment``)."""

    fs: FrameSet
    masks: list[np.ndarray | None]
    ms: float
    #: per camera the pixels the shadow test removed (for the cross-view check), or None
    shadows: list[np.ndarray | None] | None = None


class Pipeline:
    """Segmentation, carving, fitting and (optionally) interpretation for one rig.

    Parameters
    ----------
    rig:
        The calibrated cameras, in the order of ``FrameSet.images``.
    config:
        The pad configuration (one section per stage).
    registry:
        A :class:`bodypad.plugins.Registry` (foreground extractors come from it).
    grid:
        The voxel grid; default ``carve.default_grid(rig, config.carve)``.
    interpreter:
        Turns each :class:`FitResult` into ``(pose, events)``; optional.
    workers:
        Threads segmenting the cameras of one frame set (the calling thread
        is one of them); default :func:`default_workers` (the number of cores,
        at most 2; ``$BODYPAD_SEGMENT_WORKERS`` overrides). 1 = sequential.
        Not used when segmentation runs in worker processes.
    processes:
        Segmentation worker processes (:mod:`bodypad.pipeline.segment_proc`):
        default :func:`default_processes` from ``config.segment.processes``;
        0 = segment in this process (on ``workers`` threads).
    """

    def __init__(self, rig: Rig, config: PadConfig, registry: Any = None, *,
                 grid: VoxelGridSpec | None = None, interpreter: Interpreter | None = None,
                 workers: int | None = None, processes: int | None = None) -> None:
        from bodypad.pipeline.carve import Carver, default_grid
        from bodypad.pipeline.fit import Tracker
        from bodypad.pipeline.segment import Segmenter

        self.rig = rig
        self.config = config
        self.cameras = CameraGroup.from_rig(rig)
        self.grid = grid if grid is not None else default_grid(rig, config.carve)
        self.segmenter: Any = None
        procs = default_processes(len(rig.cameras), config.segment.processes) if processes is None else int(processes)
        if procs > 0:
            from bodypad.pipeline.segment_proc import ProcessSegmenter, can_run_in_processes

            if can_run_in_processes(config.segment, registry):
                self.segmenter = ProcessSegmenter(rig, config.segment, processes=procs)
            else:
                log.warning("segmentation in-process: extractor %r is not an installed plugin's, which worker "
                            "processes could not load", config.segment.method)
        if self.segmenter is None:
            self.segmenter = Segmenter(rig, config.segment, registry)
        self.carver = Carver(self.cameras, self.grid, config.carve)
        self.tracker = Tracker(config.fit, self.grid, cameras=self.cameras)
        self.interpreter = interpreter
        self.player_selector = PlayerSelector(self.grid, min_voxels=config.fit.min_voxels)
        self.workers = int(workers) if workers is not None else default_workers(len(rig.cameras))
        self._pool: ThreadPoolExecutor | None = None
        self._pool_lock = threading.Lock()
        self._submitted: deque[tuple[FrameSet, float]] = deque()  # segment_submit's sets and times, oldest first
        self._collected_at = 0.0

    # --- the two halves ----------------------------------------------------------------------

    def segment(self, fs: FrameSet) -> Segmented:
        """Silhouettes of one frame set, the cameras on ``workers`` threads."""
        t0 = time.perf_counter()
        masks = self.segment_images(fs.images)
        return Segmented(fs, masks, (time.perf_counter() - t0) * 1e3, self.last_shadows(len(masks)))

    @property
    def segments_ahead(self) -> int:
        """Frame sets :meth:`segment_submit` may have in hand before :meth:`segment_collect` (1: no
        submitting ahead — the segmenter works in this process, or cannot)."""
        if callable(getattr(self.segmenter, "submit", None)):
            from bodypad.pipeline.segment_proc import SLOTS

            return SLOTS
        return 1

    def segment_submit(self, fs: FrameSet) -> None:
        """Start segmenting ``fs`` in the worker processes and return; :meth:`segment_collect` gives the sets
        back in the order submitted, at most :attr:`segments_ahead` of them in hand (only when that is > 1)."""
        self.segmenter.submit(list(fs.images))
        self._submitted.append((fs, time.perf_counter()))

    def segment_collect(self) -> Segmented:
        """The oldest submitted frame set, segmented (:meth:`segment`'s result, bit for bit). Its ``ms``:
        from when the set was submitted, or when the set before it was collected if later, to now (the
        time the workers were on it)."""
        fs, started = self._submitted.popleft()
        masks = self.segmenter.collect()
        now = time.perf_counter()
        t0 = max(started, self._collected_at)
        self._collected_at = now
        return Segmented(fs, masks, (now - t0) * 1e3, self.last_shadows(len(masks)))

    def last_shadows(self, n: int) -> list[np.ndarray | None] | None:
        """The segmenter's shadow-removed pixels of its last frame set, per camera (None when the
        cross-view check is off)."""
        if not self.config.segment.shadow.cross_view:
            return None
        get = getattr(self.segmenter, "last_shadow", None)
        return [get(c) for c in range(n)] if callable(get) else None

    def segment_images(self, images: Sequence[np.ndarray | None]) -> list[np.ndarray | None]:
        """Per camera an (H, W) bool mask (None where the image is None); the same as ``Segmenter.apply``."""
        threads = self.workers > 1 and not getattr(self.segmenter, "processes", 0)
        return self.segmenter.apply(list(images), run=self._run_shared if threads else None)

    def _run_shared(self, work_one, cameras: Sequence[int]) -> None:
        """Call ``work_one(c)`` for every camera, shared between this thread and the helper threads."""
        todo = iter(cameras)

        def work() -> None:
            for c in todo:  # next() on a shared iterator: each camera is taken by exactly one thread
                work_one(c)

        helpers = [self._executor().submit(work) for _ in range(min(self.workers, len(cameras)) - 1)]
        try:
            work()
        finally:
            errors = [h.exception() for h in helpers]
        for e in errors:
            if e is not None:
                raise e

    def finish(self, seg: Segmented) -> FrameResult:
        """The stages after segmentation for a segmented frame set; stage times in ``timings_ms``."""
        fs = seg.fs
        res = self.process_masks(fs.index, fs.t, seg.masks, arrival=fs.arrival, shadows=seg.shadows)
        res.timings_ms = {"segment": seg.ms, **res.timings_ms}
        return res

    def process(self, fs: FrameSet) -> FrameResult:
        """Run every stage on one frame set; stage times in ``timings_ms``."""
        return self.finish(self.segment(fs))

    def process_masks(self, index: int, t: float, masks: list, *, arrival: float = 0.0,
                      shadows: list | None = None) -> FrameResult:
        """The stages after segmentation, from given silhouettes (e.g. the synthetic world's true masks).

        ``shadows``: per camera the pixels the shadow test removed (``Segmenter.last_shadow``); with them,
        the cross-view check (``Carver.rescue_shadows``, ``segment.shadow.cross_view*``) gives back those
        the other views see body behind, before carving, and the result's masks are the checked ones."""
        t1 = time.perf_counter()
        if shadows is not None:
            masks, _ = self.carver.rescue_shadows(masks, shadows, self.config.segment.shadow)
        hull = self.carver.carve(masks)
        t2 = time.perf_counter()
        note = getattr(self.interpreter, "note_views", None)  # commands held while a camera is away
        if note is not None:
            note(int(hull.n_views), len(self.cameras))
        fit = self.player_selector.track(self.tracker, hull, t)  # the player's voxels only
        t3 = time.perf_counter()
        pose, events = (None, [])
        if self.interpreter is not None:
            pose, events = self.interpreter.update(fit, t, index)
        t4 = time.perf_counter()
        return FrameResult(index=index, t=t, arrival=arrival, masks=masks, hull=hull, fit=fit, pose=pose,
                           events=list(events),
                           timings_ms={"carve": (t2 - t1) * 1e3, "fit": (t3 - t2) * 1e3, "interpret": (t4 - t3) * 1e3})

    def reset(self) -> None:
        """Forget tracking state (e.g. after a long gap): the fit and which person is the player."""
        self.tracker.reset()
        self.player_selector.reset()

    def close(self) -> None:
        """Stop the segmentation helper threads (idempotent; a later frame set starts them again) and
        the segmentation worker processes, if any (for good: they hold the background models)."""
        with self._pool_lock:
            pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=True)
        stop = getattr(self.segmenter, "close", None)
        if callable(stop):
            stop()

    def _executor(self) -> ThreadPoolExecutor:
        with self._pool_lock:
            if self._pool is None:
                self._pool = ThreadPoolExecutor(max_workers=max(1, self.workers - 1),
                                                thread_name_prefix="bodypad-segment")
            return self._pool
