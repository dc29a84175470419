"""A fake pipeline for pad tests: the skeleton comes from a script, not from images."""

from __future__ import annotations

import time
from typing import Any, Callable, Sequence

import numpy as np

from bodypad.capture.memory import MemoryBackend
from bodypad.models.camera import CameraSpec, Rig
from bodypad.pipeline.types import FitResult, FrameResult

from .skeletons import figure


def tiny_rig(n: int = 2) -> Rig:
    return Rig(cameras=[CameraSpec(name=f"cam{i}", size=(4, 3), matrix=[[1, 0, 2], [0, 1, 1.5], [0, 0, 1]])
                        for i in range(n)])


def backend(script: Sequence[Any], *, cameras: int = 2, live: bool = False, missing: Callable[[int, int], bool] | None = None,
            **kw: Any) -> MemoryBackend:
    """A MemoryBackend with one (tiny) frame set per script entry; ``missing(frame, cam)`` drops images."""
    frames = [[None if missing and missing(i, c) else np.full((3, 4, 3), i % 256, np.uint8) for c in range(cameras)]
              for i in range(len(script))]
    return MemoryBackend(tiny_rig(cameras), frames, live=live, **kw)


def fake_pipeline(script: Sequence[Any], *, delay_s: float = 0.0, fail_at: int | None = None):
    """A pipeline factory: entry = figure() kwargs dict (tracked) or None (empty scene)."""

    class FakePipeline:
        def __init__(self, rig, config, registry, *, interpreter=None):
            self.interpreter = interpreter
            self.seen: list[int] = []

        def process(self, fs):
            self.seen.append(fs.index)
            if fail_at is not None and fs.index == fail_at:
                raise RuntimeError("pipeline exploded")
            if delay_s:
                time.sleep(delay_s)
            kw = script[fs.index % len(script)]
            if kw is None:
                fit = FitResult(tracked=False, joints=np.full((15, 3), np.nan), confidence=np.zeros(15), state="empty")
            else:
                fit = FitResult(tracked=True, joints=figure(**kw), confidence=np.ones(15), state="tracked")
            pose, events = self.interpreter.update(fit, fs.t, fs.index)
            return FrameResult(index=fs.index, t=fs.t, arrival=fs.arrival, masks=[], hull=None, fit=fit, pose=pose,
                               events=events)

    return FakePipeline
