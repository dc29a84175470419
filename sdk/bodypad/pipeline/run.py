"""The per-frame pipeline composed from its stages: frames → masks → hull → skeleton → pose → events.

:class:`Pipeline` is plain typed objects called in order (pluggy is for
setup and observers, not for this loop). It is what the pad runs on its
worker thread and what ``bodypad eval`` / ``bodypad track`` run in
lock-step.

Interpretation (pose and commands) is passed in as an ``interpreter``
object with ``update(fit: FitResult, t: float, frame: int) -> (pose, events)``
so that the device layer owns grammars; without one the pipeline stops at
the skeleton.
"""

from __future__ import annotations

import logging
import time
from typing import Any, Protocol

from bodypad.camera import CameraGroup
from bodypad.capture.backend import FrameSet
from bodypad.models.camera import Rig
from bodypad.models.config import PadConfig
from bodypad.models.grid import VoxelGridSpec
from bodypad.pipeline.types import FitResult, FrameResult

__all__ = ["Pipeline", "Interpreter"]

log = logging.getLogger(__name__)


class Interpreter(Protocol):
    def update(self, fit: FitResult, t: float, frame: int) -> tuple[Any, list]: ...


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
    """

    def __init__(self, rig: Rig, config: PadConfig, registry: Any = None, *,
                 grid: VoxelGridSpec | None = None, interpreter: Interpreter | None = None) -> None:
        from bodypad.pipeline.carve import Carver, default_grid
        from bodypad.pipeline.fit import Tracker
        from bodypad.pipeline.segment import Segmenter

        self.rig = rig
        self.config = config
        self.cameras = CameraGroup.from_rig(rig)
        self.grid = grid if grid is not None else default_grid(rig, config.carve)
        self.segmenter = Segmenter(rig, config.segment, registry)
        self.carver = Carver(self.cameras, self.grid, config.carve)
        self.tracker = Tracker(config.fit, self.grid)
        self.interpreter = interpreter

    def process(self, fs: FrameSet) -> FrameResult:
        """Run every stage on one frame set; stage times in ``timings_ms``."""
        t0 = time.perf_counter()
        masks = self.segmenter.apply(list(fs.images))
        seg_ms = (time.perf_counter() - t0) * 1e3
        res = self.process_masks(fs.index, fs.t, masks, arrival=fs.arrival)
        res.timings_ms = {"segment": seg_ms, **res.timings_ms}
        return res

    def process_masks(self, index: int, t: float, masks: list, *, arrival: float = 0.0) -> FrameResult:
        """The stages after segmentation, from given silhouettes (e.g. the synthetic world's true masks)."""
        t1 = time.perf_counter()
        hull = self.carver.carve(masks)
        t2 = time.perf_counter()
        fit = self.tracker.update(hull, t)
        t3 = time.perf_counter()
        pose, events = (None, [])
        if self.interpreter is not None:
            pose, events = self.interpreter.update(fit, t, index)
        t4 = time.perf_counter()
        return FrameResult(index=index, t=t, arrival=arrival, masks=masks, hull=hull, fit=fit, pose=pose,
                           events=list(events),
                           timings_ms={"carve": (t2 - t1) * 1e3, "fit": (t3 - t2) * 1e3, "interpret": (t4 - t3) * 1e3})

    def reset(self) -> None:
        """Forget tracking state (e.g. after a long gap)."""
        self.tracker.reset()
