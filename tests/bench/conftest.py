"""A short pre-rendered moving-player sequence (4 cameras, 640×480) and the plain pipeline's results on it."""

from __future__ import annotations

from dataclasses import dataclass

import pytest


@dataclass
class Sequence:
    world: object
    frames: list          # per frame set, the 4 camera images
    skip: int             # empty scene + T-pose sets (the models learn on them)
    results: list         # the plain sequential pipeline's FrameResults, one per set up to ``held``
    pipeline: object      # that pipeline, having processed the sets before ``held``
    held: int             # the sets from here on are left for timing the whole pipeline
    segmented: list       # the segmenter's own masks per set (before the cross-view shadow check), up to ``held``


@pytest.fixture(scope="session")
def moving_sequence():
    from bodypad.capture.backend import FrameSet
    from bodypad.harness.bench import render_frames
    from bodypad.models.config import PadConfig
    from bodypad.models.grid import VoxelGridSpec
    from bodypad.pipeline.interpret import make_interpreter
    from bodypad.pipeline.run import Pipeline
    from bodypad.plugins import make_plugin_manager

    world, frames, skip = render_frames(24)
    lo, hi = world.play_volume
    cfg = PadConfig()
    reg = make_plugin_manager()
    pipe = Pipeline(world.rig, cfg, reg, grid=VoxelGridSpec(lo=tuple(lo), hi=tuple(hi), voxel_m=0.02),
                    interpreter=make_interpreter(config=cfg, registry=reg), workers=1, processes=0)
    held = skip + (len(frames) - skip) // 2
    results, segmented = [], []
    for i, f in enumerate(frames[:held]):
        seg = pipe.segment(FrameSet(index=i, t=i / world.fps, images=tuple(f)))
        segmented.append([None if m is None else m.copy() for m in seg.masks])
        results.append(pipe.finish(seg))
    return Sequence(world, frames, skip, results, pipe, held, segmented)
